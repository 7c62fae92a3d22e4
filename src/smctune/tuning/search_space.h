#pragma once
// The controllers of a tuning problem and their search boxes.

#include <memory>
#include <string>
#include <vector>

#include "smctune/tuning/tuning_problem.h"

namespace smctune {

// The controller `name` built for the problem's plant (its chain order and output unit) with the
// problem's controller options. Throws ConfigError if the law cannot drive the plant.
std::unique_ptr<Controller> MakeTuningController(const TuningProblem& problem,
                                                 const std::string& name);

// The search box of a controller: its declared search ranges, narrowed by problem.bounds.
std::vector<SearchDimension> SearchSpace(const Controller& controller,
                                         const TuningProblem& problem);

// One line per gain whose search would start outside the controller's search box, where the
// search clamps it: the published preset (problem.start inside the box is a validated rule),
// e.g. "the intsmc search starts at K = 1000, not at its preset 2000 (outside the search bounds
// [0.1, 1000]; bounds.intsmc.K sets them)". Empty when every start lies in its box.
std::vector<std::string> ClampedStartWarnings(const TuningProblem& problem);

// True if the plant has a "paper" preset for the controller.
bool HasPresetGains(const PlantEntry& plant, const Controller& controller);
// The "paper" preset of a controller (internal invariant: HasPresetGains).
Gains PresetGains(const PlantEntry& plant, const Controller& controller);

}  // namespace smctune
