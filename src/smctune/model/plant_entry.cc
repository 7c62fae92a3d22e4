#include "smctune/model/plant_entry.h"

#include "smctune/core/config_error.h"

namespace smctune {

const ScenarioEntry& PlantEntry::FindScenario(std::string_view scenario,
                                              const std::string& key) const {
  std::vector<std::string> names;
  for (const auto& s : scenarios) {
    if (s.name == scenario) return s;
    names.push_back(s.name);
  }
  throw ConfigError(key + " = " + std::string(scenario) + " violates: valid choices for " + name +
                    " are: " + JoinNames(names));
}

const GainPreset* PlantEntry::FindPreset(std::string_view controller,
                                         std::string_view preset) const {
  for (const auto& p : presets) {
    if (p.controller == controller && p.name == preset) return &p;
  }
  return nullptr;
}

LawContext LawContextOf(const PlantEntry& plant) {
  LawContext context;
  context.order = plant.chain_order;
  context.outputs = plant.outputs;
  context.inputs = plant.inputs;
  return context;
}

PlantPair MakePlantPair(const PlantEntry& entry, const ParamValues& params,
                        const ParamValues& truth) {
  PlantPair pair;
  pair.nominal = entry.make_plant(params, NominalValues(entry.truth));
  pair.truth = entry.make_plant(params, truth);
  return pair;
}

}  // namespace smctune
