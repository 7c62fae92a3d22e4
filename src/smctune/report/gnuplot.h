#pragma once
// Figures rendered by gnuplot (pngcairo): the only unit that runs gnuplot.
//
// A Figure is data plus a declarative layout (panels stacked vertically, each with its series).
// RenderFigure writes, side by side in one folder,
//   NAME.csv  the plotted data (header row, one column per signal, SI units in the names),
//   NAME.gp   a self-contained gnuplot script reading NAME.csv (`gnuplot NAME.gp` re-renders),
//   NAME.png  the figure, and NAME.svg the same as SVG (report.html inlines it),
// each atomically (gnuplot renders into a temporary file that is renamed on success).

#include <limits>
#include <string>
#include <vector>

namespace smctune {

struct PlotSeries {
  std::string label;           // legend entry
  int x_column = 0;            // 0-based columns of Figure::columns
  int y_column = 0;
  std::string color = "#000000";
  int dash = 1;                // gnuplot dash type: 1 solid, 2 dashed, 3 dotted, ...
  double width = 1.5;
  std::string with = "lines";  // lines, steps, points, linespoints
  int point_type = 7;          // gnuplot pt for points / linespoints (7: filled circle)
  double point_size = 0.6;
};

struct PlotPanel {
  std::string x_label, y_label;  // with units, e.g. "time (s)", "q1 (rad)"
  bool log_y = false;
  std::vector<PlotSeries> series;
  // The x range shown (NaN: autoscaled); the y range then fits the points inside it.
  double x_min = std::numeric_limits<double>::quiet_NaN();
  double x_max = std::numeric_limits<double>::quiet_NaN();
  bool log_x = false;
};

struct Figure {
  std::string name;   // file stem, e.g. "tracking_outputs"
  std::string title;  // one line above the panels
  std::vector<std::string> column_names;
  std::vector<std::vector<double>> columns;  // equal lengths; NaN = no point
  std::vector<PlotPanel> panels;
};

// NAME.csv: 8 significant digits (relative rounding <= 5e-8), "nan" for a missing point.
std::string FigureCsv(const Figure& figure);
std::string GnuplotScript(const Figure& figure);

// The gnuplot executable to use: $SMCTUNE_GNUPLOT if set, else "gnuplot"; empty if it does not
// run (`gnuplot --version` fails).
std::string FindGnuplot();

struct RenderResult {
  bool rendered = false;
  std::string message;  // why not, when not
};

// Writes NAME.csv and NAME.gp into `dir` and, if `gnuplot` is not empty, renders NAME.png and
// NAME.svg (`gnuplot -e "format='svg'" NAME.gp` for the SVG).
// Never throws for a gnuplot failure (the message says what gnuplot printed); throws
// std::runtime_error if a file cannot be written.
RenderResult RenderFigure(const std::string& dir, const Figure& figure, const std::string& gnuplot);

}  // namespace smctune
