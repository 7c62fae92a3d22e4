#pragma once
// `smctune validate`: the paper's published RMSEs, the cases that reproduce them, and the
// tables comparing both (validate.csv, validate.md).

#include <limits>
#include <string>
#include <vector>

#include "smctune/objective/metrics.h"

namespace smctune {

// One simulation of the paper with published gains, read over several windows.
struct ValidationCase {
  std::string plant;
  std::string controller;
  std::string scenario;
  double horizon_s = 0;
  std::vector<TimeWindow> windows;
  // Published RMSE per error signal (name as ErrorSignal gives it, e.g. "e_q1").
  std::vector<std::pair<std::string, double>> paper;
};

std::vector<ValidationCase> PaperValidationCases(const std::string& plant);

struct ValidationRow {
  std::string plant, controller, scenario;
  TimeWindow window;
  std::string signal;  // error signal name
  std::string unit;
  double rmse_paper = 0;
  double rmse_reproduced = 0;
  std::string note;  // the erratum or assumption that explains the difference
  // |RMSE at 100x tighter tolerances - RMSE| / RMSE (NaN: not checked).
  double tight_change = std::numeric_limits<double>::quiet_NaN();
};

// A reproduction run under a changed assumption (not in the CSV; a second table in the .md).
struct SweepCase {
  std::string plant, controller, scenario;
  std::string setting;                 // human-readable, e.g. "k0 = 0.3 1/s"
  std::vector<std::string> overrides;  // config KEY=VALUE
  TimeWindow window;
  std::vector<std::string> signals;    // error signal names, as in ValidationCase::paper
};
std::vector<SweepCase> AssumptionSweeps(const std::string& plant);

struct SweepRow {
  SweepCase sweep;
  std::vector<double> rmse;  // per signal of `sweep.signals`
  std::string status;        // simulation status
  // Largest |RMSE at 100x tighter tolerances - RMSE| / RMSE over the signals (0: not checked).
  double tight_change = 0;
};

// The erratum or assumption behind the difference of a row (docs/models.md: errata and
// assumptions), and what
// the sweeps of the row's case (same plant, controller, scenario, window and signal) measured:
// how far they move its RMSE, whether any moves it toward the paper, and, where none brings it
// within 25 % of the paper, that the rest of the gap is unexplained.
std::string ExplainDifference(const ValidationRow& row, const std::vector<SweepRow>& sweeps);

// Columns: plant,controller,scenario,window_start_s,window_end_s,signal,rmse_paper,rmse_reproduced
std::string ValidateCsv(const std::vector<ValidationRow>& rows);
// `gains`: "" for the published gains, else what the rows ran instead (validate --gains), e.g.
// "tuned_intsmc of results/robot_2dof/gains.json".
std::string ValidateMarkdown(const std::vector<ValidationRow>& rows,
                             const std::vector<SweepRow>& sweeps, const std::string& gains = "");

}  // namespace smctune
