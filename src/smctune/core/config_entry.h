#pragma once
// One key of an effective configuration, and one key of a config's reference.

#include <string>
#include <vector>

namespace smctune {

// One key of the effective configuration (defaults included), e.g. {"simulation.rel_tol",
// "1e-06", true}. Numeric values are written as JSON numbers, the others as strings.
struct ConfigEntry {
  std::string key;
  std::string value;
  bool numeric = false;
};

// One key of a config as `smctune list keys` shows it.
struct KeyDescription {
  std::string key;
  std::string value;  // the value the config gives it, else its default ("" for none)
  std::string unit;   // SI ("1" dimensionless, "" for a name or a list)
  std::string doc;    // one line
  // The rules the loader enforces, as its messages state them ("; "-separated): found by loading
  // the config with the key set to "nan", which every rule of a number refuses (each is written
  // !(condition)), so the reference cannot drift from the checks.
  std::string rule;
  std::vector<std::string> choices;  // a key with a fixed set of values
};

}  // namespace smctune
