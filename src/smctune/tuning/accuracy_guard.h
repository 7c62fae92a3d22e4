#pragma once
// The accuracy guard (docs/accuracy.md). A number smctune reports is confirmed by simulating it
// again at
// TuningOptions::accuracy_factor times the tolerances and, where the problem integrates with
// BDF, with Adams as well (BDF's difference-quotient Jacobian is the suspect there). A relative
// difference above TuningOptions::accuracy_bound, or a run that succeeds at one setting and fails
// at the other, flags the number. Used on every gain set's evaluation on the tuning set, on the
// adversarial worst cases (tune.h) and on the held-out set and nominal tables (report_data.h).

#include <string>
#include <utility>
#include <vector>

#include "smctune/model/controller.h"
#include "smctune/objective/robust_objective.h"
#include "smctune/sim/simulation_options.h"

namespace smctune {

struct TuningProblem;
struct TuningOptions;

struct AccuracyCheck {
  bool run = false;
  int compared = 0;                    // numbers compared (over every reference)
  double max_relative_difference = 0;  // over every number compared
  int member = -1, channel = -1;       // where it is largest, for a member's RMSE (-1: other)
  std::string where;                   // the same in words: "RMSE of e_x_p on tracking, nominal"
  std::string reference;               // the settings compared with, e.g. "adams, rel_tol 1e-08"
  double bound = 0;                    // TuningOptions::accuracy_bound
  // Above the bound, or a run that succeeds at one setting and fails at the other.
  bool flagged = false;
  std::string note;                    // what was flagged ("" if nothing)
};

// The reference settings of `simulation` with their labels: its tolerances times `factor`, and
// the same with Adams unless it integrates with Adams.
std::vector<std::pair<std::string, SimulationOptions>> AccuracyReferences(
    const SimulationOptions& simulation, double factor);

// Accumulates |value - reference| / |reference| (0 where both are 0) into `check`; true if it
// is the largest difference so far (its place is then `where`).
bool CompareNumber(double value, double reference, const std::string& where,
                   const std::string& label, AccuracyCheck* check);
// A run that succeeds at one setting and fails at the other flags the check; `reason` (the
// failing run's message, "" if unknown) goes into the note.
void CompareOutcome(bool ok, bool reference_ok, const std::string& where, const std::string& label,
                    AccuracyCheck* check, const std::string& reason = "");
// Flags the check if its largest difference exceeds the bound, and completes the note.
void FinishAccuracyCheck(AccuracyCheck* check);

// The per-member, per-channel RMSEs of `evaluation` (of `gains` on `members`, at
// problem.simulation) against the same gains evaluated at every reference setting.
AccuracyCheck CheckEvaluationAccuracy(const TuningProblem& problem, const TuningOptions& options,
                                      const Controller& controller,
                                      const std::vector<TuningScenario>& members,
                                      const Gains& gains, const GainEvaluation& evaluation);

// Merges `part` into `total` (the largest difference and its place, the notes, the counts).
void MergeAccuracyCheck(const AccuracyCheck& part, AccuracyCheck* total);

}  // namespace smctune
