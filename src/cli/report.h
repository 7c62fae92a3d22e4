#pragma once
// `smctune report DIR`: the comparison report of a tune run (DIR/gains.json).
//
// Writes DIR/report.md (summary, tables, figures inline), DIR/held_out.csv (every held-out case
// and gain set) and DIR/figures/NAME.{png,csv,gp}. The gain sets are re-simulated from the
// effective config stored in gains.json, so the report needs nothing else:
//   * on the nominal member of each tuned scenario: outputs vs reference, errors, inputs, sliding
//     variables and physical states of every gain set (the paper's figures);
//   * on the held-out set (BuildHeldOutSet): mean, 95th percentile and worst score and RMSE;
//   * the tuning's convergence and the sensitivity at the optimum (from gains.json).
// Without gnuplot the report is still written, with its tables, and says which figures were
// skipped and how to install gnuplot.

#include <iosfwd>
#include <string>
#include <vector>

#include "src/cli/tune.h"
#include "src/report/json_io.h"

namespace smctune {

// Returns 0, or 1 if a gain set failed on a nominal scenario (the report is written anyway).
int RunReportCommand(const TuneConfig& config, const TuneReport& tuned, const std::string& dir,
                     bool quiet, std::ostream& out, std::ostream& err);

// The q-quantile of finite values by linear interpolation between order statistics
// (Hyndman-Fan type 7, the default of R and NumPy); NaN if there are none.
double Quantile(std::vector<double> values, double q);

// One or more sentences interpreting the sensitivity of a tuned gain set, generated from the
// numbers: the most influential gain, gains held at a search bound, and each poorly determined
// direction in ln g with the gains it mixes ("lambda and K are nearly collinear") and the factor
// along it that raises the cost by only 1 %. `max_type_aggregate` (worst case, CVaR): explain a
// non-zero slope at a kink where several members tie.
std::string SensitivityInterpretation(const GainSetReport& set,
                                      const std::vector<SearchDimension>& space,
                                      bool max_type_aggregate);

}  // namespace smctune
