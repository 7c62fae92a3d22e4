// smctune's command table and the argument helpers shared by the subcommands: the only place,
// with the subcommand files, that parses argv (Boost.Program_options).

#include "smctune/cli/cli.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <ostream>
#include <sstream>

#include "smctune/cli/command_line.h"
#include "smctune/core/config_error.h"
#include "smctune/report/json_io.h"

namespace smctune {
namespace {

const char* const kUsage =
    "usage: smctune <command> [options]\n"
    "\n"
    "commands:\n"
    "  simulate CONFIG [--set KEY=VALUE]... [--out DIR]   one closed-loop run\n"
    "  validate [--plant NAME] [--out DIR]                published gains vs the paper\n"
    "  tune [CONFIG]... [--set KEY=VALUE]... [--out DIR] [--quiet]\n"
    "                                                     robust NLopt -> Ceres gain tuning\n"
    "  report DIR [--quiet]                               report of a tune run (DIR/gains.json)\n"
    "  seed-study [CONFIG]... [--seeds N]                 tuned costs at seeds 1..N, the spread\n"
    "  check-plant FILE                                   verify a plant file numerically\n"
    "  list                                               plants, scenarios, controllers\n"
    "  help, --help; --version\n"
    "\n"
    "`smctune <command> --help` describes a command. All quantities are SI.\n";

struct Command {
  const char* name;
  int (*run)(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
};

// The subcommands, in the order of the usage text.
const Command kCommands[] = {
    {"simulate", &SimulateCommand}, {"validate", &ValidateCommand},
    {"tune", &TuneCommand},         {"report", &ReportCommand},
    {"seed-study", &SeedStudyCommand},
    {"check-plant", &CheckPlantCommand}, {"list", &ListCommand},
};

}  // namespace

std::vector<std::string> CommandLine::Sets() const {
  return Has("set") ? vm["set"].as<std::vector<std::string>>() : std::vector<std::string>{};
}

CommandLine ParseCommand(const std::string& command, const std::vector<std::string>& args,
                         const po::options_description& options,
                         const po::positional_options_description& positional) {
  CommandLine cl;
  try {
    po::store(po::command_line_parser(args).options(options).positional(positional).run(), cl.vm);
    po::notify(cl.vm);
  } catch (const po::error& e) {
    std::ostringstream text;
    text << "smctune " << command << ": " << e.what() << "\n\n" << options;
    throw ConfigError(text.str());
  }
  cl.help = cl.vm.count("help") > 0;
  return cl;
}

bool ShowHelp(const CommandLine& cl, const po::options_description& options, std::ostream& out) {
  if (cl.help) out << options << "\n";
  return cl.help;
}

// The required positional argument `key` of a command (shown as NAME in the usage error).
void CheckOutputFolder(const std::string& dir, const std::string& option) {
  namespace fs = std::filesystem;
  if (dir.empty()) {
    throw ConfigError(option + " = \"\" violates: an output folder is required (an empty path "
                      "would write into the working directory's root)");
  }
  std::error_code ec;
  const fs::path path(dir);
  if (fs::exists(path, ec) && !fs::is_directory(path, ec)) {
    throw ConfigError(option + " = " + dir + " violates: it exists and is not a folder");
  }
  fs::path existing = fs::absolute(path, ec);
  while (!existing.empty() && !fs::exists(existing, ec)) existing = existing.parent_path();
  if (!fs::is_directory(existing, ec)) {
    throw ConfigError(option + " = " + dir + " violates: " + existing.string() +
                      " is not a folder, so the folder cannot be created");
  }
  // A probe file, removed at once: access(W_OK) says yes to root on a read-only file system.
  const fs::path probe = existing / (".smctune-probe-" + std::to_string(::getpid()));
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0) {
    throw ConfigError(option + " = " + dir + " violates: " + existing.string() +
                      " is not writable (" + std::strerror(errno) + ")");
  }
  ::close(fd);
  fs::remove(probe, ec);
}

FolderLock LockOutputFolder(const std::string& dir, const std::string& option) {
  FolderLock lock(dir);
  if (!lock.held()) {
    throw ConfigError(option + " = " + dir + " violates: another smctune run is writing into "
                      "this folder (it holds the folder's lock); wait for it to end or choose "
                      "another folder");
  }
  lock.RemoveStaleTemporaries();
  return lock;
}

std::string Positional(const CommandLine& cl, const std::string& key, const std::string& command,
                       const std::string& name, const po::options_description& options) {
  if (!cl.vm.count(key)) {
    std::ostringstream text;
    text << "smctune " << command << ": " << name << " is missing\n\n" << options;
    throw ConfigError(text.str());
  }
  return cl.vm[key].as<std::string>();
}

int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  try {
    // `smctune help COMMAND` is `smctune COMMAND --help`.
    if (args.size() == 2 && args[0] == "help") {
      for (const auto& command : kCommands) {
        if (args[1] == command.name) return command.run({"--help"}, out, err);
      }
      err << "smctune help: unknown command '" << args[1]
          << "'; valid commands are: simulate, validate, tune, report, seed-study, check-plant, list\n";
      return kExitUsage;
    }
    if (args.empty() || args[0] == "help" || args[0] == "--help" || args[0] == "-h") {
      (args.empty() ? err : out) << kUsage;
      return args.empty() ? kExitUsage : kExitOk;
    }
    if (args[0] == "--version") {
      out << SmctuneVersion() << "\n";
      return kExitOk;
    }
    const std::vector<std::string> rest(args.begin() + 1, args.end());
    for (const auto& command : kCommands) {
      if (args[0] == command.name) return command.run(rest, out, err);
    }
    err << "smctune: unknown command '" << args[0]
        << "'; valid commands are: simulate, validate, tune, report, seed-study, check-plant, list, help\n";
    return kExitUsage;
  } catch (const ConfigError& e) {
    err << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    err << "smctune: error: " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace smctune
