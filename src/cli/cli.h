#pragma once
// The command-line interface. Exit codes: 0 success, 1 runtime failure (a simulation that did
// not finish, an I/O error), 2 usage or configuration error (nothing is written then), 130
// interrupted.

#include <iosfwd>
#include <string>
#include <vector>

#include "src/cli/run_config.h"
#include "src/cli/tune.h"

namespace smctune {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

// args excludes the program name. Never throws.
int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

// Loads an INI config (path may be empty) plus "KEY=VALUE" overrides (they win over the file),
// validates every value and builds plants, controller and scenario. Throws ConfigError with one
// line per violated rule, each naming the source, the key, the value and the rule.
RunConfig LoadRunConfig(const std::string& path, const std::vector<std::string>& overrides);

// Loads and validates a tune config (sections plant, scenario, uncertainty, tune, constraints,
// controller, global, local, bounds, simulation). Throws ConfigError.
TuneConfig LoadTuneConfig(const std::string& path, const std::vector<std::string>& overrides);

// The tune config stored in a gains.json (its effective config), validated again. Throws
// ConfigError naming `source`.
TuneConfig LoadReportedTuneConfig(const TuneReport& report, const std::string& source);

// LoadRunConfig without a file: plant, controller and scenario by name (published presets and
// defaults for everything else), plus overrides.
RunConfig LoadNamedRun(const std::string& plant, const std::string& controller,
                       const std::string& scenario, std::vector<std::string> overrides = {});

}  // namespace smctune
