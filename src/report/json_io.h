#pragma once
// JSON documents written by smctune (the only unit that includes nlohmann-json).

#include <string>
#include <vector>

#include "src/model/controller.h"
#include "src/model/plant.h"
#include "src/objective/metrics.h"
#include "src/sim/simulate.h"

namespace smctune {

// One key of the effective configuration (defaults included), e.g. {"simulation.rel_tol",
// "1e-06", true}. Numeric values are written as JSON numbers, the others as strings.
struct ConfigEntry {
  std::string key;
  std::string value;
  bool numeric = false;
};

// summary.json of `smctune simulate`: status, metrics, statistics, gains, effective config and
// library versions. Wall time is kept in its own field ("timing") so the rest is reproducible.
std::string SimulationSummaryJson(const std::vector<ConfigEntry>& effective_config,
                                  const Plant& plant, const Controller& controller,
                                  const Gains& gains, const SimulationResult& result,
                                  const TrackingMetrics& metrics);

// "smctune 0.1.0"
std::string SmctuneVersion();

}  // namespace smctune
