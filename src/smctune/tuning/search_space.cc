#include "smctune/tuning/search_space.h"

#include <algorithm>

#include "smctune/controllers/controller_table.h"
#include "smctune/core/config_error.h"

namespace smctune {

std::vector<SearchDimension> SearchSpace(const Controller& controller, const TuningProblem& c) {
  std::vector<SearchDimension> space;
  const auto bounds = c.bounds.find(std::string(controller.name()));
  const auto scales = c.scales.find(std::string(controller.name()));
  for (const auto& spec : controller.gain_specs()) {
    SearchDimension d{spec.name, spec.search_lower, spec.search_upper, spec.log_scale};
    if (bounds != c.bounds.end()) {
      auto it = bounds->second.find(spec.name);
      if (it != bounds->second.end()) {
        d.lower = it->second.first;
        d.upper = it->second.second;
      }
    }
    if (scales != c.scales.end()) {
      auto it = scales->second.find(spec.name);
      if (it != scales->second.end()) {
        d.log_scale = it->second != GainScale::kLinear;
        d.log_origin = it->second == GainScale::kLogExcess ? spec.lower : 0.0;
      }
    }
    space.push_back(d);
  }
  return space;
}

std::vector<std::string> ClampedStartWarnings(const TuningProblem& problem) {
  std::vector<std::string> lines;
  for (const auto& name : problem.controllers) {
    const auto controller = MakeTuningController(problem, name);
    const bool given = problem.start.count(name) > 0;
    if (!given && !HasPresetGains(*problem.plant, *controller)) continue;  // the box's centre
    const Gains start = given ? problem.start.at(name) : PresetGains(*problem.plant, *controller);
    const auto space = SearchSpace(*controller, problem);
    for (std::size_t i = 0; i < space.size(); ++i) {
      const SearchDimension& d = space[i];
      const double g = start[static_cast<Eigen::Index>(i)];
      if (g >= d.lower && g <= d.upper) continue;
      lines.push_back("the " + name + " search starts at " + d.name + " = " +
                      FormatNumber(std::clamp(g, d.lower, d.upper)) + ", not at its " +
                      (given ? "start.<controller> value " : "preset ") + FormatNumber(g) +
                      " (outside the search bounds [" + FormatNumber(d.lower) + ", " +
                      FormatNumber(d.upper) + "]; bounds." + name + "." + d.name + " sets them)");
    }
  }
  return lines;
}

bool HasPresetGains(const PlantEntry& plant, const Controller& controller) {
  return plant.FindPreset(controller.name(), "paper") != nullptr;
}

Gains PresetGains(const PlantEntry& plant, const Controller& controller) {
  const GainPreset* preset = plant.FindPreset(controller.name(), "paper");
  SMCTUNE_CHECK(preset != nullptr);
  Gains g(controller.num_gains());
  for (int i = 0; i < controller.num_gains(); ++i) {
    g[i] = preset->gains.at(controller.gain_specs()[static_cast<std::size_t>(i)].name);
  }
  return g;
}

std::unique_ptr<Controller> MakeTuningController(const TuningProblem& c, const std::string& name) {
  return FindController(name, "tune.controllers")
      .make(LawContextOf(*c.plant), c.controller_options);
}

}  // namespace smctune
