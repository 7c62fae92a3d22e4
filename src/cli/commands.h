#pragma once
// The subcommands, after their arguments have been parsed and validated (no Boost here).

#include <iosfwd>
#include <string>
#include <vector>

#include "src/cli/run_config.h"
#include "src/sim/simulate.h"

namespace smctune {

// Simulates a loaded run (its plants, controller, gains, scenario and simulation options).
SimulationResult SimulateRun(const RunConfig& run);

// One closed-loop run: DIR/trajectory.csv, DIR/summary.json and a short printed summary.
// Returns 0, or 1 when the simulation did not finish (the files are written all the same).
int RunSimulateCommand(const RunConfig& run, const std::string& dir, bool quiet,
                       std::ostream& out, std::ostream& err);

// Published gains vs the paper for the given plants: DIR/validate.csv, DIR/validate.md.
int RunValidateCommand(const std::vector<std::string>& plants, const std::string& dir,
                       std::ostream& out, std::ostream& err);

// Lists plants (with scenarios, parameters and presets) and controllers (with their gains).
// validate for a plant file: every preset on every scenario, against its [published] RMSEs.
int RunValidatePlantFileCommand(const std::string& path, const std::string& dir,
                                std::ostream& out, std::ostream& err);
int RunListCommand(std::ostream& out);

}  // namespace smctune
