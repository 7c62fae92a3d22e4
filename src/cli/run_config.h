#pragma once
// A fully validated run: everything a command needs, built before any simulation starts.

#include <memory>
#include <string>
#include <vector>

#include "problems/plant_table.h"
#include "src/controllers/controller_table.h"
#include "src/objective/metrics.h"
#include "src/report/json_io.h"
#include "src/sim/simulation_options.h"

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

}  // namespace smctune
