#pragma once
// Runs of a tuning's gain sets (`simulate --gains FILE[:SET]`): the set chosen from a gains.json,
// and the config keys that simulate it, either inside another run config (its controller and
// gains) or exactly as the report's nominal table did (the whole run from the stored tuning).

#include <string>
#include <vector>

#include "smctune/tuning/tune.h"

namespace smctune {

// "FILE" or "FILE:SET" -> {FILE, SET} (SET "" if absent). A colon inside the path is kept when
// what follows it contains a '/'.
std::pair<std::string, std::string> SplitGainSetSpec(const std::string& spec);

// The gain set `name` of a tuning result, or with name "" the winner: the tuned set of lowest
// robust objective (the report's). Throws ConfigError naming `source`, the set and the choices.
const GainSetResult& FindGainSet(const TuningResult& result, const std::string& name,
                                 const std::string& source);

// The warm start of `smctune tune --start-from FILE[:SET]`, as tune-config keys
// start.<controller>=GAIN=VALUE ... (exact): the set `name` for its controller, or with name ""
// every tuned set of the result for its own controller. Throws ConfigError naming `source`.
std::vector<std::string> StartKeys(const TuningResult& result, const std::string& name,
                                   const std::string& source);

// `smctune report DIR --gains FILE[:SET]`: `set` (from another gains.json, `source`) as a
// reference set of the tuning `into` (name "imported_<set>"): evaluated on into's tuning set
// (its members rebuilt from their records: truth, settings, window, normalisation, limits)
// with the problem's objective, and guarded like a tuned set if options.accuracy_check. Throws
// ConfigError if its controller cannot drive the plant or its gains do not match the law's.
GainSetResult ImportedGainSet(const TuningProblem& problem, const TuningOptions& options,
                              const TuningResult& into, const GainSetResult& set,
                              const std::string& source);

// controller.name, controller.preset = none and every gain, for LoadRunConfig.
std::vector<std::string> GainSetKeys(const GainSetResult& set);

// The run of the report's nominal table of `scenario` ("" : the tuning's first scenario): the
// plant and its parameters, the scenario with its nominal member's truth deviations, settings
// and window, the controller options and the simulation settings with the tuning's integrator,
// as LoadRunConfig keys (GainSetKeys add the gains). Throws ConfigError for an unknown scenario.
std::vector<std::string> NominalRunKeys(const TuningResult& result, const std::string& scenario,
                                        const std::string& source);

}  // namespace smctune
