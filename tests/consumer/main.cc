// The C++ API from an installed smctune (the README's example). Usage:
//   consumer SOURCE_DIR CLI_GAINS_JSON EVALUATIONS DATA_DIR
// 1. Builds the robot's published INTSMC loop from the plant and controller tables alone and
//    simulates it; the same run loaded from its config file must give the same RMSE, bit for bit.
// 2. Tunes with the C++ API (LoadTuneConfig -> Tune) and checks every gain set's gains and robust
//    cost against the gains.json that the installed `smctune tune` wrote for the same config.
// 3. Tunes an installed plant file found by name (DATA_DIR/problems) from a problem filled by
//    hand: every field not set keeps its default.
// Exit 0 if everything agrees.

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "smctune/config/data_files.h"
#include "smctune/config/run_config.h"
#include "smctune/config/tune_config.h"
#include "smctune/controllers/controller_table.h"
#include "smctune/objective/metrics.h"
#include "smctune/problems/plant_file.h"
#include "smctune/problems/plant_table.h"
#include "smctune/report/json_io.h"
#include "smctune/sim/simulate.h"
#include "smctune/tuning/search_space.h"
#include "smctune/tuning/tune.h"

namespace {

int Fail(const std::string& message) {
  std::fprintf(stderr, "consumer: %s\n", message.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace smctune;
  if (argc != 5) return Fail("usage: consumer SOURCE_DIR CLI_GAINS_JSON EVALUATIONS DATA_DIR");
  const std::string source = argv[1];

  // 1. A closed loop from the tables: nominal model + true plant, law, published gains.
  const PlantEntry& robot = FindPlant("robot_2dof", "plant");
  const PlantPair plants = MakePlantPair(robot, DefaultValues(robot.params), DefaultValues(robot.truth));
  const ScenarioEntry& tracking = robot.FindScenario("tracking", "scenario");
  const Scenario scenario = robot.make_scenario("tracking", DefaultValues(tracking.params), *plants.truth);
  const auto intsmc = FindController("intsmc", "controller").make(LawContextOf(robot), ControllerOptions{});
  SimulationOptions simulation;
  simulation.method = IntegrationMethod::kAdams;  // the robot's recommended integrator
  const SimulationResult run = Simulate(*plants.truth, *plants.nominal, *intsmc,
                                        PresetGains(robot, *intsmc), scenario, simulation);
  if (!run.ok()) return Fail("simulation failed: " + run.message);
  const TrackingMetrics metrics = ComputeMetrics(run.trajectory, *plants.truth, {0, scenario.horizon_s});
  const RunConfig loaded = LoadRunConfig(source + "/configs/robot_2dof_intsmc_tracking.ini", {});
  const TrackingMetrics from_config =
      ComputeMetrics(SimulateRun(loaded).trajectory, *loaded.plants.truth, loaded.window);
  std::printf("published INTSMC, robot tracking: RMSE e_q1 = %.9g rad (config file: %.9g rad)\n",
              metrics.error_rmse[0], from_config.error_rmse[0]);
  if (metrics.error_rmse != from_config.error_rmse) return Fail("C++ run differs from the config's");

  // 2. Tuning through the API, against the CLI's gains.json of the same config.
  const TuneConfig config = LoadTuneConfig(
      source + "/configs/robot_2dof.tune.ini",
      {"global.max_evaluations=" + std::string(argv[3]), "local.max_iterations=2",
       "pareto.enabled=false"});
  const TuningResult result = Tune(config.problem, config.options);
  std::ifstream in(argv[2]);
  std::stringstream text;
  text << in.rdbuf();
  const TuningResult cli = ParseTuningResult(text.str(), argv[2]);
  if (cli.gain_sets.size() != result.gain_sets.size()) return Fail("gain set count differs");
  for (std::size_t k = 0; k < result.gain_sets.size(); ++k) {
    const GainSetResult& a = result.gain_sets[k];
    const GainSetResult& b = cli.gain_sets[k];
    std::printf("%-17s robust objective %.12g (CLI %.12g)\n", a.name.c_str(), a.evaluation.cost,
                b.evaluation.cost);
    // gains.json stores shortest round-trip decimals: equality is exact.
    if (a.name != b.name || a.gains != b.gains || a.evaluation.cost != b.evaluation.cost) {
      return Fail("gain set " + a.name + " differs from the CLI's");
    }
  }

  // 3. An installed plant file by name, tuned from a problem filled by hand.
  const std::string path = ResolvePlantFilePath("duffing");
  if (path.rfind(argv[4], 0) != 0) return Fail("duffing resolved to " + path + ", not in " + argv[4]);
  const PlantEntry& duffing = LoadPlantFile(path);
  TuningProblem problem;
  problem.plant = &duffing;
  problem.plant_params = DefaultValues(duffing.params);
  problem.scenario_names = {"tracking"};
  problem.uncertainty = {{"m_scale", {0.9, 1.1}}};
  TuningOptions options;
  options.global.max_evaluations = std::stol(argv[3]);
  options.local.max_iterations = 2;
  options.searches = 1;
  const TuningResult tuned = Tune(problem, options);
  for (const GainSetResult& g : tuned.gain_sets) {
    std::printf("duffing %-17s robust objective %.6g\n", g.name.c_str(), g.evaluation.cost);
    if (!g.evaluation.ok) return Fail("duffing " + g.name + " failed");
  }
  std::printf("consumer: OK\n");
  return 0;
}
