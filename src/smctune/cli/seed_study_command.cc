// `smctune seed-study [CONFIG]...`: how much a tuning's answer depends on its search seed.
//
// Runs the tuning of each config at seeds 1..N (adversarial check and Pareto sweep off: they do
// not change the tuned gains; the accuracy guard checks every cost) and once at a multiple of its global budget,
// and writes DIR/seed_study.json: per tuned set the robust cost at each seed, the spread
// (max/min - 1), the best value known and how far each seed ends above it. `smctune report DIR`
// shows it when it was run on the config of DIR/gains.json.

#include <atomic>
#include <csignal>
#include <ostream>

#include "smctune/cli/stop_signals.h"
#include "smctune/cli/command_line.h"
#include "smctune/cli/progress.h"
#include "smctune/config/tune_config.h"
#include "smctune/core/atomic_file.h"
#include "smctune/core/config_error.h"
#include "smctune/core/param_spec.h"
#include "smctune/optim/local_refine.h"
#include "smctune/report/json_io.h"
#include "smctune/report/markdown.h"
#include "smctune/tuning/seed_study.h"

namespace smctune {
namespace {



void PrintStudy(const SeedStudyResult& r, std::ostream& out) {
  out << "\n## " << r.plant << ": seeds";
  for (unsigned s : r.seeds) out << " " << s;
  out << ", " << SeedStudyBudgets(r) << "\n\n" << SeedStudyTable(r);
}

}  // namespace

int SeedStudyCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  po::options_description options(
      "smctune seed-study [CONFIG]... [--seeds N] [--reference-budget F] [--set KEY=VALUE]...\n"
      "                   [--out DIR] [--quiet]\n\n"
      "Tunes each config at seeds 1..N and once with F x its global budget, and writes\n"
      "DIR/seed_study.json: each tuned set's robust cost per seed, the spread (max/min - 1), the\n"
      "best value known and how far each seed ends above it. The adversarial check and the\n"
      "Pareto sweep are off (they do not change the tuned gains); the accuracy guard checks every\n"
      "cost and a flagged one is marked (!). Without CONFIG:\n"
      "configs/robot_2dof.tune.ini and configs/hydraulic_axis.tune.ini into results/<plant>/,\n"
      "where `smctune report` shows the study beside the tuning of the same config. Ctrl-C stops\n"
      "and writes nothing (exit 130).\n\noptions");
  options.add_options()("help,h", "show this help")(
      "config", po::value<std::vector<std::string>>(), "tune config files")(
      "seeds", po::value<int>()->default_value(5), "seeds 1..N (>= 2)")(
      "reference-budget", po::value<double>()->default_value(10),
      "the reference run's global budget / the config's (>= 1; 0: none)")(
      "set", po::value<std::vector<std::string>>()->composing(), "override a key of every config")(
      "out", po::value<std::string>(), "output folder (default results/<plant>)")(
      "quiet,q", "print nothing but errors");
  po::positional_options_description positional;
  positional.add("config", -1);
  const CommandLine cl = ParseCommand("seed-study", args, options, positional);
  if (ShowHelp(cl, options, out)) return kExitOk;
  SeedStudyOptions study;
  study.seeds = cl.vm["seeds"].as<int>();
  study.reference_factor = cl.vm["reference-budget"].as<double>();
  {
    Violations v;
    if (study.seeds < 2 || study.seeds > 1000) {
      v.Add("--seeds", static_cast<double>(study.seeds), "a whole number in [2, 1000]");
    }
    if (!(study.reference_factor == 0 || (study.reference_factor >= 1 && study.reference_factor <= 1000))) {
      v.Add("--reference-budget", study.reference_factor, "0 (none) or a factor in [1, 1000]");
    }
    v.ThrowIfAny();
  }
  const std::vector<std::string> configs =
      cl.vm.count("config") ? cl.vm["config"].as<std::vector<std::string>>()
                            : std::vector<std::string>{"configs/robot_2dof.tune.ini",
                                                       "configs/hydraulic_axis.tune.ini"};
  std::vector<TuneConfig> loaded;
  std::vector<std::string> dirs;
  for (const auto& path : configs) loaded.push_back(LoadTuneConfig(path, cl.Sets()));
  for (const auto& config : loaded) {
    const std::string dir = OutputFolder(config, cl.Has("out") ? cl.vm["out"].as<std::string>() : "",
                                         loaded.size() > 1);
    for (const auto& earlier : dirs) {
      if (earlier == dir) {
        throw ConfigError("the configs violate: two would write " + dir + "/seed_study.json (the "
                          "same plant); study them in separate runs with different --out folders");
      }
    }
    dirs.push_back(dir);
  }
  if (cl.Has("out")) CheckOutputFolder(cl.vm["out"].as<std::string>(), "--out");
  for (const auto& dir : dirs) CheckOutputFolder(dir, "the output folder");
  std::vector<FolderLock> locks;
  for (const auto& dir : dirs) locks.push_back(LockOutputFolder(dir, cl.Has("out") ? "--out" : "the output folder"));

  const bool quiet = cl.Has("quiet");
  SetOptimiserLogging(false);
  StopSignals signals;  // SIGINT, SIGTERM, SIGHUP: stop after the current simulations
  std::atomic<bool>& g_stop = StopRequested();
  int code = kExitOk;
  for (std::size_t i = 0; i < loaded.size(); ++i) {
    Progress progress(err, loaded[i].problem.plant->name, quiet);
    const SeedStudyResult result =
        RunSeedStudy(loaded[i].problem, loaded[i].options, study, &progress, &g_stop);
    if (result.interrupted) {
      code = kExitInterrupted;
      break;
    }
    WriteFileAtomically(dirs[i] + "/seed_study.json",
                        SeedStudyJson(result, loaded[i].source,
                                      StoredInFolder(loaded[i].effective, dirs[i])));
    if (!quiet) {
      PrintStudy(result, out);
      out << "wrote " << dirs[i] << "/seed_study.json\n";
    }
  }
  return code;
}

}  // namespace smctune
