// `smctune tune [CONFIG]...`: robust NLopt -> Ceres tuning of every controller of each config,
// DIR/gains.json, the comparison table, then `smctune report DIR`. Ctrl-C stops cleanly.

#include <algorithm>
#include <atomic>
#include <csignal>
#include <ostream>

#include "smctune/cli/command_line.h"
#include "smctune/core/config_error.h"
#include "smctune/cli/progress.h"
#include "smctune/config/tune_config.h"
#include "smctune/core/atomic_file.h"
#include "smctune/optim/local_refine.h"
#include "smctune/report/json_io.h"

namespace smctune {
namespace {

std::atomic<bool> g_stop_requested{false};
extern "C" void OnSigint(int) { g_stop_requested = true; }

void PrintTable(const TuningResult& report, std::ostream& out) {
  out << "\n## " << report.plant << (report.interrupted ? " (interrupted)" : "") << "\n\n";
  // The score's meaning follows tune.normalisation.
  bool normalised = true;
  for (const auto& e : report.effective_config) {
    if (e.key == "tune.normalisation") normalised = e.value != "none";
  }
  out << "| gain set | robust objective | per-member score J_s ("
      << (normalised ? "relative to the published INTSMC" : "error measure in SI")
      << ") | effort limits broken (any member) | feasible members |";
  for (std::size_t j = 0; j < report.input_names.size(); ++j) {
    out << " max |" << report.input_names[j] << "| over members (" << report.input_units[j] << ") |";
  }
  out << "\n|---|---|---|---|---|";
  for (std::size_t j = 0; j < report.input_names.size(); ++j) out << "---|";
  out << "\n";
  for (const auto& g : report.gain_sets) {
    out << "| " << g.name << " | " << FormatSignificant(g.evaluation.cost, 5) << " | ";
    for (std::size_t s = 0; s < g.evaluation.scenario_score.size(); ++s) {
      out << (s ? ", " : "") << FormatSignificant(g.evaluation.scenario_score[s], 3);
    }
    const std::vector<bool> feasible = FeasibleMembers(g.evaluation);
    out << " | " << g.evaluation.breaks.size() << " | "
        << std::count(feasible.begin(), feasible.end(), true) << "/" << feasible.size() << " |";
    for (std::size_t j = 0; j < report.input_names.size(); ++j) {
      double peak = 0;
      for (const auto& member : g.evaluation.effort) {
        if (j < member.size()) peak = std::max(peak, member[j].max_abs);
      }
      out << " " << FormatSignificant(peak, 4) << " |";
    }
    out << "\n";
  }
  out << "\nscenario members:";
  for (std::size_t s = 0; s < report.members.size(); ++s) {
    out << (s ? "; " : " ") << "[" << s << "] " << report.members[s].label;
  }
  out << "\n";
  for (const auto& round : report.adversarial) {
    out << "adversarial round " << round.round << ":";
    for (const auto& f : round.findings) {
      out << " " << f.gain_set << "/" << f.scenario << " "
          << (f.failure.empty() ? FormatSignificant(f.score, 4) : std::string("failed")) << " vs "
          << FormatSignificant(f.tuning_worst, 4) << (f.flagged ? " (flagged)" : "") << ";";
    }
    if (!round.added_members.empty()) {
      out << " added " << round.added_members.size() << " member(s), re-tuned";
    }
    out << "\n";
  }
  for (const auto& g : report.gain_sets) {
    if (!g.tuned) continue;
    out << g.name << ": global " << g.global.evaluations << " evaluations -> "
        << FormatSignificant(g.global.cost, 6) << " (" << g.global.status << ")";
    if (g.local_run) {
      out << "; local " << g.local.iterations << " iterations, " << g.local.evaluations
          << " evaluations, " << FormatSignificant(g.local.start_cost, 6) << " -> "
          << FormatSignificant(g.local.final_cost, 6)
          << (g.local.accepted ? " (accepted)" : " (rejected: no improvement)");
    }
    out << "; " << FormatSignificant(g.wall_time_s, 3) << " s\n";
  }
}

// Tunes one config, writes DIR/gains.json and prints the comparison table. Returns 0, or 130 if
// interrupted (best-so-far written, marked "interrupted").
int TuneOne(const TuneConfig& config, const std::string& dir, bool quiet, std::ostream& out,
            std::ostream& err) {
  Progress progress(err, config.problem.plant->name, quiet);
  TuningResult result = Tune(config.problem, config.options, &progress, &g_stop_requested);
  result.config_source = config.source;
  result.effective_config = config.effective;
  WriteFileAtomically(dir + "/gains.json", TuningResultJson(result));
  if (!quiet) PrintTable(result, out);
  out << "wrote " << dir << "/gains.json\n";
  return result.interrupted ? kExitInterrupted : kExitOk;
}

}  // namespace


int TuneCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  po::options_description options(
      "smctune tune [CONFIG]... [--set KEY=VALUE]... [--out DIR] [--quiet] [--verbose]\n\n"
      "Tunes INTSMC and NTSMC robustly (NLopt global search, then Ceres refinement) and writes\n"
      "DIR/gains.json. Without CONFIG: configs/robot_2dof.tune.ini and\n"
      "configs/hydraulic_axis.tune.ini into results/<plant>/ (run from the repository root).\n"
      "Ctrl-C stops cleanly: the best gains so far are written, marked interrupted (exit 130).\n\noptions");
  options.add_options()("help,h", "show this help")(
      "config", po::value<std::vector<std::string>>(), "tune config files")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override a key of every config, e.g. --set global.max_evaluations=50")(
      "out", po::value<std::string>(),
      "output folder (one config) or parent of <plant>/ folders (several); default results/")(
      "quiet,q", "no progress and no table")(
      "verbose", "also Ceres' own log (glog) on stderr; silent by default")(
      "no-report", "skip `smctune report DIR` after each plant");
  po::positional_options_description positional;
  positional.add("config", -1);
  const CommandLine cl = ParseCommand("tune", args, options, positional);
  const bool no_report = cl.vm.count("no-report") > 0;
  if (ShowHelp(cl, options, out)) return kExitOk;
  std::vector<std::string> configs = cl.vm.count("config")
                                         ? cl.vm["config"].as<std::vector<std::string>>()
                                         : std::vector<std::string>{"configs/robot_2dof.tune.ini",
                                                                    "configs/hydraulic_axis.tune.ini"};
  const auto sets = cl.Sets();
  // Load and validate every config before the first simulation.
  std::vector<TuneConfig> loaded;
  for (const auto& path : configs) loaded.push_back(LoadTuneConfig(path, sets));
  const auto folder = [&](const TuneConfig& config) {
    std::string dir = "results/" + config.problem.plant->name;
    if (cl.vm.count("out")) {
      dir = cl.vm["out"].as<std::string>();
      if (loaded.size() > 1) dir += "/" + config.problem.plant->name;
    }
    return dir;
  };
  // Every output folder is checked before the first simulation (not after minutes of tuning).
  if (cl.vm.count("out")) CheckOutputFolder(cl.vm["out"].as<std::string>(), "--out");
  for (const auto& config : loaded) CheckOutputFolder(folder(config), "the output folder");
  for (std::size_t i = 0; i < loaded.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (folder(loaded[i]) == folder(loaded[j])) {
        throw ConfigError(configs[j] + " and " + configs[i] + " violate: both would write " +
                          folder(loaded[i]) + " (the same plant); tune them in separate runs "
                          "with different --out folders");
      }
    }
  }
  // Every output folder locked before the first simulation, held until the last report.
  std::vector<FolderLock> locks;
  for (const auto& config : loaded) {
    locks.push_back(LockOutputFolder(folder(config), cl.vm.count("out") ? "--out" : "the output folder"));
  }
  const bool quiet = cl.vm.count("quiet") > 0;
  SetOptimiserLogging(cl.vm.count("verbose") > 0);
  g_stop_requested = false;
  auto previous = std::signal(SIGINT, OnSigint);
  int code = kExitOk;
  for (const auto& config : loaded) {
    const std::string dir = folder(config);
    code = TuneOne(config, dir, quiet, out, err);
    if (code != kExitOk) break;
    if (no_report) continue;  // the next config still runs
    code = ReportDirectory(dir, quiet, out, err);
    if (code != kExitOk) break;
  }
  std::signal(SIGINT, previous);
  return code;
}

}  // namespace smctune
