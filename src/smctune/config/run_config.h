#pragma once
// The config of one closed-loop run (`smctune simulate`): everything a run needs, validated
// and built before any simulation starts.

#include <memory>
#include <string>
#include <vector>

#include "smctune/controllers/controller_options.h"
#include "smctune/core/config_entry.h"
#include "smctune/model/controller.h"
#include "smctune/model/plant_entry.h"
#include "smctune/objective/metrics.h"
#include "smctune/sim/simulate.h"
#include "smctune/sim/simulation_options.h"
#include "smctune/tuning/accuracy_guard.h"

namespace smctune {

struct RunConfig {
  std::string source;  // the config file ("" when built from --set keys only)
  const PlantEntry* plant = nullptr;
  std::string scenario_name;
  ParamValues plant_params;     // [plant]
  ParamValues truth;            // [scenario], deviations of the true plant
  ParamValues scenario_values;  // [scenario], initial state, horizon, reference
  std::string controller_name;
  std::string preset;  // "none" or a preset name of the plant table
  ControllerOptions controller_options;
  SimulationOptions simulation;
  TimeWindow window;  // [metrics]
  std::vector<ConfigEntry> effective;  // every key with its final value, defaults included

  // Built from the values above while loading (construction is part of validation).
  PlantPair plants;
  std::unique_ptr<Controller> controller;
  Gains gains;
  Scenario scenario;
};

// Loads an INI config (path may be empty) plus "KEY=VALUE" overrides (they win over the file),
// validates every value and builds plants, controller and scenario. Throws ConfigError with one
// line per violated rule, each naming the source, the key, the value and the rule.
RunConfig LoadRunConfig(const std::string& path, const std::vector<std::string>& overrides);
// Every key of that simulate config, as DescribeTuneKeys.
std::vector<KeyDescription> DescribeRunKeys(const std::string& path,
                                            const std::vector<std::string>& overrides);

// LoadRunConfig without a file: plant, controller and scenario by name (published presets and
// defaults for everything else), plus overrides.
RunConfig LoadNamedRun(const std::string& plant, const std::string& controller,
                       const std::string& scenario, std::vector<std::string> overrides = {});

// Simulates a loaded run (its plants, controller, gains, scenario and simulation options).
SimulationResult SimulateRun(const RunConfig& run);

// The accuracy guard on one run (`smctune simulate --check`): `result` (of `run`) simulated
// again at `factor` times its tolerances and, unless it integrates with Adams, with Adams at
// those tolerances; every error RMSE over the run's window, every input's RMS, max |u| and
// TV/s compared, and a run that fails at one setting but not the other flagged. A relative
// difference above `bound` flags it (AccuracyCheck).
AccuracyCheck CheckRunAccuracy(const RunConfig& run, const SimulationResult& result,
                               double factor = 0.01, double bound = 1e-3);

}  // namespace smctune
