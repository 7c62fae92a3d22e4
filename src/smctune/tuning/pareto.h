#pragma once
// The accuracy-effort trade-off of a tuning (tune.pareto = on): for each tuned controller, the
// worst-case tracking score against one effort measure, traced by an epsilon-constraint sweep.
//
// Per limit factor f (ParetoOptions::factors): on every member of the tuning set
// and every input, the chosen measure (max |u|, RMS u or TV/s of u) is limited to f times the
// published INTSMC gains' value on that member (else the controller's own tuned value), every
// other effort limit is lifted (the command range stays: a command the input cannot follow is
// never a trade-off), and Ceres refines the gains from the previous point (the first from the
// tuned set) at the local stage's tolerances. The sweep runs in two branches from the tuned set
// (which is a point at its own effort): the factors above its effort ascending, those below
// descending; each point starts from its neighbour or the tuned gains, whichever costs less
// under its limit. Each point is then evaluated at the problem's simulation settings. The
// published sets are points too (no limit); dominated points are marked. With
// ParetoOptions::stop_at_unreached the tighter branch ends at its first point that does not get
// within its limit; its remaining factors are listed as skipped.
//
// A point is a local optimum from its neighbour, not a global search per point: the front is
// the trade-off reachable from the tuned gains. It is an upper bound on the true front.

#include <atomic>
#include <string>
#include <vector>

#include "smctune/objective/robust_objective.h"
#include "smctune/tuning/accuracy_guard.h"
#include "smctune/tuning/tuning_problem.h"  // ParetoOptions

namespace smctune {

struct ParetoPoint {
  std::string controller;
  std::string gain_set;  // a published or the tuned set's name, or "" for a point of the sweep
  double factor = 0;     // the limit factor (published sets: 0, no limit; tuned: its effort)
  Gains gains;
  // The measure over every member and input, relative to the reference: max_{s,j} m_sj / ref_sj.
  double effort = 0;
  double worst_score = 0;             // max_s J_s
  std::vector<double> worst_rmse;     // per channel, max over members (output unit)
  double cost = 0;                    // the sweep objective at the point (published: 0)
  bool ok = false;                    // every member's run succeeded
  bool within_limit = false;          // effort <= factor * (1 + limit_tolerance); published: true
  bool dominated = false;             // another point of the controller has no more effort and no
                                      // higher worst score (one strictly lower), within its limit
  long evaluations = 0;               // objective evaluations of the point's refinement
  AccuracyCheck accuracy;             // the accuracy guard of its RMSEs (if accuracy_check)
};

// A tighter factor of the sweep not run (ParetoOptions::stop_at_unreached): a looser point of
// its branch did not get within its own limit.
struct ParetoSkip {
  std::string controller;
  double factor = 0;
  double unreached_factor = 0;  // the point that ended the branch: its limit factor
  double unreached_effort = 0;  // and the effort it ended at (NaN: undefined, a run failed)
};

struct ParetoFront {
  EffortMeasure measure = EffortMeasure::kRms;
  std::string reference;  // "published_intsmc" or, without one, "tuned_<controller>" per point
  // Per controller: the published set, the tuned set, then the sweep (looser, then tighter).
  std::vector<ParetoPoint> points;
  std::vector<ParetoSkip> skipped;  // in sweep order
};

struct GainSetResult;
class TuningObserver;

// The sweep for every tuned set of `sets` on `members` (their limits are restored after).
// `published_intsmc`: the published INTSMC's evaluation on the members (ok = false if none).
ParetoFront TraceParetoFront(const TuningProblem& problem, const TuningOptions& options,
                             std::vector<TuningScenario>& members,
                             const GainEvaluation& published_intsmc,
                             const std::vector<GainSetResult>& sets,
                             const std::atomic<bool>* stop, TuningObserver* observer = nullptr);

}  // namespace smctune
