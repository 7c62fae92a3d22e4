#pragma once
// Writers of the comparison report: report.md, held_out.csv and figures/ (RenderFigure).

#include <string>
#include <vector>

#include "smctune/report/report_data.h"

namespace smctune {

// One or more sentences interpreting the sensitivity of a tuned gain set, generated from the
// numbers: the most influential gain, gains held at a search bound, and each poorly determined
// direction in ln g with the gains it mixes ("lambda and K are nearly collinear") and the factor
// along it that raises the cost by only 1 %. `max_type_aggregate` (worst case, CVaR): explain a
// non-zero slope at a kink where several members tie.
std::string SensitivityInterpretation(const GainSetResult& set,
                                      const std::vector<SearchDimension>& space,
                                      bool max_type_aggregate);

// A gain set's J (sqrt of the aggregate of the members' scores) as the summary prints it, or,
// where its run fails on a member (no aggregate: the cost is the failure penalty), "fails on N
// of M members".
std::string ObjectiveSummary(const GainEvaluation& e, std::size_t members);

// held_out.csv: every held-out case and gain set (score and RMSE per channel).
std::string HeldOutCsv(const ReportData& data);

// The markdown table of a seed study: cost per seed, reference, spread, best known, worst gap
// (the report's section and `smctune seed-study`'s output).
std::string SeedStudyTable(const SeedStudyResult& study);
// The global budgets a study compared: "250 global evaluations; the reference 2500", or per set
// where a controller has its own stages ("tuned_intsmc 250, the reference 2500; tuned_ntsmc
// 750, the reference 7500 global evaluations").
std::string SeedStudyBudgets(const SeedStudyResult& study);

struct RenderedFigures {
  std::vector<RenderResult> results;  // per ReportData::figures
  std::string gnuplot;                // the executable used; empty: not found
  std::vector<std::string> skipped;   // names of the figures not rendered
};

// report.md. `dir` is the folder named in its text (`smctune report DIR`).
std::string ReportMarkdown(const ReportData& data, const RenderedFigures& figures,
                           const std::string& dir);

// Writes DIR/figures/NAME.{csv,gp,png}, DIR/held_out.csv and DIR/report.md, each atomically.
// Without gnuplot the figures' CSV and scripts are written and the report says what was
// skipped. Throws std::runtime_error if a file cannot be written.
// `progress` (may be empty) is told ("figures", drawn, in all) before and after each figure.
RenderedFigures WriteReport(const ReportData& data, const std::string& dir,
                            const ReportProgress& progress = {});

}  // namespace smctune
