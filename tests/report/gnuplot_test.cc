// The gnuplot figure writer: CSV format, script content, rendering and its failure modes.

#include "smctune/report/gnuplot.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/test_util.h"

namespace smctune {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

Figure TwoPanels() {
  Figure f;
  f.name = "demo";
  f.title = "Demo's figure";  // a quote, escaped in the script
  f.column_names = {"t_s", "a_rad", "b_N_m"};
  std::vector<double> t, a, b;
  for (int k = 0; k <= 200; ++k) {
    t.push_back(0.01 * k);
    a.push_back(std::sin(0.01 * k * 3));
    b.push_back(k == 100 ? std::nan("") : 1e6 * std::cos(0.01 * k));
  }
  f.columns = {t, a, b};
  PlotSeries sa{"a", 0, 1, "#1f77b4", 1, 1.5, "lines"};
  PlotSeries sb{"b_with_underscores", 0, 2, "#d62728", 2, 1.5, "lines"};
  f.panels = {PlotPanel{"time (s)", "a (rad)", false, {sa}},
              PlotPanel{"time (s)", "b (N*m)", false, {sb}}};
  return f;
}

TEST(FigureCsv, HeaderEightSignificantDigitsAndNanForMissing) {
  Figure f = TwoPanels();
  f.columns = {{0.0, 1.0 / 3.0}, {123456789.0, -2.5e-12}, {std::nan(""), 7.0}};
  EXPECT_EQ(FigureCsv(f), "t_s,a_rad,b_N_m\n0,1.2345679e+08,nan\n0.33333333,-2.5e-12,7\n");
}

TEST(GnuplotScript, ReadsTheCsvBesideItAndLabelsEverySeries) {
  const std::string s = GnuplotScript(TwoPanels());
  EXPECT_THAT(s, HasSubstr("if (!exists(\"outfile\")) outfile = 'demo' . '.' . format"));
  EXPECT_THAT(s, HasSubstr("set terminal pngcairo noenhanced size 900,570"));
  EXPECT_THAT(s, HasSubstr("set terminal svg noenhanced size 900,570"));
  EXPECT_THAT(s, HasSubstr("set multiplot layout 2,1 title 'Demo''s figure'"));
  EXPECT_THAT(s, HasSubstr("'demo.csv' using 1:2 with lines lc rgb '#1f77b4' dt 1"));
  EXPECT_THAT(s, HasSubstr("'demo.csv' using 1:3 with lines lc rgb '#d62728' dt 2"));
  EXPECT_THAT(s, HasSubstr("title 'b_with_underscores'"));
  EXPECT_THAT(s, HasSubstr("set ylabel 'b (N*m)'"));
}

TEST(RenderFigure, WritesCsvScriptAndAValidPng) {
  const std::string gnuplot = FindGnuplot();
  // gnuplot is a declared dependency (README set-up command, .ci/run): its absence is a failure.
  ASSERT_FALSE(gnuplot.empty()) << "gnuplot not found; apt-get install gnuplot-nox";
  const std::string dir = test::FreshOutputDir("gnuplot_render");
  const RenderResult r = RenderFigure(dir, TwoPanels(), gnuplot);
  ASSERT_TRUE(r.rendered) << r.message;
  EXPECT_EQ(test::ReadFile(dir + "/demo.csv"), FigureCsv(TwoPanels()));
  EXPECT_EQ(test::ReadFile(dir + "/demo.gp"), GnuplotScript(TwoPanels()));
  const std::string png = test::ReadFile(dir + "/demo.png");
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_GT(png.size(), 10000u);
  // The SVG twin (report.html embeds it).
  const std::string svg = test::ReadFile(dir + "/demo.svg");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.rfind("</svg>"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir + "/demo.png.part"));
}

TEST(RenderFigure, WithoutGnuplotWritesTheDataAndSaysWhy) {
  const std::string dir = test::FreshOutputDir("gnuplot_none");
  const RenderResult r = RenderFigure(dir, TwoPanels(), "");
  EXPECT_FALSE(r.rendered);
  EXPECT_EQ(r.message, "gnuplot is not available");
  EXPECT_TRUE(fs::exists(dir + "/demo.csv"));
  EXPECT_FALSE(fs::exists(dir + "/demo.png"));
}

TEST(RenderFigure, AFailingGnuplotLeavesNoPngAndReportsItsOutput) {
  const std::string dir = test::FreshOutputDir("gnuplot_fail");
  Figure f = TwoPanels();
  f.panels[0].series[0].y_column = 1;
  f.panels[0].series[0].with = "no_such_style";  // gnuplot rejects the plot command
  const RenderResult r = RenderFigure(dir, f, FindGnuplot());
  EXPECT_FALSE(r.rendered);
  EXPECT_THAT(r.message, HasSubstr("gnuplot failed"));
  EXPECT_FALSE(fs::exists(dir + "/demo.png"));
  EXPECT_FALSE(fs::exists(dir + "/demo.png.part"));
  EXPECT_FALSE(fs::exists(dir + "/demo.svg"));
}

TEST(FindGnuplot, HonoursTheEnvironmentOverride) {
  ::setenv("SMCTUNE_GNUPLOT", "/nonexistent/gnuplot", 1);
  EXPECT_EQ(FindGnuplot(), "");
  ::setenv("SMCTUNE_GNUPLOT", "", 1);
  EXPECT_EQ(FindGnuplot(), "");
  ::unsetenv("SMCTUNE_GNUPLOT");
}

}  // namespace
}  // namespace smctune
