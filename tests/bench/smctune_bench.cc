// smctune_bench: wall time of one closed-loop simulation with the published gains, and of one
// robust-objective evaluation (the tuner's unit of work) on 1 and 2 threads.
//
//   build/smctune_bench                                  all cases
//   build/smctune_bench --benchmark_filter=Robot         one plant
//   build/smctune_bench --tuning-study [PLANT]           evaluations-to-target of NLopt -> Ceres
//                                                        vs NLopt alone vs seeded random search
//   build/smctune_bench --scaling [PLANT] [--out DIR]     one objective evaluation on 1 and 2
//                                                        threads against the member count
//                                                        (4..64) and on a 1000-member held-out
//                                                        set; DIR/scaling.{csv,gp,png,svg}
//   (the seed study of a tuning is `smctune seed-study`)
//
// Counters per simulation: CVODE steps, RHS evaluations (incl. difference-quotient Jacobians),
// restarts, and the largest relative RMSE change against a 100x tighter reference run (the
// convergence criterion of tests/sim/convergence_test.cc), so that the fastest settings that
// still pass it can be read off the table.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <random>

#ifdef __linux__
#include <sched.h>  // pinning the 1-thread runs of the scaling study
#endif

#include "smctune/config/run_config.h"
#include "smctune/config/tune_config.h"
#include "smctune/objective/metrics.h"
#include "smctune/optim/local_refine.h"
#include "smctune/report/gnuplot.h"
#include "smctune/report/journal_file.h"
#include "smctune/report/json_io.h"
#include "smctune/sim/simulate.h"
#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/search_space.h"
#include "smctune/tuning/tune.h"
#include "evaluations_to_target.h"  // this folder

namespace smctune {
namespace {

std::vector<double> Rmses(const RunConfig& r, const SimulationResult& s) {
  return ComputeMetrics(s.trajectory, *r.plants.truth, {0, r.scenario.horizon_s}).error_rmse;
}

void Simulation(benchmark::State& state, const std::string& plant, const std::string& controller,
                const std::string& scenario, const std::vector<std::string>& settings) {
  const RunConfig run = LoadNamedRun(plant, controller, scenario, settings);
  // Reference: the same settings with 100x tighter tolerances.
  const RunConfig tight = LoadNamedRun(plant, controller, scenario, [&] {
    auto s = settings;
    s.push_back("simulation.rel_tol=" + FormatNumber(run.simulation.rel_tol / 100));
    s.push_back("simulation.abs_tol=" + FormatNumber(run.simulation.abs_tol / 100));
    return s;
  }());
  const auto reference = Rmses(tight, SimulateRun(tight));
  SimulationResult last;
  for (auto _ : state) {
    last = SimulateRun(run);
    benchmark::DoNotOptimize(last.trajectory.errors.data());
  }
  const auto rmse = Rmses(run, last);
  double worst = 0;
  for (std::size_t i = 0; i < rmse.size(); ++i) {
    worst = std::max(worst, std::abs(rmse[i] - reference[i]) / reference[i]);
  }
  state.counters["steps"] = static_cast<double>(last.stats.steps);
  state.counters["rhs"] = static_cast<double>(last.stats.total_rhs_evals());
  state.counters["restarts"] = static_cast<double>(last.stats.restarts);
  state.counters["rmse_change"] = worst;
  if (!last.ok()) state.SkipWithError(last.message.c_str());
}

void RegisterAll() {
  struct Case {
    std::string label, plant, controller, scenario;
  };
  const std::vector<Case> cases = {{"Robot20s/intsmc", "robot_2dof", "intsmc", "tracking"},
                                   {"Robot20s/ntsmc", "robot_2dof", "ntsmc", "tracking"},
                                   {"HydraulicTracking10s/intsmc", "hydraulic_axis", "intsmc", "tracking"},
                                   {"HydraulicTracking10s/ntsmc", "hydraulic_axis", "ntsmc", "tracking"}};
  const std::vector<std::pair<std::string, std::vector<std::string>>> settings = {
      {"default", {}},
      {"adams", {"simulation.method=adams"}},
      {"erk", {"simulation.method=erk"}},
      {"bdf", {"simulation.method=bdf"}},
      {"rtol1e-5", {"simulation.rel_tol=1e-5", "simulation.abs_tol=1e-7"}},
      {"rtol1e-4", {"simulation.rel_tol=1e-4", "simulation.abs_tol=1e-6"}},
      {"rtol1e-8", {"simulation.rel_tol=1e-8", "simulation.abs_tol=1e-10"}},
  };
  for (const auto& c : cases) {
    for (const auto& [name, s] : settings) {
      benchmark::RegisterBenchmark((c.label + "/" + name).c_str(), Simulation, c.plant, c.controller,
                                   c.scenario, s)
          ->Unit(benchmark::kMillisecond);
    }
  }
  benchmark::RegisterBenchmark("HydraulicTracking10s/intsmc/continuous", Simulation,
                               std::string("hydraulic_axis"), std::string("intsmc"),
                               std::string("tracking"),
                               std::vector<std::string>{"simulation.control_period_s=0"})
      ->Unit(benchmark::kMillisecond);
}

// Declarative (plant file, interpreted or native code) vs compiled (C++) plants: the same model,
// the same simulation. kind: compiled | file | native.
std::vector<std::string> PlantKeys(const std::string& plant, const std::string& kind) {
  if (kind == "compiled") return {"plant.name=" + plant};
  std::vector<std::string> keys = {"plant.file=" + std::string(SMCTUNE_SOURCE_DIR) + "/problems/" +
                                   plant + ".plant.ini"};
  if (kind == "native") keys.push_back("plant.code=native");
  return keys;
}

void PlantSimulation(benchmark::State& state, const std::string& plant,
                     const std::string& controller, const std::string& kind) {
  auto keys = PlantKeys(plant, kind);
  keys.push_back("controller.name=" + controller);
  keys.push_back("scenario.name=tracking");
  const RunConfig run = LoadRunConfig("", keys);
  SimulationResult last;
  for (auto _ : state) {
    last = SimulateRun(run);
    benchmark::DoNotOptimize(last.trajectory.errors.data());
  }
  state.counters["rhs"] = static_cast<double>(last.stats.total_rhs_evals());
  if (!last.ok()) state.SkipWithError(last.message.c_str());
}

// One truth right-hand side x' = F(x, u, t) and one nominal inverse u = B^-1 (nu - f) at the
// scenario's initial state: the per-call cost the simulator pays.
void PlantCalls(benchmark::State& state, const std::string& plant, const std::string& kind) {
  auto keys = PlantKeys(plant, kind);
  keys.push_back("controller.name=intsmc");
  keys.push_back("scenario.name=tracking");
  const RunConfig run = LoadRunConfig("", keys);
  const Plant& truth = *run.plants.truth;
  const Plant& nominal = *run.plants.nominal;
  const Eigen::VectorXd x = run.scenario.x0;
  Eigen::VectorXd u = Eigen::VectorXd::Constant(truth.num_inputs(), 0.5), xdot(truth.num_states());
  Eigen::VectorXd chain(truth.num_channels() * truth.chain_order());
  const Eigen::VectorXd nu = Eigen::VectorXd::Constant(truth.num_channels(), 0.1);
  truth.CalcChainState(0.0, x, chain);
  for (auto _ : state) {
    truth.CalcDerivatives(0.5, x, u, xdot);
    nominal.CalcInput(0.5, x, chain, nu, u);
    benchmark::DoNotOptimize(xdot.data());
    benchmark::DoNotOptimize(u.data());
  }
}

void RegisterDeclarative() {
  for (const char* plant : {"robot_2dof", "hydraulic_axis"}) {
    for (const char* kind : {"compiled", "file", "native"}) {
      benchmark::RegisterBenchmark((std::string("PlantCalls/") + plant + "/" + kind).c_str(),
                                   PlantCalls, std::string(plant), std::string(kind));
      for (const char* controller : {"intsmc", "ntsmc"}) {
        benchmark::RegisterBenchmark(
            (std::string("PlantSimulation/") + plant + "/" + controller + "/" + kind).c_str(),
            PlantSimulation, std::string(plant), std::string(controller), std::string(kind))
            ->Unit(benchmark::kMillisecond);
      }
    }
  }
}

// The objective's options with the config's thread count (as Tune uses them).
RobustObjectiveOptions ObjectiveOptions(const TuneConfig& config) {
  RobustObjectiveOptions o = config.problem.objective;
  o.threads = config.options.threads;
  return o;
}

TuneConfig LoadTune(const std::string& plant, std::vector<std::string> sets = {}) {
  return LoadTuneConfig(std::string(SMCTUNE_SOURCE_DIR) + "/configs/" + plant + ".tune.ini", sets);
}

// One robust-objective evaluation (all members of the scenario set) at the published INTSMC
// gains; the time per iteration is 1 / (evaluations per second).
// `method` "" is the tuner's own choice; e.g. "adams" shows what the hold cost before ERK.
void ObjectiveEvaluation(benchmark::State& state, const std::string& plant, int threads,
                         const std::string& method) {
  std::vector<std::string> sets = {"tune.threads=" + std::to_string(threads)};
  if (!method.empty()) sets.push_back("simulation.method=" + method);
  TuneConfig config = LoadTune(plant, sets);
  // The method Tune integrates with (simulation.method = auto is resolved once per tuning).
  if (config.problem.simulation.method == IntegrationMethod::kAuto) {
    config.problem.simulation.method = ChooseTuningMethod(config.problem).method;
  }
  const ScenarioSet set = BuildNormalisedScenarioSet(config.problem, config.options.threads);
  const auto controller = MakeTuningController(config.problem, "intsmc");
  const RobustObjective objective(*controller, set.members, SearchSpace(*controller, config.problem),
                                  config.problem.simulation, ObjectiveOptions(config));
  const Gains gains = PresetGains(*config.problem.plant, *controller);
  for (auto _ : state) benchmark::DoNotOptimize(objective.Evaluate(gains).cost);
  state.counters["members"] = static_cast<double>(set.members.size());
  state.counters["evals_per_s"] = benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
}

// The objective path, one thread, at the published INTSMC gains, three ways:
//   stored    every member simulated into a stored Trajectory and measured afterwards
//             (Simulate + ComputeMetrics: how RobustObjective ran its members until 2026-12-16);
//   evaluate  RobustObjective::Evaluate (streamed to the window's metrics, every member's effort);
//   cost      RobustObjective::Cost, what the search calls (the effort only where it is penalised).
// Time per iteration = one evaluation of every member of the tune config's scenario set.
void ObjectivePath(benchmark::State& state, const std::string& plant, const std::string& mode) {
  TuneConfig config = LoadTune(plant, {"tune.threads=1"});
  if (config.problem.simulation.method == IntegrationMethod::kAuto) {
    config.problem.simulation.method = ChooseTuningMethod(config.problem).method;
  }
  const ScenarioSet set = BuildNormalisedScenarioSet(config.problem, 1);
  const auto controller = MakeTuningController(config.problem, "intsmc");
  RobustObjective objective(*controller, set.members, SearchSpace(*controller, config.problem),
                            config.problem.simulation, ObjectiveOptions(config));
  const Gains gains = PresetGains(*config.problem.plant, *controller);
  const Eigen::VectorXd x = objective.Encode(gains);
  for (auto _ : state) {
    if (mode == "cost") {
      benchmark::DoNotOptimize(objective.Cost(x));
    } else if (mode == "evaluate") {
      benchmark::DoNotOptimize(objective.Evaluate(gains).cost);
    } else {
      double sum = 0;
      for (const auto& m : set.members) {
        const SimulationResult r = Simulate(*m.plants.truth, *m.plants.nominal, *controller, gains,
                                            m.scenario, config.problem.simulation);
        const TrackingMetrics metrics = ComputeMetrics(r.trajectory, *m.plants.truth, m.window);
        sum += metrics.error_rmse[0] + metrics.effort[0].rms;
      }
      benchmark::DoNotOptimize(sum);
    }
  }
  state.counters["members"] = static_cast<double>(set.members.size());
}

// The objective with PrefetchResiduals ignored (the local stage before the hint existed): every
// other call is forwarded.
class Unhinted final : public LeastSquaresObjective {
 public:
  explicit Unhinted(LeastSquaresObjective& o) : o_(o) {}
  int num_parameters() const override { return o_.num_parameters(); }
  int num_residuals() const override { return o_.num_residuals(); }
  Eigen::VectorXd lower_bounds() const override { return o_.lower_bounds(); }
  Eigen::VectorXd upper_bounds() const override { return o_.upper_bounds(); }
  double Cost(const Eigen::VectorXd& x) override { return o_.Cost(x); }
  bool Residuals(const Eigen::VectorXd& x, Eigen::VectorXd* r) override { return o_.Residuals(x, r); }
  double FreezeWeights(const Eigen::VectorXd& x) override { return o_.FreezeWeights(x); }
  bool LowestSinceFreeze(Eigen::VectorXd* x, double* cost) const override {
    return o_.LowestSinceFreeze(x, cost);
  }
  bool StopRequested() const override { return o_.StopRequested(); }
  bool ConstrainedForm(const Eigen::VectorXd& x, std::vector<double>* terms,
                       std::vector<double>* constraints, double* cost) override {
    return o_.ConstrainedForm(x, terms, constraints, cost);
  }

 private:
  LeastSquaresObjective& o_;
};

// The local stage as Tune runs it (the config's local options and tolerances, its threads) from
// the published INTSMC gains, cut to 2 Ceres iterations; `hinted` false ignores the hint that
// lets the objective simulate a Jacobian's points x members in one parallel loop. Both give the
// same point to the bit (counter final_cost).
void LocalStage(benchmark::State& state, const std::string& plant, bool hinted) {
  TuneConfig config = LoadTune(plant);
  if (config.problem.simulation.method == IntegrationMethod::kAuto) {
    config.problem.simulation.method = ChooseTuningMethod(config.problem).method;
  }
  const ScenarioSet set = BuildNormalisedScenarioSet(config.problem, config.options.threads);
  const auto controller = MakeTuningController(config.problem, "intsmc");
  RobustObjective objective(*controller, set.members, SearchSpace(*controller, config.problem),
                            config.options.LocalSimulation(config.problem.simulation),
                            ObjectiveOptions(config));
  const Eigen::VectorXd x = objective.Encode(PresetGains(*config.problem.plant, *controller));
  LocalRefineOptions local = config.options.local;
  local.max_iterations = 2;
  Unhinted unhinted(objective);
  double final_cost = 0;
  long evaluations = 0;
  for (auto _ : state) {
    const LocalRefineResult r =
        hinted ? RunLocalRefine(objective, x, local) : RunLocalRefine(unhinted, x, local);
    final_cost = r.final_cost;
    evaluations = r.evaluations;
  }
  state.counters["final_cost"] = final_cost;
  state.counters["evaluations"] = static_cast<double>(evaluations);
  state.counters["threads"] = config.options.threads;
}

void RegisterObjective() {
  for (const char* plant : {"robot_2dof", "hydraulic_axis"}) {
    for (const bool hinted : {false, true}) {
      const std::string label =
          std::string("LocalStage/") + plant + (hinted ? "/hinted" : "/unhinted");
      benchmark::RegisterBenchmark(label.c_str(), LocalStage, std::string(plant), hinted)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
  }
  for (const char* plant : {"robot_2dof", "hydraulic_axis"}) {
    for (const char* mode : {"stored", "evaluate", "cost"}) {
      const std::string label = std::string("ObjectivePath/") + plant + "/" + mode;
      benchmark::RegisterBenchmark(label.c_str(), ObjectivePath, std::string(plant), std::string(mode))
          ->Unit(benchmark::kMillisecond);
    }
  }
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"robot_2dof", ""}, {"hydraulic_axis", ""}, {"hydraulic_axis", "adams"}};
  for (const auto& [plant, method] : cases) {
    for (int threads : {1, 2}) {
      const std::string label = "RobustObjective/" + plant + (method.empty() ? "" : "/" + method) +
                                "/threads:" + std::to_string(threads);
      benchmark::RegisterBenchmark(label.c_str(), ObjectiveEvaluation, plant, threads, method)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
  }
}

// The study of issue 3: the same objective, the same evaluation budget, three searches.
void TuningStudy(const std::string& plant) {
  const TuneConfig config = LoadTune(plant);
  const ScenarioSet set = BuildNormalisedScenarioSet(config.problem, config.options.threads);
  std::printf("| plant | controller | method | evaluations | best robust cost | evaluations to "
              "within 1 %% of the pipeline's final cost |\n|---|---|---|---|---|---|\n");
  for (const auto& name : config.problem.controllers) {
    const auto controller = MakeTuningController(config.problem, name);
    auto make = [&] {
      return std::make_unique<RobustObjective>(*controller, set.members,
                                               SearchSpace(*controller, config.problem),
                                               config.problem.simulation, ObjectiveOptions(config));
    };
    const Gains start = PresetGains(*config.problem.plant, *controller);
    // 1. NLopt -> Ceres (the pipeline of `smctune tune`), tracing the best cost.
    std::vector<double> pipeline;
    auto objective = make();
    objective->set_progress([&](long, double best) { pipeline.push_back(best); });
    const auto global = RunGlobalSearch(*objective, objective->Encode(start), config.options.global);
    SimulationOptions tight = config.problem.simulation;
    tight.rel_tol = config.options.local_rel_tol;
    tight.abs_tol = config.options.local_abs_tol;
    objective->set_simulation(tight);
    const auto local = RunLocalRefine(*objective, global.x, config.options.local);
    objective->set_simulation(config.problem.simulation);
    const Eigen::VectorXd x = local.accepted ? local.x : global.x;
    const double final_cost = objective->Evaluate(objective->Decode(x)).cost;
    const long budget = static_cast<long>(pipeline.size());
    // 2. NLopt alone with the whole budget.
    GlobalSearchOptions longer = config.options.global;
    longer.max_evaluations = budget;
    auto nlopt_objective = make();
    const auto nlopt = RunGlobalSearch(*nlopt_objective, nlopt_objective->Encode(start), longer);
    // 3. Seeded uniform random search in the same box, same budget.
    auto random_objective = make();
    std::mt19937_64 rng(config.problem.sampling_seed);
    const Eigen::VectorXd lo = random_objective->lower_bounds(), hi = random_objective->upper_bounds();
    std::vector<double> random_trace;
    double random_best = random_objective->Cost(random_objective->Encode(start));
    random_trace.push_back(random_best);
    while (static_cast<long>(random_trace.size()) < budget) {
      Eigen::VectorXd p(lo.size());
      for (Eigen::Index i = 0; i < p.size(); ++i) {
        p[i] = lo[i] + (hi[i] - lo[i]) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
      }
      random_best = std::min(random_best, random_objective->Cost(p));
      random_trace.push_back(random_best);
    }
    auto row = [&](const char* method, long evaluations, double best, long to_target) {
      std::printf("| %s | %s | %s | %ld | %.6g | %s |\n", plant.c_str(), name.c_str(), method,
                  evaluations, best, to_target < 0 ? "not reached" : std::to_string(to_target).c_str());
    };
    row("NLopt -> Ceres", budget, final_cost, EvaluationsToTarget(pipeline, final_cost));
    row("NLopt alone", nlopt.evaluations, nlopt.cost, EvaluationsToTarget(nlopt.trace.best_cost, final_cost));
    row("random search", budget, random_best, EvaluationsToTarget(random_trace, final_cost));
    std::fflush(stdout);
  }
}

// Timings of one evaluation of the published INTSMC gains on `members`: on 1 thread pinned to
// each of the two CPUs, then on 2 threads, back to back in every repetition, so that all three
// see the same load of the shared host.
//
// Why pinned: the two virtual CPUs of these machines are not equally fast. Measured with
// `taskset -c`, one robot evaluation on 1 thread took 58.8-59.7 ms on CPU 0 (three runs) and
// 40.8-41.7 ms on CPU 1 (two runs), and an unpinned run lands on either; which CPU is the slower
// one changes with the host's load. Against an unpinned 1-thread time
// the speed-up of 2 threads is therefore anything from 1 + 41/59 = 1.7 to 1 + 59/41 = 2.4 (the
// earlier fastest-of-5 study showed 1.64-2.44). What the pool can be held to is the parallel
// efficiency: the ideal time on both CPUs (each working at its own speed, nothing lost to the
// pool; IdealMakespan) divided by the measured 2-thread time. 2 x efficiency is the
// speed-up the same pool would show on two equal CPUs, the number issue 11's target 5 asks for.
struct PairedTiming {
  bool pinned = false;                    // false: not 2 CPUs here; cpu0 = cpu1 = unpinned
  double cpu0_s = 0, cpu1_s = 0;          // medians, 1 thread
  double two_threads_s = 0;               // median
  double efficiency = 0;                  // median over the repetitions
  double efficiency_low = 0, efficiency_high = 0;
};

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The CPUs this thread may run on; pins it to one of them (-1: all of them again).
class CpuPin {
 public:
  CpuPin() {
#ifdef __linux__
    CPU_ZERO(&all_);
    if (sched_getaffinity(0, sizeof(all_), &all_) == 0) {
      for (int c = 0; c < CPU_SETSIZE; ++c) {
        if (CPU_ISSET(c, &all_)) cpus_.push_back(c);
      }
    }
#endif
  }
  const std::vector<int>& cpus() const { return cpus_; }
  void Pin(int cpu) const {
#ifdef __linux__
    cpu_set_t one;
    CPU_ZERO(&one);
    if (cpu >= 0) CPU_SET(cpu, &one);
    sched_setaffinity(0, sizeof(cpu_set_t), cpu >= 0 ? &one : &all_);
#else
    (void)cpu;
#endif
  }

 private:
  std::vector<int> cpus_;
#ifdef __linux__
  cpu_set_t all_;
#endif
};

// The ideal time of n members of equal cost on two CPUs that take a and b seconds per member,
// handed out one at a time as ParallelFor does: each CPU takes the next member when it is free.
// For large n it tends to n / (1/a + 1/b); for small n it is what the split allows (4 members at
// 8.1 and 11.4 ms: 2 on each CPU, 22.8 ms, not the 18.8 ms of the formula).
double IdealMakespan(int n, double a, double b) {
  double free_a = 0, free_b = 0;
  for (int k = 0; k < n; ++k) {
    if (free_a <= free_b) {
      free_a += a;
    } else {
      free_b += b;
    }
  }
  return std::max(free_a, free_b);
}

// `equal_members`: the members cost the same (copies), so the ideal is IdealMakespan; else the
// continuous 1 / (1/t_cpu0 + 1/t_cpu1) (the 1000-member held-out set).
PairedTiming PairedEvaluationSeconds(const TuneConfig& config,
                                     const std::vector<TuningScenario>& members, int repeats,
                                     bool equal_members) {
  const auto controller = MakeTuningController(config.problem, "intsmc");
  const Gains gains = PresetGains(*config.problem.plant, *controller);
  // 1 thread runs on the calling thread (ParallelFor), so pinning it pins the evaluation.
  const auto time = [&](int threads) {
    RobustObjectiveOptions options = config.problem.objective;
    options.threads = threads;
    const RobustObjective objective(*controller, members, SearchSpace(*controller, config.problem),
                                    config.problem.simulation, options);
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(objective.Evaluate(gains).cost);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const CpuPin pin;
  PairedTiming t;
  t.pinned = pin.cpus().size() == 2;
  time(2);  // warm-up: the pool's worker (created unpinned), the per-thread buffers
  std::vector<double> cpu0, cpu1, two, efficiency;
  for (int r = 0; r < repeats; ++r) {
    pin.Pin(t.pinned ? pin.cpus()[0] : -1);
    cpu0.push_back(time(1));
    pin.Pin(t.pinned ? pin.cpus()[1] : -1);
    cpu1.push_back(time(1));
    pin.Pin(-1);
    two.push_back(time(2));
    const int n = static_cast<int>(members.size());
    const double ideal = equal_members ? IdealMakespan(n, cpu0.back() / n, cpu1.back() / n)
                                       : 1 / (1 / cpu0.back() + 1 / cpu1.back());
    efficiency.push_back(ideal / two.back());
  }
  t.cpu0_s = Median(cpu0);
  t.cpu1_s = Median(cpu1);
  t.two_threads_s = Median(two);
  t.efficiency = Median(efficiency);
  t.efficiency_low = *std::min_element(efficiency.begin(), efficiency.end());
  t.efficiency_high = *std::max_element(efficiency.begin(), efficiency.end());
  return t;
}

// Issue 11, target 5, per plant:
// - cost against the member count: n = 4..64 copies of the tune config's nominal member, so
//   that every member costs the same and the time per member shows the evaluation's own
//   overhead (a random sample of n members differs in cost from one n to the next, because
//   its members do);
// - the speed-up of 2 threads on those sets and on the 1000-member held-out set (members of
//   unequal cost, as a report evaluates them).
// Prints a table and writes DIR/scaling.{csv,gp,png,svg}.
void ScalingStudy(const std::vector<std::string>& plants, const std::string& dir) {
  Figure f;
  f.name = "scaling";
  f.title = "One robust-objective evaluation at the published INTSMC gains (medians of paired runs)";
  f.column_names = {"members"};
  std::vector<PlotPanel> panels(2);
  panels[0].x_label = panels[1].x_label = "members of the set";
  panels[0].y_label = "wall time per member (ms)";
  panels[1].y_label = "2 x parallel efficiency (speed-up on equal CPUs)";
  panels[0].log_x = panels[1].log_x = true;
  const std::vector<int> counts = {4, 8, 16, 32, 64, 1000};
  f.columns.push_back({});
  for (int n : counts) f.columns[0].push_back(n);
  const char* colors[] = {"#1f77b4", "#d62728"};
  std::printf("| plant | members | set | 1 thread, CPU 0 (ms) | 1 thread, CPU 1 (ms) | per member, "
              "CPU 0 / CPU 1 (ms) | 2 threads (ms) | efficiency (median, range) | 2 x efficiency |\n"
              "|---|---|---|---|---|---|---|---|---|\n");
  for (std::size_t p = 0; p < plants.size(); ++p) {
    const std::string& plant = plants[p];
    TuneConfig config = LoadTune(plant, {});
    if (config.problem.simulation.method == IntegrationMethod::kAuto) {
      config.problem.simulation.method = ChooseTuningMethod(config.problem).method;
    }
    const ScenarioSet set = BuildNormalisedScenarioSet(config.problem, 2);
    std::map<std::string, std::vector<double>> normalisation;
    for (const auto& m : set.members) {
      if (m.nominal) normalisation.emplace(m.scenario.name, m.normalisation);
    }
    const TuningScenario& nominal = set.members.front();
    std::vector<double> per0, per1, per2, equal_cores;
    for (int n : counts) {
      const bool held_out = n == 1000;
      std::vector<TuningScenario> members;
      if (held_out) {
        TuningProblem problem = config.problem;
        problem.held_out.members = n / static_cast<int>(problem.scenario_names.size());
        members = BuildHeldOutSet(problem, normalisation);
      } else {
        // Copies of the nominal member, as the tuning set carries it (limits, normalisation).
        for (int k = 0; k < n; ++k) {
          TuningScenario m = MakeTuningMember(config.problem, nominal.scenario.name, nominal.label,
                                              nominal.truth, nominal.settings);
          m.window = nominal.window;
          m.nominal = k == 0;
          m.constrained = nominal.constrained;
          m.limits = nominal.limits;
          m.requirements = nominal.requirements;
          m.normalisation = nominal.normalisation;
          members.push_back(std::move(m));
        }
      }
      const PairedTiming t = PairedEvaluationSeconds(config, members, held_out ? 3 : 7, !held_out);
      if (!t.pinned && p == 0 && n == counts.front()) {
        std::printf("(not 2 CPUs here: the 1-thread runs are not pinned)\n");
      }
      const double size = static_cast<double>(members.size());
      per0.push_back(1e3 * t.cpu0_s / size);
      per1.push_back(1e3 * t.cpu1_s / size);
      per2.push_back(1e3 * t.two_threads_s / size);
      equal_cores.push_back(2 * t.efficiency);
      std::printf("| %s | %zu | %s | %.1f | %.1f | %.2f / %.2f | %.1f | %.3f (%.3f-%.3f) | %.2f |\n",
                  plant.c_str(), members.size(),
                  held_out ? "held-out" : ("copies of " + nominal.label).c_str(), 1e3 * t.cpu0_s,
                  1e3 * t.cpu1_s, per0.back(), per1.back(), 1e3 * t.two_threads_s, t.efficiency,
                  t.efficiency_low, t.efficiency_high, equal_cores.back());
      std::fflush(stdout);
    }
    const int c = static_cast<int>(f.columns.size());
    f.column_names.insert(f.column_names.end(),
                          {plant + "_1_thread_cpu0_ms_per_member", plant + "_1_thread_cpu1_ms_per_member",
                           plant + "_2_threads_ms_per_member", plant + "_2x_efficiency"});
    f.columns.insert(f.columns.end(), {per0, per1, per2, equal_cores});
    const char* color = colors[p % 2];
    panels[0].series.push_back({plant + ", 1 thread, CPU 0", 0, c, color, 1, 1.5, "linespoints"});
    panels[0].series.push_back({plant + ", 1 thread, CPU 1", 0, c + 1, color, 3, 1.5, "linespoints"});
    panels[0].series.push_back({plant + ", 2 threads", 0, c + 2, color, 2, 1.5, "linespoints"});
    panels[1].series.push_back({plant, 0, c + 3, color, 1, 1.5, "linespoints"});
  }
  f.panels = panels;
  const RenderResult r = RenderFigure(dir, f, FindGnuplot());
  std::printf("\n%s/scaling.csv%s\n", dir.c_str(),
              r.rendered ? ", scaling.png, scaling.svg" : (" (" + r.message + ")").c_str());
}


// --replay PLANT [CONTROLLER] [CSV]: every point of the committed tuning's journal (its global
// stages' trial points, results/PLANT/journal.jsonl) evaluated again on one thread, with ERK
// without and with the stiff switch (simulation.stiff_switch_steps), BDF, and ERK at 100x
// tighter tolerances (the reference); per controller, each setting's time over all points and
// over the tenth where ERK without the switch is slowest, each cost's largest difference from
// the reference, and the most ERK steps one integrator call took in a run that succeeds (what
// the switch must stay above). CSV: one row per point. Where the time of a tuning goes.
void ReplayStudy(const std::string& plant, const std::string& only, const std::string& csv) {
  const std::string journal =
      std::string(SMCTUNE_SOURCE_DIR) + "/results/" + plant + "/journal.jsonl";
  TuneConfig config = LoadTune(plant, {"tune.threads=1"});
  const ScenarioSet set = BuildNormalisedScenarioSet(config.problem, 1);
  std::ifstream in(journal);
  std::map<std::string, std::vector<Eigen::VectorXd>> points;
  for (std::string text; std::getline(in, text);) {
    const JournalLine line = ParseJournalLine(text);
    if (line.type != JournalLine::Type::kCost) continue;
    const std::string name = line.context.substr(0, line.context.find(' '));
    if (only.empty() || name == only) points[name].push_back(line.x);
  }
  struct Setting {
    const char* label;
    IntegrationMethod method;
    double tolerance_factor;
    long stiff_switch_steps;
  };
  const long switch_default = SimulationOptions().stiff_switch_steps;
  const std::vector<Setting> settings = {{"erk_no_switch", IntegrationMethod::kErk, 1, 0},
                                         {"erk", IntegrationMethod::kErk, 1, switch_default},
                                         {"bdf", IntegrationMethod::kBdf, 1, 0},
                                         {"erk_ref", IntegrationMethod::kErk, 0.01, 0}};
  std::FILE* out = csv.empty() ? nullptr : std::fopen(csv.c_str(), "w");
  if (out != nullptr) {
    std::fprintf(out, "controller,point");
    for (const auto& st : settings) std::fprintf(out, ",%s_s,%s_cost", st.label, st.label);
    std::fprintf(out, "\n");
  }
  for (const auto& [name, xs] : points) {
    const auto controller = MakeTuningController(config.problem, name);
    const std::size_t k = settings.size();
    std::vector<std::vector<double>> seconds(k), costs(k);
    for (std::size_t m = 0; m < k; ++m) {
      SimulationOptions sim = config.problem.simulation;
      sim.method = settings[m].method;
      sim.rel_tol *= settings[m].tolerance_factor;
      sim.abs_tol *= settings[m].tolerance_factor;
      sim.stiff_switch_steps = settings[m].stiff_switch_steps;
      RobustObjective objective(*controller, set.members, SearchSpace(*controller, config.problem),
                                sim, ObjectiveOptions(config));
      for (const Eigen::VectorXd& x : xs) {
        const auto start = std::chrono::steady_clock::now();
        costs[m].push_back(objective.Cost(x));
        seconds[m].push_back(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      }
    }
    std::vector<std::size_t> order(xs.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return seconds[0][a] > seconds[0][b]; });
    std::printf("%s, %zu points: s over all points, s over the tenth slowest under ERK, "
                "largest relative difference from erk_ref (points of cost < 10)\n",
                name.c_str(), xs.size());
    for (std::size_t m = 0; m < k; ++m) {
      double all = 0, slow = 0, diff = 0;
      for (std::size_t r = 0; r < order.size(); ++r) {
        const std::size_t i = order[r];
        all += seconds[m][i];
        if (r < order.size() / 10) slow += seconds[m][i];
        if (costs[k - 1][i] < 10) diff = std::max(diff, std::abs(costs[m][i] / costs[k - 1][i] - 1));
      }
      std::printf("  %-13s %8.2f s %8.2f s %.2e\n", settings[m].label, all, slow, diff);
    }
    double failed_s = 0;
    std::size_t failed = 0;
    for (std::size_t i = 0; i < xs.size(); ++i) {
      if (costs[0][i] >= config.problem.objective.failure_penalty) {
        ++failed;
        failed_s += seconds[0][i];
      }
    }
    std::printf("  points with a failed run: %zu, %.2f s of erk_no_switch's time\n", failed, failed_s);
    // The most ERK steps one call took (no switch), over the members, by the point's outcome.
    {
      SimulationOptions sim = config.problem.simulation;
      sim.method = IntegrationMethod::kErk;
      sim.stiff_switch_steps = 0;
      long most_ok = 0, least_failed = std::numeric_limits<long>::max();
      const RobustObjective objective(*controller, set.members,
                                      SearchSpace(*controller, config.problem), sim,
                                      ObjectiveOptions(config));
      for (const Eigen::VectorXd& x : xs) {
        const Gains gains = objective.Decode(x);
        for (const auto& member : set.members) {
          const SimulationResult run = Simulate(*member.plants.truth, *member.plants.nominal,
                                                *controller, gains, member.scenario, sim);
          if (run.ok()) {
            most_ok = std::max(most_ok, run.stats.max_call_steps);
          } else {
            least_failed = std::min(least_failed, run.stats.max_call_steps);
          }
        }
      }
      std::printf("  most ERK steps in one call of a run that succeeds: %ld; least in one that "
                  "fails: %ld\n", most_ok, least_failed);
    }
    std::fflush(stdout);
    if (out != nullptr) {
      for (std::size_t i = 0; i < xs.size(); ++i) {
        std::fprintf(out, "%s,%zu", name.c_str(), i);
        for (std::size_t m = 0; m < k; ++m) std::fprintf(out, ",%.6g,%.17g", seconds[m][i], costs[m][i]);
        std::fprintf(out, "\n");
      }
    }
  }
  if (out != nullptr) std::fclose(out);
}

}  // namespace
}  // namespace smctune

int main(int argc, char** argv) {
  if (argc >= 2 && std::strcmp(argv[1], "--tuning-study") == 0) {
    const std::vector<std::string> plants =
        argc >= 3 ? std::vector<std::string>{argv[2]}
                  : std::vector<std::string>{"robot_2dof", "hydraulic_axis"};
    for (const auto& p : plants) smctune::TuningStudy(p);
    return 0;
  }
  if (argc >= 3 && std::strcmp(argv[1], "--replay") == 0) {
    smctune::ReplayStudy(argv[2], argc >= 4 ? argv[3] : "", argc >= 5 ? argv[4] : "");
    return 0;
  }
  if (argc >= 2 && std::strcmp(argv[1], "--scaling") == 0) {
    std::vector<std::string> plants;
    std::string dir = ".";
    for (int i = 2; i < argc; ++i) {
      if (std::strcmp(argv[i], "--out") == 0 && i + 1 < argc) {
        dir = argv[++i];
      } else {
        plants.push_back(argv[i]);
      }
    }
    if (plants.empty()) plants = {"robot_2dof", "hydraulic_axis"};
    smctune::ScalingStudy(plants, dir);
    return 0;
  }
  smctune::RegisterAll();
  smctune::RegisterObjective();
  smctune::RegisterDeclarative();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
