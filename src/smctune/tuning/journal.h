#pragma once
// The journal of a tuning: what an interrupted run resumes from (`smctune tune --resume DIR`).
//
// Tune records, as it goes, every Cost() of the searches (RobustObjective's CostMemo) and every
// local start it finishes; a later Tune of the same problem and options, given the journal,
// takes those from it instead of simulating again. As every stage is deterministic for given
// costs (seeded NLopt, Ceres, results independent of the thread count), the resumed run makes
// the same calls, finds them recorded up to where the first run stopped, and ends with the
// same result. A local start in progress when the run stopped is evaluated again: its residual
// vectors (one per output sample and member) are too large to record. The constrained polish
// (local.polish_form = constrained: RobustObjective::ConstrainedForm, not Cost) is simulated
// again, deterministically, as is what follows the searches (final evaluations, sensitivity,
// adversarial check, accuracy guard).
//
// The file format and its writing are the report layer's (report/journal_file.h).

#include <Eigen/Core>
#include <string>

#include "smctune/objective/robust_objective.h"
#include "smctune/optim/local_refine.h"

namespace smctune {

struct LocalStartRecord {
  LocalRefineResult result;
  long objective_evaluations = 0;  // the objective's evaluations over the start
  double best_cost = 0;            // the objective's best cost after it (progress)
};

class TuningJournal : public CostMemo {
 public:
  // A local start finished under `context` from exactly `start` (bit for bit), if recorded.
  virtual bool FindLocalStart(const std::string& context, const Eigen::VectorXd& start,
                              LocalStartRecord* out) = 0;
  virtual void RecordLocalStart(const std::string& context, const Eigen::VectorXd& start,
                                const LocalStartRecord& record) = 0;
  // A stage boundary, e.g. ("ntsmc", "global begins"): for a reader following the run.
  virtual void RecordStage(const std::string& controller, const std::string& event) = 0;
};

}  // namespace smctune
