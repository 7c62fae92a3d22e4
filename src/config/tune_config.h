#pragma once
// The config of `smctune tune` (and of `smctune report`, from the effective config stored in a
// gains.json): sections plant, scenario, uncertainty, tune, constraints, controller, global,
// local, bounds, simulation, held_out, read into a TuningProblem and TuningOptions.

#include <string>
#include <vector>

#include "smctune/core/config_entry.h"
#include "smctune/tuning/tune.h"

namespace smctune {

struct TuneConfig {
  std::string source;  // the config file, or "--set"
  TuningProblem problem;
  TuningOptions options;
  std::vector<ConfigEntry> effective;  // every key with its final value, defaults included
};

// Loads and validates a tune config plus "KEY=VALUE" overrides (they win over the file).
// Throws ConfigError with one line per violated rule.
TuneConfig LoadTuneConfig(const std::string& path, const std::vector<std::string>& overrides);

// The tune config stored in a tuning result (its effective config), validated again. Throws
// ConfigError naming `source`.
TuneConfig LoadStoredTuneConfig(const TuningResult& result, const std::string& source);

// A stored effective config with every key it lacks at its default: what a run on it used, in
// the form LoadStoredTuneConfig(...).effective has (a file written before a key existed lacks it,
// and a new key's default is the behaviour from before it, but for simulation.stiff_switch_steps,
// which such a file ran without: WithStiffSwitchOfOlderFiles). Throws ConfigError naming `source`.
std::vector<ConfigEntry> CompletedEffectiveConfig(const std::vector<ConfigEntry>& stored,
                                                  const std::string& source);

}  // namespace smctune
