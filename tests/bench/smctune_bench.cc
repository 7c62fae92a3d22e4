// smctune_bench: wall time of one closed-loop simulation with the published gains.
//
//   build/smctune_bench                                  all cases
//   build/smctune_bench --benchmark_filter=Robot         one plant
//
// Counters per simulation: CVODE steps, RHS evaluations (incl. difference-quotient Jacobians),
// restarts, and the largest relative RMSE change against a 100x tighter reference run (the
// convergence criterion of tests/sim/convergence_test.cc), so that the fastest settings that
// still pass it can be read off the table.

#include <benchmark/benchmark.h>

#include <cmath>

#include "src/cli/cli.h"
#include "src/cli/commands.h"
#include "src/objective/metrics.h"
#include "src/sim/simulate.h"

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

}  // namespace
}  // namespace smctune

int main(int argc, char** argv) {
  smctune::RegisterAll();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
