#pragma once
// One key of an effective configuration.

#include <string>

namespace smctune {

// One key of the effective configuration (defaults included), e.g. {"simulation.rel_tol",
// "1e-06", true}. Numeric values are written as JSON numbers, the others as strings.
struct ConfigEntry {
  std::string key;
  std::string value;
  bool numeric = false;
};

}  // namespace smctune
