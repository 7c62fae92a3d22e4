#include "smctune/report/gnuplot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include <unistd.h>

#include <vector>

#include "smctune/core/atomic_file.h"
#include "smctune/core/subprocess.h"
#include "smctune/core/violations.h"
#include "smctune/core/config_error.h"

namespace smctune {
namespace {

// Quotes text for a single-quoted gnuplot string (a quote is doubled).
std::string GnuplotQuoted(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'') out += '\'';
    out += c;
  }
  return out + "'";
}


constexpr int kPanelHeightPx = 260;
// The report page's column is about 930 px wide in a 1280 px window (html.cc's style): a figure
// that fits it is shown at its own size, so its text keeps the sizes below (>= 10 px; the
// Chromium test checks the rendered scale and the SVGs' font sizes).
constexpr int kWidthPx = 900;
constexpr int kFontPx = 11, kKeyFontPx = 11, kTitleFontPx = 13;
constexpr int kTitleHeightPx = 50;
constexpr int kMinHeightPx = 420;

std::string KeyCommand() {
  return "set key outside right top vertical spacing 1.1 font '," + std::to_string(kKeyFontPx) +
         "'\n";
}

}  // namespace

std::string FigureCsv(const Figure& f) {
  std::ostringstream out;
  for (std::size_t c = 0; c < f.column_names.size(); ++c) {
    out << (c ? "," : "") << f.column_names[c];
  }
  out << "\n";
  const std::size_t rows = f.columns.empty() ? 0 : f.columns.front().size();
  char cell[32];
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < f.columns.size(); ++c) {
      const double v = f.columns[c][r];
      if (std::isfinite(v)) {
        std::snprintf(cell, sizeof(cell), "%.8g", v);
      } else {
        std::snprintf(cell, sizeof(cell), "nan");
      }
      out << (c ? "," : "") << cell;
    }
    out << "\n";
  }
  return out.str();
}

std::string GnuplotScript(const Figure& f) {
  const int panels = static_cast<int>(f.panels.size());
  const int height = std::max(kMinHeightPx, kTitleHeightPx + kPanelHeightPx * panels);
  // Screen fractions: room for the title at the top and for the legend on the right.
  const double top = 1.0 - static_cast<double>(kTitleHeightPx) / height;
  const double bottom = 58.0 / height;
  const double spacing = 55.0 / height;
  std::ostringstream s;
  s << "# " << f.title << "\n"
    << "# Written by smctune report; re-render with `gnuplot " << f.name << ".gp`.\n"
    << "if (!exists(\"format\")) format = 'png'\n"
    << "if (!exists(\"outfile\")) outfile = " << GnuplotQuoted(f.name) << " . '.' . format\n"
    << "if (format eq 'svg') {\n"
    << "  set terminal svg noenhanced size " << kWidthPx << "," << height << " font 'sans," << kFontPx
    << "' background '#ffffff'\n"
    << "} else {\n"
    << "  set terminal pngcairo noenhanced size " << kWidthPx << "," << height << " font 'sans,"
    << kFontPx << "'\n"
    << "}\n"
    << "set output outfile\n"
    << "set datafile separator ','\n"
    << "set grid\n"
    << KeyCommand()
    << "set multiplot layout " << panels << ",1 title " << GnuplotQuoted(f.title)
    << " font '," << kTitleFontPx << "' margins 0.10,0.76," << bottom << "," << top << " spacing 0.08," << spacing
    << "\n";
  // A legend only where it differs from the one above (the gain sets repeat in every panel).
  const auto labels = [](const PlotPanel& p) {
    std::vector<std::string> l;
    for (const auto& ser : p.series) l.push_back(ser.label);
    return l;
  };
  // (x is linear unless a panel asks: figures without a log x keep their scripts unchanged)
  bool any_log_x = false;
  for (const auto& p : f.panels) any_log_x = any_log_x || p.log_x;
  for (std::size_t k = 0; k < f.panels.size(); ++k) {
    const PlotPanel& p = f.panels[k];
    if (k > 0) {
      s << (labels(p) == labels(f.panels[k - 1]) ? "unset key\n"
                                                 : KeyCommand());
    }
    s << "set xlabel " << GnuplotQuoted(p.x_label) << "\n"
      << "set ylabel " << GnuplotQuoted(p.y_label) << "\n"
      << (p.log_y ? "set logscale y\n" : "unset logscale y\n")
      << (p.log_x ? "set logscale x\n" : any_log_x ? "unset logscale x\n" : "")
      << "set xrange [" << (std::isnan(p.x_min) ? std::string("*") : FormatNumber(p.x_min)) << ":"
      << (std::isnan(p.x_max) ? std::string("*") : FormatNumber(p.x_max)) << "]\n";
    s << "plot ";
    for (std::size_t i = 0; i < p.series.size(); ++i) {
      const auto& ser = p.series[i];
      s << (i ? ", \\\n     " : "") << GnuplotQuoted(f.name + ".csv") << " using "
        << ser.x_column + 1 << ":" << ser.y_column + 1 << " with " << ser.with << " lc rgb "
        << GnuplotQuoted(ser.color) << " dt " << ser.dash << " lw " << ser.width
        << (ser.with == "points" || ser.with == "linespoints"
                ? " pt " + std::to_string(ser.point_type) + " ps " + FormatNumber(ser.point_size)
                : std::string())
        << " title " << GnuplotQuoted(ser.label);
    }
    s << "\n";
  }
  s << "unset multiplot\n";
  return s.str();
}

std::string FindGnuplot() {
  const char* env = std::getenv("SMCTUNE_GNUPLOT");
  const std::string exe = env != nullptr ? env : "gnuplot";
  if (exe.empty()) return "";
  std::string output;
  return RunProcess("", {exe, "--version"}, &output) == 0 ? exe : "";
}

RenderResult RenderFigure(const std::string& dir, const Figure& f, const std::string& gnuplot) {
  SMCTUNE_CHECK(!f.panels.empty() && f.column_names.size() == f.columns.size());
  WriteFileAtomically(dir + "/" + f.name + ".csv", FigureCsv(f));
  WriteFileAtomically(dir + "/" + f.name + ".gp", GnuplotScript(f));
  RenderResult result;
  if (gnuplot.empty()) {
    result.message = "gnuplot is not available";
    return result;
  }
  // Named like WriteFileAtomically's temporaries, so that the next run into a folder removes
  // one a killed run left behind (FolderLock::RemoveStaleTemporaries). PNG for report.md, SVG
  // (it zooms) for report.html.
  for (const std::string format : {"png", "svg"}) {
    const std::string part = "." + f.name + "." + format + ".tmp." + std::to_string(::getpid());
    std::string output;
    const int status =
        RunProcess(dir, {gnuplot, "-e", "format='" + format + "'; outfile='" + part + "'", f.name + ".gp"},
            &output);
    std::error_code ec;
    if (status != 0) {
      std::filesystem::remove(dir + "/" + part, ec);
      result.message = "gnuplot failed (status " + std::to_string(status) + "): " + output;
      return result;
    }
    std::filesystem::rename(dir + "/" + part, dir + "/" + f.name + "." + format, ec);
    if (ec) throw std::runtime_error("cannot rename " + dir + "/" + part + ": " + ec.message());
  }
  result.rendered = true;
  return result;
}

}  // namespace smctune
