#include "smctune/tuning/accuracy_guard.h"

#include <cmath>

#include "smctune/core/param_spec.h"
#include "smctune/tuning/search_space.h"
#include "smctune/tuning/tuning_problem.h"

namespace smctune {

std::vector<std::pair<std::string, SimulationOptions>> AccuracyReferences(
    const SimulationOptions& simulation, double factor) {
  const auto label = [](const SimulationOptions& o) {
    return std::string(ToString(o.method)) + ", rel_tol " + FormatSignificant(o.rel_tol, 6) +
           ", abs_tol " + FormatSignificant(o.abs_tol, 6);
  };
  SimulationOptions tight = simulation;
  tight.rel_tol *= factor;
  tight.abs_tol *= factor;
  std::vector<std::pair<std::string, SimulationOptions>> references = {{label(tight), tight}};
  if (tight.method != IntegrationMethod::kAdams) {
    SimulationOptions adams = tight;
    adams.method = IntegrationMethod::kAdams;
    references.emplace_back(label(adams), adams);
  }
  return references;
}

bool CompareNumber(double value, double reference, const std::string& where,
                   const std::string& label, AccuracyCheck* check) {
  ++check->compared;
  const double d = value == reference ? 0.0 : std::abs(value - reference) / std::abs(reference);
  // NaN (a non-finite number at one setting) counts as the largest difference.
  if (!(d <= check->max_relative_difference) || check->where.empty()) {
    check->max_relative_difference = std::isnan(d) ? HUGE_VAL : d;
    check->member = check->channel = -1;
    check->where = where;
    check->reference = label;
    return true;
  }
  return false;
}

void CompareOutcome(bool ok, bool reference_ok, const std::string& where, const std::string& label,
                    AccuracyCheck* check, const std::string& reason) {
  if (ok == reference_ok) return;
  check->flagged = true;
  check->note += (check->note.empty() ? "" : "; ") + where + " " +
                 (ok ? "fails" : "succeeds") + " with " + label +
                 (reason.empty() ? "" : " (" + std::string(ok ? "" : "fails at the tuning's: ") +
                                            reason + ")");
}

namespace {

// The message of `label`'s failed run in `e` ("" if it did not fail).
std::string FailureOf(const GainEvaluation& e, const std::string& label) {
  const std::string prefix = label + ": ";
  for (const auto& f : e.failures) {
    if (f.rfind(prefix, 0) == 0) return f.substr(prefix.size());
  }
  return "";
}

}  // namespace

void FinishAccuracyCheck(AccuracyCheck* check) {
  check->run = true;
  if (check->max_relative_difference > check->bound) {
    check->flagged = true;
    check->note = (check->note.empty() ? "" : check->note + "; ") + check->where + " differs by " +
                  FormatSignificant(check->max_relative_difference, 3) + " (relative) from " +
                  check->reference;
  }
}

void MergeAccuracyCheck(const AccuracyCheck& part, AccuracyCheck* total) {
  if (!part.run) return;
  total->run = true;
  total->bound = part.bound;
  total->compared += part.compared;
  total->flagged = total->flagged || part.flagged;
  if (!part.note.empty()) total->note += (total->note.empty() ? "" : "; ") + part.note;
  if (part.compared > 0 &&
      (part.max_relative_difference > total->max_relative_difference || total->where.empty())) {
    total->max_relative_difference = part.max_relative_difference;
    total->member = part.member;
    total->channel = part.channel;
    total->where = part.where;
    total->reference = part.reference;
  }
}

AccuracyCheck CheckEvaluationAccuracy(const TuningProblem& problem, const TuningOptions& options,
                                      const Controller& controller,
                                      const std::vector<TuningScenario>& members,
                                      const Gains& gains, const GainEvaluation& evaluation) {
  RobustObjectiveOptions objective_options = problem.objective;
  objective_options.threads = options.threads;
  AccuracyCheck check;
  check.bound = options.accuracy_bound;
  for (const auto& [label, simulation] :
       AccuracyReferences(problem.simulation, options.accuracy_factor)) {
    RobustObjective objective(controller, members, SearchSpace(controller, problem), simulation,
                              objective_options);
    const GainEvaluation reference = objective.Evaluate(gains);
    for (std::size_t s = 0; s < members.size() && s < evaluation.rmse.size(); ++s) {
      const bool ok = !evaluation.effort[s].empty(), reference_ok = !reference.effort[s].empty();
      CompareOutcome(ok, reference_ok, members[s].label, label, &check,
                     FailureOf(ok ? reference : evaluation, members[s].label));
      if (!ok || !reference_ok) continue;
      const auto& outputs = members[s].plants.truth->shape().outputs;
      for (std::size_t c = 0; c < evaluation.rmse[s].size(); ++c) {
        if (CompareNumber(evaluation.rmse[s][c], reference.rmse[s][c],
                          "RMSE of " + outputs[c].name + " on " + members[s].label, label, &check)) {
          check.member = static_cast<int>(s);
          check.channel = static_cast<int>(c);
        }
      }
    }
  }
  FinishAccuracyCheck(&check);
  return check;
}

}  // namespace smctune
