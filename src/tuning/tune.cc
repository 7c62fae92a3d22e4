#include "smctune/tuning/tune.h"

#include <chrono>
#include <utility>

#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/search_space.h"

namespace smctune {
namespace {

using Clock = std::chrono::steady_clock;

// A direction in ln g whose singular value is below this fraction of the largest one is
// reported as poorly determined by the objective.
constexpr double kPoorlyDeterminedRatio = 1e-2;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

GainSetResult Describe(const std::string& name, const Controller& controller, const Gains& gains,
                       const GainEvaluation& evaluation) {
  GainSetResult r;
  r.name = name;
  r.controller = std::string(controller.name());
  for (const auto& s : controller.gain_specs()) {
    r.gain_names.push_back(s.name);
    r.gain_units.push_back(s.unit);
  }
  r.gains = gains;
  r.evaluation = evaluation;
  return r;
}

// The scenario set, signals and limits of the result (everything but the gain sets).
TuningResult DescribeSet(const TuningProblem& problem, const TuningOptions& options,
                         const ScenarioSet& set) {
  TuningResult result;
  result.plant = problem.plant->name;
  result.seed = options.global.seed;
  result.limits = set.limits;
  for (const auto& m : set.members) {
    result.scenario_labels.push_back(m.label);
    result.scenario_names.push_back(m.scenario.name);
    result.scenario_truth.push_back(m.truth);
    result.scenario_windows.push_back({m.window.start_s, m.window.end_s});
    result.normalisation.push_back(m.normalisation);
  }
  const auto& shape = set.members.front().plants.truth->shape();
  for (const auto& u : shape.inputs) {
    result.input_names.push_back(u.name);
    result.input_units.push_back(u.unit);
  }
  for (const auto& y : shape.outputs) {
    result.output_names.push_back(y.name);
    result.output_units.push_back(y.unit);
  }
  return result;
}

// Forwards the objective's per-evaluation progress to the observer.
void Observe(RobustObjective& objective, TuningObserver* observer) {
  if (observer == nullptr) {
    objective.set_progress(nullptr);
  } else {
    objective.set_progress([observer](long done, double best) { observer->OnEvaluation(done, best); });
  }
}

// One controller: global stage from `start`, local stage, final evaluation, sensitivity.
// Sets *interrupted if a stop was requested.
GainSetResult TuneController(const TuningProblem& problem, const TuningOptions& options,
                             const Controller& controller, RobustObjective& objective,
                             const Gains& start, TuningObserver* observer, bool* interrupted) {
  static TuningObserver silent;
  TuningObserver& watch = observer != nullptr ? *observer : silent;
  const std::string name(controller.name());
  SimulationOptions tight = problem.simulation;
  tight.rel_tol = options.local_rel_tol;
  tight.abs_tol = options.local_abs_tol;
  const auto t0 = Clock::now();
  Observe(objective, observer);
  watch.OnStageStart(name, TuningStage::kGlobal, options.global.algorithm,
                     options.global.max_evaluations);
  GlobalSearchResult global = RunGlobalSearch(objective, objective.Encode(start), options.global);
  watch.OnStageEnd();
  Eigen::VectorXd best = global.x;
  *interrupted = global.interrupted;
  LocalRefineResult local;
  bool local_run = false;
  if (options.local_enabled && !*interrupted) {
    objective.set_simulation(tight);
    const long before = objective.evaluations();
    watch.OnStageStart(name, TuningStage::kLocal, "Ceres",
                       before + (2L * objective.num_parameters() + 1) * options.local.max_iterations);
    local = RunLocalRefine(objective, best, options.local);
    watch.OnStageEnd();
    local_run = true;
    *interrupted = objective.StopRequested();
    if (local.accepted) best = local.x;
    objective.set_simulation(problem.simulation);
  }
  const Gains gains = objective.Decode(best);
  GainSetResult r = Describe("tuned_" + name, controller, gains, objective.Evaluate(gains));
  r.tuned = true;
  r.global = std::move(global);
  r.local = std::move(local);
  r.local_run = local_run;
  r.evaluations = objective.evaluations();
  if (!*interrupted) {
    // Sensitivity at the tuned gains, with the weights of the aggregate at that point and the
    // local stage's tolerances (the Jacobian is a difference quotient of the simulations).
    objective.set_simulation(tight);
    objective.FreezeWeights(best);
    std::vector<bool> log_coordinates;
    for (const auto& d : SearchSpace(controller, problem)) log_coordinates.push_back(d.log_scale);
    r.sensitivity_run =
        AnalyseSensitivity(objective, best, gains, log_coordinates, options.local.relative_step,
                           kPoorlyDeterminedRatio, &r.sensitivity);
    objective.set_simulation(problem.simulation);
  }
  r.wall_time_s = Seconds(t0);
  return r;
}

}  // namespace

TuningResult Tune(const TuningProblem& problem, const TuningOptions& options,
                  TuningObserver* observer, const std::atomic<bool>* stop) {
  const auto start = Clock::now();
  ValidateTuningProblem(problem);
  const ScenarioSet set = BuildNormalisedScenarioSet(problem, options.threads);
  TuningResult result = DescribeSet(problem, options, set);
  RobustObjectiveOptions objective_options = problem.objective;
  objective_options.threads = options.threads;

  std::vector<GainSetResult> tuned;
  for (const auto& name : problem.controllers) {
    const auto controller = MakeTuningController(problem, name);
    RobustObjective objective(*controller, set.members, SearchSpace(*controller, problem),
                              result.limits, problem.simulation, objective_options);
    objective.set_stop_flag(stop);
    Gains start_gains;
    if (HasPresetGains(*problem.plant, *controller)) {
      start_gains = PresetGains(*problem.plant, *controller);
      result.gain_sets.push_back(Describe("published_" + name, *controller, start_gains,
                                          objective.Evaluate(start_gains)));
    } else {
      const Eigen::VectorXd mid = 0.5 * (objective.lower_bounds() + objective.upper_bounds());
      start_gains = objective.Decode(mid);
    }
    bool interrupted = false;
    tuned.push_back(TuneController(problem, options, *controller, objective, start_gains,
                                   observer, &interrupted));
    if (interrupted) {
      result.interrupted = true;
      break;
    }
  }
  for (auto& t : tuned) result.gain_sets.push_back(std::move(t));
  result.wall_time_s = Seconds(start);
  return result;
}

}  // namespace smctune
