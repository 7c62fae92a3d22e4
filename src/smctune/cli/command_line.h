#pragma once
// Argument parsing shared by the subcommands (Boost.Program_options) and the subcommand entry
// points, one per file: simulate_command.cc, validate_command.cc, tune_command.cc,
// report_command.cc, seed_study_command.cc, check_plant_command.cc, list_command.cc.

#include <boost/program_options.hpp>
#include <iosfwd>
#include <string>
#include <vector>

#include "smctune/cli/cli.h"
#include "smctune/core/atomic_file.h"

namespace smctune {

namespace po = boost::program_options;

struct CommandLine {
  po::variables_map vm;
  bool help = false;
  bool Has(const std::string& key) const { return vm.count(key) > 0; }
  // The repeatable --set KEY=VALUE texts (none when absent).
  std::vector<std::string> Sets() const;
};

// Parses `args` strictly (unknown options are errors). Throws ConfigError with the usage.
CommandLine ParseCommand(const std::string& command, const std::vector<std::string>& args,
                         const po::options_description& options,
                         const po::positional_options_description& positional);

// Prints the usage and returns true if --help was given.
bool ShowHelp(const CommandLine& cl, const po::options_description& options, std::ostream& out);

// The required positional argument `key` of a command (shown as NAME in the usage error).
std::string Positional(const CommandLine& cl, const std::string& key, const std::string& command,
                       const std::string& name, const po::options_description& options);

// Checks, before any work, that `dir` (the value of `option`, e.g. "--out") can be an output
// folder: not empty, not an existing file, and its nearest existing ancestor a writable folder
// (tried with a probe file that is removed at once; nothing else is created). Throws ConfigError naming the option, the value and the rule.
void CheckOutputFolder(const std::string& dir, const std::string& option);

// Locks output folder `dir` (creating it) for the rest of the command, after every input was
// validated and before the work, and removes the temporary files a killed run left there. Throws
// ConfigError naming the option when another smctune run holds the folder: two runs into one
// folder are refused rather than interleaved.
FolderLock LockOutputFolder(const std::string& dir, const std::string& option);

// The subcommands: args exclude the command name; they throw ConfigError for bad input.
int SimulateCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int ValidateCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int TuneCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int ReportCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int SeedStudyCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int CheckPlantCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int ListCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

// `smctune report DIR` on DIR/gains.json (tune runs it after each plant).
// `imports`: report --gains FILE[:SET] specs (reference sets from other tunings).
int ReportDirectory(const std::string& dir, bool quiet, std::ostream& out, std::ostream& err,
                    const std::vector<std::string>& imports = {});

}  // namespace smctune
