#include "smctune/tuning/tune.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <utility>

#include "smctune/core/parallel.h"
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


// The robust costs of a tuned set and of the gains it is compared with (the published set, or
// before a re-tuning its own previous gains), where the comparison is fair: where the local
// stage ran, at its tolerances, at which it chose the point; else the final evaluations, at the
// tuning's. At the tuning's looser tolerances an inaccurate integration can rank the two the
// other way (docs/accuracy.md). Measured: robot NTSMC, seed 3, 1000 global evaluations, BDF at
// rel_tol
// 1e-6 put the local stage's point at >= 0.6337, the published cost, while it costs 0.5357 at
// 1e-8, and the published gains were silently kept. The reported numbers stay at the tuning's
// tolerances, where the accuracy guard checks them.
std::pair<double, double> ComparableCosts(RobustObjective& objective, const GainSetResult& tuned,
                                          const Gains& other, const GainEvaluation& evaluation,
                                          const SimulationOptions& tight) {
  if (!tuned.local_run) return {tuned.evaluation.cost, evaluation.cost};
  const SimulationOptions saved = objective.simulation();
  objective.set_simulation(tight);
  const std::pair<double, double> costs = {objective.Evaluate(tuned.gains).cost,
                                           objective.Evaluate(other).cost};
  objective.set_simulation(saved);
  return costs;
}

// The signals of the result (everything but the members and the gain sets).
TuningResult DescribeSignals(const TuningProblem& problem, const TuningOptions& options,
                             const ScenarioSet& set) {
  TuningResult result;
  result.plant = problem.plant->name;
  result.seed = options.global.seed;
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
    objective.set_progress([observer, &objective, last = HUGE_VAL](long done, double best) mutable {
      if (best < last && objective.best_point().size() > 0) {
        observer->OnBestGains(objective.Decode(objective.best_point()), best);
      }
      last = std::min(last, best);
      observer->OnEvaluation(done, best);
    });
  }
}

// The polish from one point (TuningOptions::polish_*): NLopt's derivative-free local search on
// the true robust cost. Its point is kept only if it is lower and every run there succeeds (a
// lower failure penalty is no improvement).
struct Polished {
  Eigen::VectorXd x;
  double cost = 0;
  long evaluations = 0;
  std::string status;
  bool accepted = false;
};

Polished Polish(RobustObjective& objective, const Eigen::VectorXd& from, double from_cost,
                const TuningOptions& options) {
  const Eigen::VectorXd step =
      options.polish_step * (objective.upper_bounds() - objective.lower_bounds());
  const GlobalSearchResult found =
      options.polish_constrained
          ? RunConstrainedLocal(objective, from, options.polish_evaluations, step)
          : RunDerivativeFreeLocal(objective, from, options.polish_algorithm,
                                   options.polish_evaluations, step);
  Polished p{from, from_cost, found.evaluations, found.status, false};
  if (found.interrupted || !(found.cost < from_cost)) return p;
  Eigen::VectorXd residuals;
  ++p.evaluations;  // the check that every run succeeds is an evaluation
  if (objective.Residuals(found.x, &residuals)) {
    p.x = found.x;
    p.cost = found.cost;
    p.accepted = true;
  }
  return p;
}

// The local stage from one start point: Ceres, and where failed simulations around the start
// leave it without a Jacobian, the derivative-free fallback with the same budget.
LocalRefineResult RefineFrom(RobustObjective& objective, const Eigen::VectorXd& start,
                             const TuningOptions& options) {
  LocalRefineResult local = RunLocalRefine(objective, start, options.local);
  if (local.evaluation_failed && options.local_fallback != "none" && !objective.StopRequested()) {
    const long budget = (2L * objective.num_parameters() + 1) * options.local.max_iterations;
    const GlobalSearchResult fallback =
        RunDerivativeFreeLocal(objective, start, options.local_fallback, budget);
    local.fallback = options.local_fallback;
    local.evaluations += fallback.evaluations;
    local.message += "; then " + options.local_fallback + " from the same start: " + fallback.status;
    // A lower failure penalty is no improvement: accept only a point whose runs all succeed.
    Eigen::VectorXd residuals;
    const bool better = fallback.cost < local.start_cost;
    const bool evaluable = better && objective.Residuals(fallback.x, &residuals);
    local.evaluations += better;
    if (evaluable) {
      local.x = fallback.x;
      local.final_cost = fallback.cost;
      local.accepted = true;
    }
  }
  return local;
}

// The journal context of a controller's objective on a tuning set (the set only grows, by the
// adversarial rounds, so its size tells its versions apart).
std::string MemoContext(const Controller& controller, const std::vector<TuningScenario>& members) {
  return std::string(controller.name()) + " on " + std::to_string(members.size()) + " members";
}

// `gains` clamped into the search box, where the search starts (ClampedStartWarnings).
Gains InBox(Gains gains, const std::vector<SearchDimension>& box) {
  for (std::size_t i = 0; i < box.size(); ++i) {
    auto& g = gains[static_cast<Eigen::Index>(i)];
    g = std::clamp(g, box[i].lower, box[i].upper);
  }
  return gains;
}

// What one search (the global stage, then the local stage) reached.
struct SearchOutcome {
  Eigen::VectorXd best;  // search coordinates
  GlobalSearchResult global;
  LocalRefineResult local;
  std::vector<LocalStart> starts;
  PolishResult polished;
  bool local_run = false;
  // The lowest cost the search reached: at the local stage's tolerances where it ran (the
  // polish included), else the global stage's. Comparable between searches of one tuning.
  double cost = 0;
};

// One search of a controller: global stage from `start`, local stage. `label` (may be empty)
// names the search in the journal and the progress lines. Sets *interrupted if a stop was
// requested.
SearchOutcome RunSearch(const TuningProblem& problem, const TuningOptions& options,
                        const Controller& controller, RobustObjective& objective,
                        const Gains& start, TuningObserver* observer, bool* interrupted,
                        TuningJournal* journal, const std::string& label) {
  static TuningObserver silent;
  TuningObserver& watch = observer != nullptr ? *observer : silent;
  const std::string name(controller.name());
  const SimulationOptions tight = options.LocalSimulation(problem.simulation);
  const auto stage = [&](const std::string& event) {
    if (journal != nullptr) journal->RecordStage(name, event);
  };
  if (!label.empty()) stage(label + " begins");
  const std::string shown = label.empty() ? "" : " (" + label + ")";
  stage("global stage begins");
  const GlobalSearchOptions search = options.GlobalSearchFor(name);
  const std::string& explore = search.explore_algorithm;
  watch.OnStageStart(name, TuningStage::kGlobal,
                     (explore.empty() ? "" : explore + " then ") + search.algorithm + shown,
                     objective.evaluations() + search.max_evaluations);  // counts run on
  GlobalSearchResult global = RunGlobalSearch(objective, objective.Encode(start), search);
  watch.OnStageEnd();
  stage("global stage ends");
  Eigen::VectorXd best = global.x;
  double reached_cost = global.cost;
  *interrupted = global.interrupted;
  LocalRefineResult local;
  std::vector<LocalStart> starts;
  PolishResult polished;
  bool local_run = false;
  if (options.local_enabled && !*interrupted) {
    objective.set_simulation(tight);
    stage("local stage begins");
    // Per start: Ceres, or where it cannot start, its first evaluations and the fallback.
    const int n = objective.num_parameters();
    const long per_start =
        std::max(LocalRefineEvaluationBound(n, options.local),
                 2L * n + 2 + (2L * n + 1) * options.local.max_iterations + 1);
    const auto& candidates = global.candidates;
    const long num_starts = static_cast<long>(std::max<std::size_t>(candidates.size(), 1));
    const bool polish = options.polish_evaluations > 0;
    const bool polish_every = polish && options.polish_every_start;
    watch.OnStageStart(name, TuningStage::kLocal,
                       "Ceres at rel_tol " + FormatNumber(options.local_rel_tol) + shown,
                       objective.evaluations() +
                           options.polish_evaluations * (polish_every ? num_starts : 1) +
                           per_start * num_starts);
    // From each distinct global candidate (the best first), all costs at the local stage's
    // tolerances: the lowest cost reached wins, a tie keeps the earlier start, so that one
    // candidate is exactly the single-start stage.
    std::vector<Eigen::VectorXd> points;
    for (const auto& c : candidates) points.push_back(c.x);
    if (points.empty()) points.push_back(best);
    double lowest = 0, lowest_refined = 0;  // after the polish of every start, and before it
    Eigen::VectorXd chosen = best;
    for (std::size_t k = 0; k < points.size() && !objective.StopRequested(); ++k) {
      // A start the journal holds is taken from it; one that a stop cut short is not recorded.
      const std::string context = objective.MemoContext() + ", local start " + std::to_string(k);
      LocalStartRecord record;
      LocalRefineResult one;
      if (journal != nullptr && journal->FindLocalStart(context, points[k], &record)) {
        one = std::move(record.result);
        objective.CountReplayed(record.objective_evaluations, record.best_cost);
      } else {
        const long before = objective.evaluations();
        one = RefineFrom(objective, points[k], options);
        if (journal != nullptr && !objective.StopRequested()) {
          journal->RecordLocalStart(
              context, points[k], {one, objective.evaluations() - before, objective.best_cost()});
        }
      }
      Eigen::VectorXd end = one.accepted ? one.x : points[k];
      const double refined = one.accepted ? one.final_cost : one.start_cost;
      double reached = refined;
      long start_evaluations = one.evaluations;
      std::string status;
      if (polish_every && !objective.StopRequested()) {
        const Polished p = Polish(objective, end, refined, options);
        start_evaluations += p.evaluations;
        polished.evaluations += p.evaluations;
        end = p.x;
        reached = p.cost;
        status = p.status;
      }
      starts.push_back({one.start_cost, reached, start_evaluations, one.accepted});
      const long evaluations = local.evaluations + one.evaluations;
      if (k == 0 || refined < lowest_refined) lowest_refined = refined;
      if (k == 0 || reached < lowest) {
        lowest = reached;
        chosen = end;
        local = std::move(one);
        polished.status = status;
      }
      local.evaluations = evaluations;
    }
    if (!points.empty() && !starts.empty()) reached_cost = lowest;
    // With every start polished, a stop after some of them still records what they did.
    if (polish && (polish_every ? polished.evaluations > 0 : !objective.StopRequested())) {
      polished.run = true;
      polished.algorithm =
          options.polish_constrained ? "LN_COBYLA (constrained form)" : options.polish_algorithm;
      if (polish_every) {
        polished.start_cost = lowest_refined;
        polished.final_cost = lowest;
        polished.accepted = lowest < lowest_refined;
      } else {
        const Polished p = Polish(objective, chosen, lowest, options);
        polished.start_cost = lowest;
        polished.final_cost = p.cost;
        polished.evaluations = p.evaluations;
        polished.status = p.status;
        polished.accepted = p.accepted;
        chosen = p.x;
        reached_cost = p.cost;
      }
    }
    watch.OnStageEnd();
    stage("local stage ends");
    local_run = true;
    *interrupted = objective.StopRequested();
    best = chosen;
    objective.set_simulation(problem.simulation);
  }
  SearchOutcome out;
  out.cost = reached_cost;
  out.best = std::move(best);
  out.global = std::move(global);
  out.local = std::move(local);
  out.starts = std::move(starts);
  out.polished = std::move(polished);
  out.local_run = local_run;
  return out;
}

// The tuned set of a search: its final evaluation and, unless interrupted, the sensitivity.
GainSetResult FinishSearch(const TuningProblem& problem, const TuningOptions& options,
                           const Controller& controller, RobustObjective& objective,
                           SearchOutcome search, bool interrupted, Clock::time_point t0) {
  const std::string name(controller.name());
  const SimulationOptions tight = options.LocalSimulation(problem.simulation);
  const Eigen::VectorXd best = search.best;
  const Gains gains = objective.Decode(best);
  GainSetResult r = Describe("tuned_" + name, controller, gains, objective.Evaluate(gains));
  r.tuned = true;
  r.global = std::move(search.global);
  r.local = std::move(search.local);
  r.local_starts = std::move(search.starts);
  r.polish = std::move(search.polished);
  r.local_run = search.local_run;
  r.evaluations = objective.evaluations();
  if (!interrupted) {
    // Sensitivity at the tuned gains, with the weights of the aggregate at that point and the
    // local stage's tolerances (the Jacobian is a difference quotient of the simulations).
    objective.set_simulation(tight);
    objective.FreezeWeights(best);
    std::vector<double> per_log_gain;
    const auto space = SearchSpace(controller, problem);
    for (std::size_t i = 0; i < space.size(); ++i) {
      per_log_gain.push_back(space[i].CoordinatePerLogGain(gains[static_cast<Eigen::Index>(i)]));
    }
    r.sensitivity_run =
        AnalyseSensitivity(objective, best, gains, per_log_gain, options.local.relative_step,
                           kPoorlyDeterminedRatio, &r.sensitivity);
    objective.set_simulation(problem.simulation);
  }
  r.wall_time_s = Seconds(t0);
  return r;
}

// One controller: one search from `start`, the final evaluation, the sensitivity.
GainSetResult TuneController(const TuningProblem& problem, const TuningOptions& options,
                             const Controller& controller, RobustObjective& objective,
                             const Gains& start, TuningObserver* observer, bool* interrupted,
                             TuningJournal* journal) {
  const auto t0 = Clock::now();
  Observe(objective, observer);
  SearchOutcome search = RunSearch(problem, options, controller, objective, start, observer,
                                   interrupted, journal, "");
  return FinishSearch(problem, options, controller, objective, std::move(search), *interrupted, t0);
}

// One controller, TuningOptions::searches: searches with the seeds SearchSeed(seed, k) until the
// lowest `agreeing` of them lie within `agreement` of the lowest, or `searches` have run; the
// lowest one's point is the tuned set (a tie keeps the earlier search). One search is
// TuneController exactly.
GainSetResult TuneUntilAgreement(const TuningProblem& problem, const TuningOptions& options,
                                 const Controller& controller, RobustObjective& objective,
                                 const Gains& start, TuningObserver* observer, bool* interrupted,
                                 TuningJournal* journal) {
  if (options.searches <= 1) {
    return TuneController(problem, options, controller, objective, start, observer, interrupted,
                          journal);
  }
  const auto t0 = Clock::now();
  Observe(objective, observer);  // once: the best cost is the controller's over every search
  std::vector<SearchOutcome> outcomes;
  std::vector<SearchRecord> records;
  SearchAgreement agreement;
  agreement.agreeing = options.agreeing;
  agreement.tolerance = options.agreement;
  std::size_t lowest = 0;
  for (int k = 0; k < options.searches && !*interrupted; ++k) {
    TuningOptions one = options;
    one.global.seed = SearchSeed(options.global.seed, k);
    one.global.max_evaluations = static_cast<long>(
        SearchBudget(options.global.max_evaluations, options.budget_growth, k));
    const long before = objective.evaluations();
    const std::string label = "search " + std::to_string(k + 1) + " of up to " +
                              std::to_string(options.searches) + ", seed " +
                              std::to_string(one.global.seed);
    outcomes.push_back(RunSearch(problem, one, controller, objective, start, observer,
                                 interrupted, journal, label));
    const SearchOutcome& o = outcomes.back();
    records.push_back({one.global.seed, one.global.max_evaluations,
                       objective.evaluations() - before, o.global.cost, o.cost});
    if (o.cost < outcomes[lowest].cost) lowest = outcomes.size() - 1;
    agreement = Agreement(records, options.agreeing, options.agreement);
    if (agreement.reached) break;
  }
  GainSetResult r = FinishSearch(problem, options, controller, objective,
                                 std::move(outcomes[lowest]), *interrupted, t0);
  r.searches = std::move(records);
  r.chosen_search = static_cast<int>(lowest);
  r.agreement = agreement;
  return r;
}

// The accuracy guard on the worst cases found: each one's RMSEs (or failure) simulated again at
// the reference settings.
void CheckFindings(const TuningProblem& problem, const TuningOptions& options,
                   const std::vector<TuningScenario>& members, const std::vector<AdversaryJob>& jobs,
                   int round, std::vector<AdversaryFinding>* findings) {
  const std::size_t per_set = problem.scenario_names.size();
  RobustObjectiveOptions objective_options = problem.objective;
  objective_options.threads = 1;
  const auto references = AccuracyReferences(problem.simulation, options.accuracy_factor);
  ParallelFor(static_cast<int>(findings->size()), options.threads, [&](int f) {
    AdversaryFinding& finding = (*findings)[static_cast<std::size_t>(f)];
    const AdversaryJob& job = jobs[static_cast<std::size_t>(f) / per_set];
    std::vector<TuningScenario> one;
    one.push_back(AdversarialMember(problem, members, finding, round));
    const auto& outputs = one.front().plants.truth->shape().outputs;
    const std::string where = "the worst case of " + finding.gain_set + " on " + finding.scenario;
    const bool ok = finding.failure.empty();
    AccuracyCheck check;
    check.bound = options.accuracy_bound;
    for (const auto& [label, simulation] : references) {
      RobustObjective objective(*job.controller, one, SearchSpace(*job.controller, problem),
                                simulation, objective_options);
      const GainEvaluation reference = objective.Evaluate(job.gains);
      const bool reference_ok = !reference.effort.front().empty();
      CompareOutcome(ok, reference_ok, where, label, &check,
                     ok ? (reference.failures.empty() ? "" : reference.failures.front())
                        : finding.failure);
      for (std::size_t c = 0; ok && reference_ok && c < finding.rmse.size(); ++c) {
        CompareNumber(finding.rmse[c], reference.rmse.front()[c],
                      "RMSE of " + outputs[c].name + " at " + where, label, &check);
      }
    }
    FinishAccuracyCheck(&check);
    finding.accuracy = std::move(check);
  });
}

// The robust loop after tuning (options.adversarial): check every gain set's worst case in the
// box; in refine mode, add the tuned sets' flagged worst cases to the tuning set, re-evaluate
// the published sets on it and re-tune the tuned ones from their gains, until nothing is
// flagged or max_rounds re-tunings are done (a final check follows the last one).
void AdversarialLoop(const TuningProblem& problem, const TuningOptions& options,
                     std::vector<TuningScenario>* members, std::vector<GainSetResult>* sets,
                     TuningObserver* observer, const std::atomic<bool>* stop,
                     TuningJournal* journal, TuningResult* result) {
  const AdversarialOptions& a = options.adversarial;
  if (a.mode == AdversarialMode::kOff) return;
  RobustObjectiveOptions objective_options = problem.objective;
  objective_options.threads = options.threads;
  std::map<std::string, std::unique_ptr<Controller>> controllers;
  for (const auto& g : *sets) {
    if (controllers.count(g.controller) == 0) {
      controllers[g.controller] = MakeTuningController(problem, g.controller);
    }
  }
  for (int round = 1;; ++round) {
    std::vector<AdversaryJob> jobs;
    for (const auto& g : *sets) {
      jobs.push_back({g.name, controllers.at(g.controller).get(), g.gains, &g.evaluation});
    }
    AdversarialRound record;
    record.round = round;
    record.tolerance = a.tolerance;
    std::function<void(long)> searched;
    if (observer != nullptr) {
      observer->OnStageStart("", TuningStage::kAdversarial,
                             "round " + std::to_string(round) + ", " +
                                 std::to_string(a.search.max_evaluations) + " evaluations each",
                             static_cast<long>(jobs.size() * problem.scenario_names.size()));
      searched = [observer](long done) { observer->OnEvaluation(done, std::nan("")); };
    }
    record.findings = FindWorstCases(problem, a, *members, jobs, options.threads, stop, searched);
    if (observer != nullptr) observer->OnStageEnd();
    if (options.accuracy_check && !(stop != nullptr && stop->load())) {
      CheckFindings(problem, options, *members, jobs, round, &record.findings);
    }
    const bool last = a.mode != AdversarialMode::kRefine || round > a.max_rounds;
    std::vector<TuningScenario> added;
    for (std::size_t f = 0; !last && f < record.findings.size(); ++f) {
      const AdversaryFinding& finding = record.findings[f];
      if (!finding.flagged || !(*sets)[f / problem.scenario_names.size()].tuned) continue;
      TuningScenario m = AdversarialMember(problem, *members, finding, round);
      bool known = false;
      for (const auto& existing : *members) known = known || SameCase(existing, m);
      for (const auto& existing : added) known = known || SameCase(existing, m);
      if (!known) added.push_back(std::move(m));
    }
    for (auto& m : added) {
      record.added_members.push_back(m.label);
      members->push_back(std::move(m));
    }
    const bool stopped = stop != nullptr && stop->load();
    if (added.empty() || stopped) {
      result->adversarial.push_back(std::move(record));
      result->interrupted = result->interrupted || stopped;
      return;
    }
    for (auto& g : *sets) {
      // Re-tune on the enlarged set, warm-started from the current gains, with the
      // controller's stages.
      TuningOptions retune = options.For(g.controller);
      retune.global.max_evaluations = a.refine_evaluations > 0
                                          ? a.refine_evaluations
                                          : std::max(1L, retune.global.max_evaluations / 2);
      // The re-tuning refines from the current gains: no exploration of the whole box, and no
      // more restarts than evaluations.
      retune.global.explore_algorithm.clear();
      retune.global.restarts = static_cast<int>(
          std::min<long>(retune.global.restarts, retune.global.max_evaluations));
      const Controller& controller = *controllers.at(g.controller);
      RobustObjective objective(controller, *members, SearchSpace(controller, problem),
                                problem.simulation, objective_options);
      objective.set_stop_flag(stop);
      objective.set_memo(journal, MemoContext(controller, *members));
      objective.set_work_reference(g.gains);
      const GainEvaluation before = objective.Evaluate(g.gains);
      if (!g.tuned) {
        g.evaluation = before;
        continue;
      }
      bool interrupted = false;
      GainSetResult next = TuneController(problem, retune, controller, objective, g.gains,
                                          observer, &interrupted, journal);
      record.retuned.push_back({g.name, before.cost, next.evaluation.cost, next.evaluations});
      next.evaluations += g.evaluations;
      next.wall_time_s += g.wall_time_s;
      const auto [cost, previous] =
          ComparableCosts(objective, next, g.gains, before, options.LocalSimulation(problem.simulation));
      if (cost <= previous) {
        g = std::move(next);
      } else {  // keep the gains (the search returned no better point)
        g.evaluation = before;
      }
      result->interrupted = result->interrupted || interrupted;
    }
    result->adversarial.push_back(std::move(record));
    if (result->interrupted) return;
  }
}

}  // namespace

void RelabelMembers(const TuningProblem& problem, TuningResult* result) {
  std::map<std::string, std::string> relabelled;
  for (auto& m : result->members) {
    std::string label = m.label;
    if (m.origin.rfind("adversarial", 0) == 0) {
      label = AdversarialLabel(problem, m.scenario, m.truth, m.settings);
    } else if (problem.sampling != Sampling::kList) {
      label = SampledLabel(problem, m.scenario, m.truth);
    }
    relabelled.emplace(m.label, label);
    m.label = std::move(label);
  }
  // The adversarial rounds name members by label too.
  const auto current = [&](std::string* label) {
    const auto it = relabelled.find(*label);
    if (it != relabelled.end()) *label = it->second;
  };
  for (auto& round : result->adversarial) {
    for (auto& f : round.findings) current(&f.tuning_worst_member);
    for (auto& added : round.added_members) current(&added);
  }
}

MemberRecord Record(const TuningScenario& m) {
  MemberRecord r;
  r.label = m.label;
  r.scenario = m.scenario.name;
  r.truth = m.truth;
  r.settings = m.settings;
  r.window_s = {m.window.start_s, m.window.end_s};
  r.normalisation = m.normalisation;
  r.nominal = m.nominal;
  r.constrained = m.constrained;
  r.limits = m.limits;
  r.origin = m.origin;
  return r;
}

TuningScenario MemberFromRecord(const TuningProblem& problem, const MemberRecord& r) {
  TuningScenario m = MakeTuningMember(problem, r.scenario, r.label, r.truth, r.settings);
  m.window = {r.window_s.first, r.window_s.second};
  m.normalisation = r.normalisation;
  m.nominal = r.nominal;
  m.constrained = r.constrained;
  m.limits = r.limits;
  m.origin = r.origin;
  return m;
}

AccuracyCheck CheckAccuracy(const TuningProblem& problem, const TuningOptions& options,
                            const std::vector<TuningScenario>& members, const GainSetResult& g) {
  const auto controller = MakeTuningController(problem, g.controller);
  return CheckEvaluationAccuracy(problem, options, *controller, members, g.gains, g.evaluation);
}

namespace {

// Where the tuning starts for a controller: TuningProblem::start, else its published gains,
// else the centre of the box.
Gains StartGains(const TuningProblem& problem, const Controller& controller,
                 const RobustObjective& objective) {
  const auto given = problem.start.find(std::string(controller.name()));
  if (given != problem.start.end()) return given->second;
  if (HasPresetGains(*problem.plant, controller)) return PresetGains(*problem.plant, controller);
  return objective.Decode(0.5 * (objective.lower_bounds() + objective.upper_bounds()));
}

}  // namespace

SearchAgreement Agreement(const std::vector<SearchRecord>& searches, int agreeing,
                          double tolerance) {
  SearchAgreement a;
  a.agreeing = agreeing;
  a.tolerance = tolerance;
  if (agreeing < 1 || static_cast<int>(searches.size()) < agreeing) return a;
  std::vector<double> costs;
  for (const auto& s : searches) costs.push_back(s.cost);
  std::sort(costs.begin(), costs.end());
  const double low = costs.front(), kth = costs[static_cast<std::size_t>(agreeing - 1)];
  a.spread = (kth - low) / std::abs(low);
  a.reached = kth - low <= tolerance * std::abs(low);
  return a;
}

unsigned SearchSeed(unsigned seed, int k) { return seed + 7919u * static_cast<unsigned>(k); }

MethodChoice ChooseTuningMethod(const TuningProblem& problem) {
  const std::vector<TuningScenario> members = BuildTuningSet(problem);
  const auto controller = MakeTuningController(problem, problem.controllers.front());
  const RobustObjective objective(*controller, members, SearchSpace(*controller, problem),
                                  problem.simulation, problem.objective);
  const Gains gains = StartGains(problem, *controller, objective);
  const TuningScenario& m = members.front();
  const SimulationResult run = SimulateWithBothMethods(*m.plants.truth, *m.plants.nominal,
                                                       *controller, gains, m.scenario,
                                                       problem.simulation);
  MethodChoice choice;
  choice.method = run.method;
  choice.reason = run.method_choice + " on " + m.label + " with the " +
                  std::string(controller->name()) + " start gains";
  return choice;
}

TuningResult Tune(const TuningProblem& given, const TuningOptions& options,
                  TuningObserver* observer, const std::atomic<bool>* stop,
                  TuningJournal* journal) {
  const auto start = Clock::now();
  ValidateTuningOptions(options);
  ValidateTuningProblem(given, options.threads);
  // simulation.method = auto: one choice for the whole tuning (a method switching between
  // evaluations would make the objective jump).
  TuningProblem problem = given;
  std::string method_choice;
  if (problem.simulation.method == IntegrationMethod::kAuto) {
    const MethodChoice choice = ChooseTuningMethod(problem);
    problem.simulation.method = choice.method;
    method_choice = choice.reason;
  }
  ScenarioSet set = BuildNormalisedScenarioSet(problem, options.threads);
  TuningResult result = DescribeSignals(problem, options, set);
  result.simulation_method = problem.simulation.method;
  result.method_choice = method_choice;
  RobustObjectiveOptions objective_options = problem.objective;
  objective_options.threads = options.threads;

  std::vector<GainSetResult> published, tuned;
  for (const auto& name : problem.controllers) {
    const auto controller = MakeTuningController(problem, name);
    RobustObjective objective(*controller, set.members, SearchSpace(*controller, problem),
                              problem.simulation, objective_options);
    objective.set_stop_flag(stop);
    objective.set_memo(journal, MemoContext(*controller, set.members));
    const Gains start_gains = StartGains(problem, *controller, objective);
    objective.set_work_reference(InBox(start_gains, SearchSpace(*controller, problem)));
    if (HasPresetGains(*problem.plant, *controller)) {
      const Gains preset = PresetGains(*problem.plant, *controller);
      published.push_back(
          Describe("published_" + name, *controller, preset, objective.Evaluate(preset)));
    }
    bool interrupted = false;
    tuned.push_back(TuneUntilAgreement(problem, options.For(name), *controller, objective,
                                       start_gains, observer, &interrupted, journal));
    tuned.back().runs = objective.run_statistics();
    // A tuned set is never worse than the published one it started from (compared where the
    // local stage chose it: ComparableCosts): where the search found nothing better, its point
    // is the start up to the rounding of the search coordinates (ln g), which may cost a few
    // ulps more; the start gains are then kept exactly.
    GainSetResult& t = tuned.back();
    if (!published.empty() && published.back().controller == name) {
      const auto [cost, published_cost] =
          ComparableCosts(objective, t, published.back().gains, published.back().evaluation,
                          options.LocalSimulation(problem.simulation));
      if (!(cost < published_cost)) {
        t.gains = published.back().gains;
        t.evaluation = published.back().evaluation;
      }
    }
    if (interrupted) {
      result.interrupted = true;
      break;
    }
  }
  result.gain_sets = std::move(published);
  for (auto& t : tuned) result.gain_sets.push_back(std::move(t));
  auto phase_start = start;  // the tuning phase includes the method choice and the set
  const auto phase_end = [&phase_start](double* seconds) {
    *seconds = Seconds(phase_start);
    phase_start = Clock::now();
  };
  phase_end(&result.phase_wall_time.tuning_s);
  if (!result.interrupted) {
    AdversarialLoop(problem, options, &set.members, &result.gain_sets, observer, stop, journal,
                    &result);
  }
  phase_end(&result.phase_wall_time.adversarial_s);
  if (options.accuracy_check && !result.interrupted) {
    for (auto& g : result.gain_sets) g.accuracy = CheckAccuracy(problem, options, set.members, g);
  }
  phase_end(&result.phase_wall_time.accuracy_s);
  if (options.pareto.enabled && !result.interrupted) {
    // The reference is the published INTSMC on the final set (the adversarial loop re-evaluated
    // it on the members it added).
    GainEvaluation reference;
    for (const auto& g : result.gain_sets) {
      if (g.name == "published_intsmc") reference = g.evaluation;
    }
    result.pareto = TraceParetoFront(problem, options, set.members, reference, result.gain_sets,
                                     stop, observer);
    result.interrupted = stop != nullptr && stop->load();
  }
  phase_end(&result.phase_wall_time.pareto_s);
  for (const auto& m : set.members) result.members.push_back(Record(m));
  result.wall_time_s = Seconds(start);
  return result;
}

}  // namespace smctune
