#pragma once
// A plant's table entry: what the config layer, the tuner and the report need to know about a
// plant without building one (its parameter specs, scenarios, presets, chain order and tracked
// output's unit), plus the factories that build instances. Compiled plants are listed in
// src/smctune/problems/plant_table.cc; plant files build theirs in src/smctune/problems/plant_file.cc.
//
// Each entry declares three parameter lists, all validated against their specs before anything
// runs:
//   params    config section [plant]:    the nominal physical parameters (the controller's model);
//   truth     config section [scenario]: how the true plant deviates from the nominal one
//             (mass scales, disturbance, load mass error). `nominal_value` is what the controller
//             assumes, `default_value` the paper's scenario value, the uncertainty bounds what the
//             tuner may sample;
//   scenarios config section [scenario]: named scenarios with initial state, horizon, reference.

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "smctune/core/param_spec.h"
#include "smctune/model/controller.h"
#include "smctune/model/plant.h"
#include "smctune/model/scenario.h"

namespace smctune {

struct ScenarioEntry {
  std::string name;
  std::string summary;
  std::vector<ParamSpec> params;  // defaults are this scenario's values
};

// A published gain set ("paper" = the seed paper's tables).
struct GainPreset {
  std::string controller;
  std::string name;
  std::string source;  // where the numbers come from
  std::map<std::string, double> gains;
};

// A published RMSE of an error signal over a scenario's whole horizon, with the preset gains
// (what `smctune validate --plant-file` compares against).
struct PublishedRmse {
  std::string controller, scenario, signal;  // signal: "e_q1", "de_x_p", ...
  double value = 0;                          // in the signal's SI unit
};

struct PlantEntry {
  std::string name;
  std::string summary;
  std::vector<ParamSpec> params;
  std::vector<ParamSpec> truth;
  std::vector<ScenarioEntry> scenarios;  // the first is the default
  std::vector<GainPreset> presets;
  // Recommended settings of other sections, as config key -> value (e.g. the integrator).
  std::map<std::string, std::string> recommended;
  // Figures of `smctune report` that reproduce a figure of the source paper, by figure name
  // ("tracking_outputs" -> "paper Fig. 2"), for the captions.
  std::map<std::string, std::string> paper_figures;
  // Builds one plant instance. Throws ConfigError for rules linking several parameters.
  std::function<std::unique_ptr<Plant>(const ParamValues& params, const ParamValues& truth)>
      make_plant;
  // Builds a scenario for the given truth instance. Throws ConfigError for invalid values.
  std::function<Scenario(const std::string& scenario, const ParamValues& values,
                         const Plant& truth)>
      make_scenario;
  std::vector<PublishedRmse> published;  // plant files only ([published])
  // The plant file it was loaded from (empty for a compiled plant).
  std::string file;
  // The chain order n, the tracked outputs and the inputs of every instance, and the SI unit of
  // the (first) tracked output: what a controller is built for (checked against instances by the
  // plant conformance tests).
  int chain_order = 0;
  std::vector<SignalInfo> outputs;  // one per channel
  std::vector<SignalInfo> inputs;   // one per channel
  std::string output_unit;

  const ScenarioEntry& FindScenario(std::string_view scenario, const std::string& key) const;
  const GainPreset* FindPreset(std::string_view controller, std::string_view preset) const;
};

// What a controller for this plant is built for.
LawContext LawContextOf(const PlantEntry& plant);

// The closed-loop pair of one scenario: the controller's nominal model and the true plant.
struct PlantPair {
  std::unique_ptr<Plant> nominal;
  std::unique_ptr<Plant> truth;
};
PlantPair MakePlantPair(const PlantEntry& entry, const ParamValues& params,
                        const ParamValues& truth);

}  // namespace smctune
