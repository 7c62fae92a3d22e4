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
  std::string folder;  // tune.folder: the results' folder below results/<plant>/ ("": none)
  TuningProblem problem;
  TuningOptions options;
  std::vector<ConfigEntry> effective;  // every key with its final value, defaults included
};

// Where a command writes the results of `config`: results/<plant>[/<tune.folder>] without --out
// (`out` empty); with --out, `out` itself for one config and out/<plant>[/<tune.folder>] for
// several (`several`).
std::string OutputFolder(const TuneConfig& config, const std::string& out, bool several);

// Loads and validates a tune config plus "KEY=VALUE" overrides (they win over the file).
// Throws ConfigError with one line per violated rule.
TuneConfig LoadTuneConfig(const std::string& path, const std::vector<std::string>& overrides);
// Every key of that config (plant-dependent keys for its plant), with its value, unit, meaning
// and the rules the loader enforces: `smctune list keys` and docs/config-reference.md.
std::vector<KeyDescription> DescribeTuneKeys(const std::string& path,
                                             const std::vector<std::string>& overrides);

// `smctune tune --budget N`: the overrides that give the default stages N global evaluations
// and scale every other budget of `config` that spends simulations by N / its
// global.max_evaluations, rounded, at least 1 (a per-controller stage's global budget, the local
// iterations and polish evaluations, the Pareto sweep's iterations, the adversarial search's
// evaluations and re-tuning budget; a budget of 0, "none", stays 0). A key of `given` (the
// --set overrides, "KEY=VALUE") keeps its value. Throws ConfigError if `given` sets
// global.max_evaluations too or N is not in [1, 1e9].
std::vector<std::string> BudgetOverrides(const TuneConfig& config, long budget,
                                         const std::vector<std::string>& given);

// The tune config stored in a tuning result (its effective config), validated again. Throws
// ConfigError naming `source`.
TuneConfig LoadStoredTuneConfig(const TuningResult& result, const std::string& source);

// A stored effective config with every key it lacks at its default: what a run on it used, in
// the form LoadStoredTuneConfig(...).effective has (a file written before a key existed lacks it,
// and a new key's default is the behaviour from before it, but for the keys of
// WithBehaviourOfOlderFiles). Throws ConfigError naming `source`.
std::vector<ConfigEntry> CompletedEffectiveConfig(const std::vector<ConfigEntry>& stored,
                                                  const std::string& source);

// The one place where older stored configs (gains.json, a journal, a seed study) are brought
// up to date: `stored` with each key whose default is not the behaviour from before it existed
// set, where it lacks it, to the value that behaviour has: simulation.stiff_switch_steps = 0
// (no switch), tune.searches = 1 (one search) and tune.budget_growth = 1 (every search the same
// budget). What every reader of a stored config reads.
std::vector<ConfigEntry> WithBehaviourOfOlderFiles(std::vector<ConfigEntry> stored);

}  // namespace smctune
