// report.html: the markdown subset converts as it should (unit), and the committed reports of
// both seed plants render in headless Chromium with a clean console, every figure decoded and
// their tables present (the page's own load-time check, read from the DOM), plus a screenshot.

#include "smctune/report/html.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "tests/test_util.h"

namespace smctune {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

TEST(Html, Base64MatchesRfc4648Vectors) {
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Base64(std::string("\xff\x00\x10", 3)), "/wAQ");
}

TEST(Html, ConvertsTheReportsMarkdownSubset) {
  const std::string dir = test::FreshOutputDir("html/unit");
  fs::create_directories(dir + "/figures");
  std::ofstream(dir + "/figures/a.svg") << "<svg xmlns=\"http://www.w3.org/2000/svg\"/>";
  const std::string md =
      "# smctune report — x\n\nIntro with `code <x>` & **bold** and *it*.\n\n## Summary\n\n"
      "- **Winner: a**: J = 0.9\n- second\n\n## Table\n\n| a | max \\|u\\| |\n|---|---|\n"
      "| 1 < 2 | [link](held_out.csv) |\n\n![a](figures/a.png)\n";
  const std::string html = ReportHtml(md, dir, {{"tuned_x", "name = x\nK = 2\n"}});
  EXPECT_THAT(html, HasSubstr("<title>smctune report — x</title>"));
  EXPECT_THAT(html, HasSubstr("<code>code &lt;x&gt;</code> &amp; <strong>bold</strong> and <em>it</em>"));
  EXPECT_THAT(html, HasSubstr("<li><strong>Winner: a</strong>: J = 0.9</li>\n<li>second</li>"));
  EXPECT_THAT(html, HasSubstr("<th>a</th><th>max |u|</th>"));
  EXPECT_THAT(html, HasSubstr("<td>1 &lt; 2</td><td><a href=\"held_out.csv\">link</a></td>"));
  // The SVG beside the PNG, embedded.
  EXPECT_THAT(html, HasSubstr("src=\"data:image/svg+xml;base64," +
                              Base64("<svg xmlns=\"http://www.w3.org/2000/svg\"/>") + "\""));
  EXPECT_THAT(html, HasSubstr("<a href=\"#summary-"));
  EXPECT_THAT(html, HasSubstr("<pre id=\"copy-0\">name = x\nK = 2\n</pre>"));
  EXPECT_THAT(html, Not(HasSubstr("figures/a.png")));
}

// Runs `command`; its standard output (stderr to `err_path`).
std::string Capture(const std::string& command, int* status) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return out;
  char buffer[65536];
  for (std::size_t n; (n = fread(buffer, 1, sizeof buffer, pipe)) > 0;) out.append(buffer, n);
  *status = pclose(pipe);
  return out;
}

class CommittedHtmlReport : public ::testing::TestWithParam<std::string> {};

TEST_P(CommittedHtmlReport, RendersInHeadlessChromiumWithACleanConsole) {
  int status = 0;
  Capture("command -v chromium > /dev/null 2>&1", &status);
  if (status != 0) GTEST_SKIP() << "chromium is not installed (apt-get install chromium; .ci/run does)";
  const std::string dir = std::string(SMCTUNE_SOURCE_DIR) + "/results/" + GetParam();
  const std::string page = dir + "/report.html";
  ASSERT_TRUE(fs::exists(page)) << page;
  const std::string out = test::FreshOutputDir("html/" + GetParam());
  fs::create_directories(out);
  const std::string flags =
      " --headless=new --no-sandbox --disable-gpu --no-first-run --user-data-dir=" + out +
      "/profile --virtual-time-budget=10000 ";
  const std::string log = out + "/chromium.log";
  // The first screen of a 1280 x 800 window: the results card in it, nothing wider than it.
  const std::string dom =
      Capture("chromium" + flags + "--window-size=1280,800 --enable-logging=stderr --v=0 "
                  "--dump-dom 'file://" + page +
                  "' 2> '" + log + "'",
              &status);
  ASSERT_EQ(status, 0) << test::ReadFile(log);
  // The page's load-time check: every figure decoded, tables present.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(dom, m, std::regex("data-selfcheck=\"([^\"]*)\"")))
      << "the page's check did not run (JavaScript failed?)";
  const std::string check = m[1];
  EXPECT_EQ(check.rfind("ok ", 0), 0u) << check;
  // As many figures as report.md shows.
  const std::string md = test::ReadFile(dir + "/report.md");
  std::size_t figures = 0;
  for (std::size_t at = 0; (at = md.find("![", at)) != std::string::npos; ++at) ++figures;
  EXPECT_THAT(check, HasSubstr(" figures=" + std::to_string(figures) + " broken=0 "));
  EXPECT_THAT(check, HasSubstr(" card=1 overflowing=0 "));
  EXPECT_GT(figures, 5u);
  // Figure text legible where the page shows it: the smallest font of the embedded SVGs times
  // the scale each is rendered at, >= 10 px.
  ASSERT_TRUE(std::regex_search(check, m, std::regex(" figure_text_px=([0-9.]+)"))) << check;
  EXPECT_GE(std::stod(m[1]), 10.0) << check;
  // A clean console: the page logs nothing, so any console line is an error or a warning.
  const std::string console = test::ReadFile(log);
  EXPECT_THAT(console, Not(HasSubstr(":CONSOLE"))) << console;
  // A screenshot of the top of the page (for a human to look at; not compared).
  Capture("chromium" + flags + "--window-size=1280,1600 --screenshot='" + out +
              "/screenshot.png' 'file://" + page + "' > /dev/null 2>&1",
          &status);
  EXPECT_EQ(status, 0);
  EXPECT_GT(fs::file_size(out + "/screenshot.png"), 10000u);
  RecordProperty("selfcheck", check);
}

INSTANTIATE_TEST_SUITE_P(SeedPlants, CommittedHtmlReport,
                         ::testing::Values("robot_2dof", "hydraulic_axis"));

}  // namespace
}  // namespace smctune
