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
#include <map>
#include <random>

#include "smctune/config/run_config.h"
#include "smctune/config/tune_config.h"
#include "smctune/objective/metrics.h"
#include "smctune/report/gnuplot.h"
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

void RegisterObjective() {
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

// The fastest of `repeats` evaluations of the published INTSMC gains on `members` on 1 and on 2
// threads, {1 thread, 2 threads} in seconds. The two alternate, so that the load of the shared
// host falls on both alike; the minimum is the least disturbed run.
std::pair<double, double> FastestEvaluationSeconds(const TuneConfig& config,
                                                   const std::vector<TuningScenario>& members,
                                                   int repeats) {
  const auto controller = MakeTuningController(config.problem, "intsmc");
  const Gains gains = PresetGains(*config.problem.plant, *controller);
  double fastest[2] = {HUGE_VAL, HUGE_VAL};
  for (int r = 0; r < repeats; ++r) {
    for (int threads : {1, 2}) {
      RobustObjectiveOptions options = config.problem.objective;
      options.threads = threads;
      const RobustObjective objective(*controller, members,
                                      SearchSpace(*controller, config.problem),
                                      config.problem.simulation, options);
      const auto t0 = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(objective.Evaluate(gains).cost);
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      fastest[threads - 1] = std::min(fastest[threads - 1], t);
    }
  }
  return {fastest[0], fastest[1]};
}

// Issue 11, target 5: the cost of one evaluation against the number of members (random
// sampling of the tune config's box, 4..64 members) and on a 1000-member held-out set, on 1
// and 2 threads, alternating. Prints a table and writes DIR/scaling.{csv,gp,png,svg}.
void ScalingStudy(const std::vector<std::string>& plants, const std::string& dir) {
  Figure f;
  f.name = "scaling";
  f.title = "One robust-objective evaluation at the published INTSMC gains (fastest of 5; 1000: of 2)";
  f.column_names = {"members"};
  std::vector<PlotPanel> panels(2);
  panels[0].x_label = panels[1].x_label = "members of the set";
  panels[0].y_label = "wall time per member (ms)";
  panels[1].y_label = "speed-up, 2 threads / 1 thread";
  panels[0].log_x = panels[1].log_x = true;
  const std::vector<int> counts = {4, 8, 16, 32, 64, 1000};
  f.columns.push_back({});
  for (int n : counts) f.columns[0].push_back(n);
  const char* colors[] = {"#1f77b4", "#d62728"};
  std::printf("| plant | members | set | 1 thread (ms) | per member (ms) | 2 threads (ms) | speed-up |\n"
              "|---|---|---|---|---|---|---|\n");
  for (std::size_t p = 0; p < plants.size(); ++p) {
    const std::string& plant = plants[p];
    std::vector<double> one, two, speedup;
    for (int n : counts) {
      const bool held_out = n == 1000;
      // n members in all, over the config's named scenarios (each gets the same sample).
      TuneConfig config = LoadTune(plant, {"tune.sampling=random"});
      const int per_scenario = n / static_cast<int>(config.problem.scenario_names.size());
      config.problem.random_samples = held_out ? 1 : per_scenario - 1;
      config.problem.held_out.members = per_scenario;
      if (config.problem.simulation.method == IntegrationMethod::kAuto) {
        config.problem.simulation.method = ChooseTuningMethod(config.problem).method;
      }
      const ScenarioSet set = BuildNormalisedScenarioSet(config.problem, 2);
      std::map<std::string, std::vector<double>> normalisation;
      for (const auto& m : set.members) {
        if (m.nominal) normalisation.emplace(m.scenario.name, m.normalisation);
      }
      std::vector<TuningScenario> held;
      if (held_out) held = BuildHeldOutSet(config.problem, normalisation);
      const std::vector<TuningScenario>& members = held_out ? held : set.members;
      const auto [t1, t2] = FastestEvaluationSeconds(config, members, held_out ? 2 : 5);
      const double size = static_cast<double>(members.size());
      one.push_back(1e3 * t1 / size);
      two.push_back(1e3 * t2 / size);
      speedup.push_back(t1 / t2);
      std::printf("| %s | %zu | %s | %.1f | %.2f | %.1f | %.2f |\n", plant.c_str(), members.size(),
                  held_out ? "held-out" : "tuning (random)", 1e3 * t1, one.back(), 1e3 * t2, t1 / t2);
      std::fflush(stdout);
    }
    const int c = static_cast<int>(f.columns.size());
    f.column_names.insert(f.column_names.end(), {plant + "_1_thread_ms_per_member",
                                                 plant + "_2_threads_ms_per_member",
                                                 plant + "_speedup"});
    f.columns.insert(f.columns.end(), {one, two, speedup});
    panels[0].series.push_back({plant + ", 1 thread", 0, c, colors[p % 2], 1, 1.5, "linespoints"});
    panels[0].series.push_back({plant + ", 2 threads", 0, c + 1, colors[p % 2], 2, 1.5, "linespoints"});
    panels[1].series.push_back({plant, 0, c + 2, colors[p % 2], 1, 1.5, "linespoints"});
  }
  f.panels = panels;
  const RenderResult r = RenderFigure(dir, f, FindGnuplot());
  std::printf("\n%s/scaling.csv%s\n", dir.c_str(),
              r.rendered ? ", scaling.png, scaling.svg" : (" (" + r.message + ")").c_str());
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
