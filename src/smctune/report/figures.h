#pragma once
// The report's figures as data (gnuplot.h renders them): per tuned scenario outputs vs
// reference, errors, inputs, sliding variables and physical states of every gain set; the
// tuning convergence; the held-out score distribution.

#include <string>
#include <vector>

#include "smctune/report/report_data.h"

namespace smctune {

// Series per figure are decimated to at most this many points.
constexpr int kMaxFigurePoints = 2001;

// "name (unit)", or the name alone for a dimensionless signal.
std::string Labelled(const SignalInfo& signal);

// The five figures of one scenario's nominal runs.
std::vector<Figure> ScenarioFigures(const std::string& plant_name, const NominalRuns& runs,
                                    const std::vector<ReportGainSet>& sets);
// Best robust cost vs objective evaluations: the global stage's running best, then the local
// stage's per-iteration (frozen-weight) cost, for every tuned set; the published sets' costs as
// horizontal references.
Figure ConvergenceFigure(const TuningResult& tuning, const std::vector<ReportGainSet>& sets);
// The accuracy-effort front (TuningResult::pareto): worst score against effort per controller,
// the sweep's points within their limits as a line (in effort order), the published and tuned
// sets as points. Call only with a front.
Figure ParetoFigure(const TuningResult& tuning, const std::vector<ReportGainSet>& sets);
// ECDF of the held-out scores per scenario and gain set.
Figure HeldOutFigure(const std::vector<std::string>& scenario_names, const HeldOutResult& held_out,
                     const std::vector<ReportGainSet>& sets);

}  // namespace smctune
