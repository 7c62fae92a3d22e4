#include "smctune/config/run_config.h"

#include <cmath>
#include <limits>

#include "smctune/config/data_files.h"
#include "smctune/config/key_reader.h"
#include "smctune/controllers/controller_table.h"

namespace smctune {
namespace {

// The config of `smctune simulate`.
class Loader : public KeyReader {
 public:
  Loader(const std::string& path, const std::vector<std::string>& overrides)
      : KeyReader(path, overrides, {"plant", "scenario", "controller", "simulation", "metrics"}) {}
  RunConfig Load();
};

// Long (about 125 lines): names first (they decide which keys exist), then the key table of
// this plant x scenario x controller, then the typed reads, in that order, sharing the entries
// found at the start; the steps are commented blocks.
RunConfig Loader::Load() {
  RunConfig run;
  run.source = source_ == "--set" ? "" : source_;
  // Names first: they decide which keys exist.
  run.plant = &ReadPlant();
  const std::string controller_name = Lookup(given_, "controller.name", "");
  if (controller_name.empty()) {
    throw ConfigError(source_ + ": controller.name is missing; valid choices are: " +
                      JoinNames(ControllerNames()));
  }
  const PlantEntry& plant = *run.plant;
  const ControllerEntry* controller_entry = nullptr;
  try {
    controller_entry = &FindController(controller_name, "controller.name");
  } catch (const ConfigError& e) {
    throw ConfigError(Where("controller.name") + ": " + e.what());
  }
  run.scenario_name = Lookup(given_, "scenario.name", plant.scenarios.front().name);
  const ScenarioEntry* scenario_entry = nullptr;
  try {
    scenario_entry = &plant.FindScenario(run.scenario_name, "scenario.name");
  } catch (const ConfigError& e) {
    throw ConfigError(Where("scenario.name") + ": " + e.what());
  }
  run.controller_name = controller_name;

  // The key table of this plant, scenario and controller.
  std::vector<std::string> scenario_names;
  for (const auto& s : plant.scenarios) scenario_names.push_back(s.name);
  DeclarePlant(plant);
  table_.AddParams("plant", plant.params);
  table_.Add({"scenario.name", plant.scenarios.front().name, false, scenario_names})
      .Doc("", "the scenario: reference, initial state, horizon and the true plant's deviations");
  table_.AddParams("scenario", plant.truth);
  table_.AddParams("scenario", scenario_entry->params);
  table_.Add({"controller.name", controller_name, false, ControllerNames()})
      .Doc("", "the sliding-mode law");
  std::vector<std::string> presets = {"none"};
  for (const auto& p : plant.presets) {
    if (p.controller == controller_name) presets.push_back(p.name);
  }
  const ControllerOptions default_options;
  table_.Add({"controller.preset", presets.size() > 1 ? presets[1] : "none", false, presets})
      .Doc("", "the published gains the controller.<gain> keys default to; none: no preset");
  DeclareControllerOptions();
  DeclareSimulation(plant);
  table_.Add({"metrics.window_start_s", "0"}).Doc("s", "start of the RMSE window");
  table_.Add({"metrics.window_end_s", ""})  // default: the horizon, filled in below
      .Doc("s", "end of the RMSE window (default: the horizon)");

  // The controller (its gains are keys too). Options first: they must be valid to build it.
  run.controller_options = ReadControllerOptions();
  ControllerOptions build_options = run.controller_options;
  if (!violations_.empty()) build_options = default_options;
  try {
    run.controller = controller_entry->make(LawContextOf(plant), build_options);
  } catch (const ConfigError& e) {
    throw ConfigError(Where("controller.name") + ": controller.name = " + controller_name +
                      " cannot control " + plant.name + ": " + e.what());
  }
  run.preset = Lookup(given_, "controller.preset", table_.Find("controller.preset")->default_text);
  const GainPreset* preset = plant.FindPreset(controller_name, run.preset);
  for (const auto& spec : run.controller->gain_specs()) {
    std::string default_text;
    if (preset != nullptr) {
      auto it = preset->gains.find(spec.name);
      if (it != preset->gains.end()) default_text = FormatNumber(it->second);
    }
    table_.Add({"controller." + spec.name, default_text})
        .Doc(spec.unit, "gain: " + spec.description);
  }

  CheckKnownKeys();
  // Values, section by section; every violation is collected.
  run.plant_params = Params("plant", plant.params);
  run.truth = Params("scenario", plant.truth);
  run.scenario_values = Params("scenario", scenario_entry->params);
  AddSourced(ValidateValues(plant.params, run.plant_params, "plant"));
  AddSourced(ValidateValues(plant.truth, run.truth, "scenario"));
  AddSourced(ValidateValues(scenario_entry->params, run.scenario_values, "scenario"));

  run.gains.resize(run.controller->num_gains());
  for (int i = 0; i < run.controller->num_gains(); ++i) {
    const auto& name = run.controller->gain_specs()[static_cast<std::size_t>(i)].name;
    const std::string key = "controller." + name;
    if (Text(key).empty()) {
      violations_.AddMessage(Where(key) + ": " + key + " is missing (controller.preset = " +
                             run.preset + " gives no value; valid presets: " +
                             JoinNames(presets) + ")");
      run.gains[i] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    run.gains[i] = Number(key);
  }
  AddSourced(run.controller->ValidateGains(run.gains, "controller"));

  run.simulation = ReadSimulation();
  Violations sim = FindViolations(run.simulation, "simulation");
  if (sim.empty() && std::isfinite(run.scenario_values["horizon_s"]) &&
      run.simulation.output_interval_s > run.scenario_values["horizon_s"]) {
    sim.Add("simulation.output_interval_s", run.simulation.output_interval_s,
            "simulation.output_interval_s <= scenario.horizon_s = " +
                FormatNumber(run.scenario_values["horizon_s"]));
  }
  AddSourced(sim);  // an invalid max_num_steps text was reported by Whole and left at its default

  const double horizon = run.scenario_values["horizon_s"];
  run.window.start_s = Number("metrics.window_start_s");
  run.window.end_s = given_.count("metrics.window_end_s") ? Number("metrics.window_end_s") : horizon;
  if (std::isfinite(horizon)) AddSourced(FindViolations(run.window, horizon, "metrics"));

  violations_.ThrowIfAny();

  // Build the plants and the scenario (rules linking several values throw ConfigError here).
  try {
    run.plants = MakePlantPair(plant, run.plant_params, run.truth);
    run.scenario = plant.make_scenario(run.scenario_name, run.scenario_values, *run.plants.truth);
  } catch (const ConfigError& e) {
    throw ConfigError(Sourced(e.what()));
  }
  // The output grid must fit in memory (else std::bad_alloc inside the run).
  const Violations memory = FindMemoryViolations(*run.plants.truth, *run.controller,
                                                 run.scenario.horizon_s, run.simulation);
  if (!memory.empty()) {
    // The source named is that of the key given by --set, if one of the two was.
    const std::string key = Where("simulation.output_interval_s") == "--set"
                                ? "simulation.output_interval_s"
                                : "scenario.horizon_s";
    throw ConfigError(Where(key) + ": " + memory.messages().front());
  }

  // The effective configuration: every key with its final value.
  run.effective = Effective();
  for (auto& e : run.effective) {
    if (e.key == "metrics.window_end_s") e.value = FormatNumber(run.window.end_s);
  }
  return run;
}

}  // namespace

RunConfig LoadRunConfig(const std::string& path, const std::vector<std::string>& overrides) {
  Loader loader(ResolveConfigPath(path), overrides);
  return loader.Load();
}

std::vector<KeyDescription> DescribeRunKeys(const std::string& path,
                                            const std::vector<std::string>& overrides) {
  return DescribeKeysOf<Loader>(ResolveConfigPath(path), overrides);
}

RunConfig LoadNamedRun(const std::string& plant, const std::string& controller,
                       const std::string& scenario, std::vector<std::string> overrides) {
  overrides.insert(overrides.begin(), {"plant.name=" + plant, "controller.name=" + controller,
                                       "scenario.name=" + scenario});
  return LoadRunConfig("", overrides);
}

SimulationResult SimulateRun(const RunConfig& run) {
  return Simulate(*run.plants.truth, *run.plants.nominal, *run.controller, run.gains, run.scenario,
                  run.simulation);
}

AccuracyCheck CheckRunAccuracy(const RunConfig& run, const SimulationResult& result,
                               double factor, double bound) {
  AccuracyCheck check;
  check.run = true;
  check.bound = bound;
  const Plant& plant = *run.plants.truth;
  const TrackingMetrics metrics = ComputeMetrics(result.trajectory, plant, run.window);
  for (const auto& [label, simulation] : AccuracyReferences(run.simulation, factor)) {
    const SimulationResult again = Simulate(*run.plants.truth, *run.plants.nominal,
                                            *run.controller, run.gains, run.scenario, simulation);
    CompareOutcome(result.ok(), again.ok(), "the run", label, &check,
                   result.ok() ? again.message : result.message);
    if (!result.ok() || !again.ok()) continue;
    const TrackingMetrics m = ComputeMetrics(again.trajectory, plant, run.window);
    for (std::size_t c = 0; c < metrics.error_rmse.size(); ++c) {
      const SignalInfo s = ErrorSignalOfColumn(plant, static_cast<int>(c));
      if (CompareNumber(metrics.error_rmse[c], m.error_rmse[c], "RMSE of " + s.name, label,
                        &check)) {
        check.channel = static_cast<int>(c);
      }
    }
    for (std::size_t j = 0; j < metrics.effort.size(); ++j) {
      const std::string& input = plant.shape().inputs[j].name;
      const auto& e = metrics.effort[j];
      const auto& r = m.effort[j];
      if (CompareNumber(e.rms, r.rms, "RMS " + input, label, &check)) check.channel = -1;
      if (CompareNumber(e.max_abs, r.max_abs, "max |" + input + "|", label, &check)) check.channel = -1;
      if (CompareNumber(e.total_variation_per_s, r.total_variation_per_s, "TV/s of " + input,
                        label, &check)) {
        check.channel = -1;
      }
    }
  }
  FinishAccuracyCheck(&check);
  return check;
}

}  // namespace smctune
