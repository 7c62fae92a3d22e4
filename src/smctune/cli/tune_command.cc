// `smctune tune [CONFIG]...`: robust NLopt -> Ceres tuning of every controller of each config,
// DIR/gains.json, the comparison table, then `smctune report DIR`. Ctrl-C stops cleanly; every
// run keeps DIR/journal.jsonl, from which `smctune tune --resume DIR` continues.

#include <algorithm>
#include <atomic>
#include <csignal>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <ostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "smctune/cli/command_line.h"
#include "smctune/core/config_error.h"
#include "smctune/cli/progress.h"
#include "smctune/cli/stop_signals.h"
#include "smctune/config/gain_set_run.h"
#include "smctune/config/tune_config.h"
#include "smctune/core/ini_file.h"
#include "smctune/core/atomic_file.h"
#include "smctune/optim/local_refine.h"
#include "smctune/report/journal_file.h"
#include "smctune/report/json_io.h"
#include "smctune/tuning/search_space.h"

namespace smctune {
namespace {

// Set by SIGINT, SIGTERM and SIGHUP (stop_signals.h) while a tune runs.
std::atomic<bool>& g_stop_requested = StopRequested();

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
      // With several starts: all of their evaluations, and the kept start's iterations and costs.
      const std::size_t starts = g.local_starts.size();
      const std::string evaluations = std::to_string(g.local.evaluations) + " evaluations, ";
      out << "; local ";
      if (starts > 1) out << starts << " starts, " << evaluations << "the kept one ";
      out << g.local.iterations << " iterations, " << (starts > 1 ? "" : evaluations)
          << FormatSignificant(g.local.start_cost, 6) << " -> "
          << FormatSignificant(g.local.final_cost, 6)
          << (g.local.accepted ? " (accepted)" : " (rejected: no improvement)");
    }
    if (g.polish.run) {
      out << "; polish " << g.polish.algorithm << " " << g.polish.evaluations << " evaluations, "
          << FormatSignificant(g.polish.start_cost, 6) << " -> "
          << FormatSignificant(g.polish.final_cost, 6)
          << (g.polish.accepted ? " (accepted)" : " (rejected: no improvement)");
    }
    out << "; " << FormatSignificant(g.wall_time_s, 3) << " s\n";
  }
  // The budgets and work limits this run had, defaults included (the effective config).
  out << "budgets:";
  const char* sep = " ";
  for (const char* key : {"global.max_evaluations", "tune.searches", "tune.budget_growth",
                          "global.restarts", "local.starts",
                          "local.max_iterations", "local.polish_evaluations",
                          "adversarial.max_evaluations", "adversarial.max_rounds", "pareto.factors",
                          "pareto.max_iterations", "tune.work_limit_factor",
                          "tune.retry_other_method", "simulation.max_num_steps"}) {
    for (const auto& e : report.effective_config) {
      if (e.key != key) continue;
      out << sep << e.key << " = " << e.value;
      sep = ", ";
    }
  }
  out << "\n";
  const auto& t = report.phase_wall_time;
  out << "wall time " << FormatSignificant(report.wall_time_s, 3) << " s: tuning "
      << FormatSignificant(t.tuning_s, 3) << " s, adversarial " << FormatSignificant(t.adversarial_s, 3)
      << " s, accuracy guard " << FormatSignificant(t.accuracy_s, 3) << " s, Pareto sweep "
      << FormatSignificant(t.pareto_s, 3) << " s\n";
}

// Tunes one config with its journal, writes DIR/gains.json and prints the comparison table.
// Returns 0, or 130 if interrupted (best-so-far written, marked "interrupted").
// `shared`: the lock of err when several configs are tuned at once (Progress).
int TuneOne(const TuneConfig& config, const std::string& dir, JournalFile& journal, bool quiet,
            std::ostream& out, std::ostream& err, std::mutex* shared) {
  Progress progress(err, config.problem.plant->name, quiet, shared);
  TuningResult result =
      Tune(config.problem, config.options, &progress, &g_stop_requested, &journal);
  result.config_source = config.source;
  result.effective_config = StoredInFolder(config.effective, dir);
  WriteFileAtomically(dir + "/gains.json", TuningResultJson(result));
  if (!result.interrupted) journal.MarkFinished();
  if (!quiet) PrintTable(result, out);
  if (journal.found_costs() + journal.found_local_starts() > 0) {
    out << "resumed from " << dir << "/journal.jsonl: " << journal.found_costs()
        << " evaluations and " << journal.found_local_starts()
        << " local starts taken from it instead of simulated again\n";
  }
  out << "wrote " << dir << "/gains.json\n";
  return result.interrupted ? kExitInterrupted : kExitOk;
}

// One config's tuning as TuneAll ran it: TuneOne's exit code and table, or its exception.
struct TuneOutcome {
  bool started = false;
  int code = kExitOk;
  std::string out;
  std::exception_ptr error;
};

// Tunes the configs, as many at once as the largest tune.threads (each on a thread of its own,
// their members on the one pool of core/parallel.h): then one plant's serial stretches (the
// searches' own work, the last member of an evaluation) leave no core idle while another plant
// has members to simulate. Every tuning is deterministic and writes only its own folder, so the
// results are those of one config after the other (NLopt's random numbers are per thread:
// tests/cli/concurrent_tune_test.cc), unless a config sets global.max_time_s, whose cut
// depends on the machine's load anyway. A config that throws stops the others as Ctrl-C does
// (resumable); no config starts after a stop.
std::vector<TuneOutcome> TuneAll(const std::vector<TuneConfig>& loaded,
                                 const std::vector<std::string>& dirs,
                                 const std::vector<std::unique_ptr<JournalFile>>& journals,
                                 bool quiet, std::ostream& err) {
  std::size_t at_once = 1;
  for (const auto& config : loaded) {
    at_once = std::max(at_once, static_cast<std::size_t>(std::max(config.options.threads, 1)));
  }
  at_once = std::min(at_once, loaded.size());
  std::vector<TuneOutcome> outcomes(loaded.size());
  std::mutex err_lock;
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t i = next++; i < loaded.size(); i = next++) {
      if (g_stop_requested) return;
      TuneOutcome& o = outcomes[i];
      o.started = true;
      std::ostringstream table;
      try {
        o.code = TuneOne(loaded[i], dirs[i], *journals[i], quiet, table, err,
                         at_once > 1 ? &err_lock : nullptr);
      } catch (...) {
        o.error = std::current_exception();
        g_stop_requested = true;
      }
      o.out = table.str();
    }
  };
  std::vector<std::thread> threads;
  for (std::size_t k = 1; k < at_once; ++k) threads.emplace_back(work);
  work();
  for (auto& t : threads) t.join();
  return outcomes;
}

// What `--resume DIR` continues: the config stored in DIR/journal.jsonl, with tune.threads from
// --set if given (the result does not depend on it; CheckResumeOverrides refused the rest).
void CheckResumeOverrides(const std::vector<std::string>& sets) {
  for (const auto& set : sets) {
    if (set.rfind("tune.threads=", 0) != 0) {
      throw ConfigError("--set " + set + " violates: --resume continues the config stored in "
                        "DIR/journal.jsonl; only tune.threads may change");
    }
  }
}

// The inputs of a tuning of `config` besides its effective config (journal_file.h), as now.
JournalInputs InputsOf(const TuneConfig& config) {
  std::string shown;  // plant.file as the effective config states it
  for (const auto& e : config.effective) {
    if (e.key == "plant.file") shown = e.value;
  }
  return CurrentJournalInputs(config.problem.plant->file, shown);
}

// A fresh run into `dir` replaces a finished run's journal (its result is in gains.json); an
// unfinished one holds progress only --resume uses: refused, or with --force kept as
// journal.jsonl.1. Checks only, before the first simulation; true if the journal is to be kept
// (the caller renames it when the run begins).
bool CheckOldJournal(const std::string& dir, bool force) {
  const std::string path = dir + "/journal.jsonl";
  if (std::error_code ec; std::filesystem::exists(path, ec) &&
                          !std::filesystem::is_regular_file(path, ec)) {
    throw ConfigError("the output folder " + dir + " violates: " + path +
                      " is not a file (a tune writes its journal there; remove or rename it)");
  }
  if (!std::filesystem::exists(path) || JournalFile::IsFinished(path)) return false;
  if (force) return true;
  throw ConfigError("the output folder " + dir + " violates: it holds the journal of a run that " +
                    "did not finish (" + path + "); continue it with `smctune tune --resume " +
                    dir + "`, or start afresh with --force (the old journal is kept as " + path +
                    ".1)");
}

TuneConfig ResumedConfig(const JournalHeader& header, const std::string& path,
                         const std::vector<std::string>& sets) {
  std::vector<ConfigEntry> entries = header.effective_config;
  for (const auto& set : sets) {
    const std::string key = set.substr(0, set.find('='));
    for (auto& e : entries) {
      if (e.key == key) e.value = set.substr(set.find('=') + 1);
    }
  }
  TuningResult stored;
  stored.effective_config = entries;
  TuneConfig config = LoadStoredTuneConfig(stored, path);
  config.source = header.config_source;
  return config;
}

}  // namespace


int TuneCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  po::options_description options(
      "smctune tune [CONFIG]... [--set KEY=VALUE]... [--out DIR] [--quiet] [--verbose]\n"
      "smctune tune --resume DIR... [--set tune.threads=N]\n\n"
      "Tunes the config's laws (tune.controllers) robustly (NLopt global search, then Ceres\n"
      "refinement) and writes DIR/gains.json. CONFIG is a path or the name of a shipped config (robot_2dof:\n"
      "./configs/robot_2dof.tune.ini, else the installed one). Without CONFIG: robot_2dof and\n"
      "hydraulic_axis into results/<plant>/ of the working folder.\n"
      "Every evaluation goes to DIR/journal.jsonl as it is made. Ctrl-C, SIGTERM or SIGHUP\n"
      "stops cleanly: the best gains so far are written, marked interrupted, and the report of\n"
      "what finished (exit 130; a second signal ends the report). --resume DIR continues an\n"
      "interrupted (or killed) run\n"
      "from its journal and ends with the gains.json an uninterrupted run writes.\n\noptions");
  options.add_options()("help,h", "show this help")(
      "config", po::value<std::vector<std::string>>(), "tune config files")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override a key of every config, e.g. --set global.max_evaluations=50")(
      "budget", po::value<long>(),
      "N: N global evaluations per search, every other simulation budget of the config (local "
      "iterations, polish, Pareto sweep, adversarial check) scaled by the same factor")(
      "out", po::value<std::string>(),
      "output folder (one config) or parent of <plant>/ folders (several); default results/ "
      "(results/<plant>/<tune.folder> where a config sets tune.folder)")(
      "resume", po::value<std::vector<std::string>>()->composing(),
      "continue the interrupted run in DIR from DIR/journal.jsonl (its stored config; "
      "--set tune.threads=N only); ends as an uninterrupted run would")(
      "start-from", po::value<std::vector<std::string>>()->composing(),
      "FILE[:SET]: warm start from a gains.json: each controller's search starts at FILE's "
      "tuned set of it (or at SET only); written as start.<controller> keys")(
      "quiet,q", "no progress and no table")(
      "verbose", "also Ceres' own log (glog) on stderr; silent by default")(
      "no-report", "skip `smctune report DIR` after each plant")(
      "force", "start afresh into a folder that holds an unfinished run's journal (kept as "
               "journal.jsonl.1); without it such a folder is refused");
  po::positional_options_description positional;
  positional.add("config", -1);
  const CommandLine cl = ParseCommand("tune", args, options, positional);
  const bool no_report = cl.vm.count("no-report") > 0;
  if (ShowHelp(cl, options, out)) return kExitOk;
  auto sets = cl.Sets();
  // --start-from: start.<controller> keys before the --set ones (an explicit --set wins).
  if (cl.vm.count("start-from")) {
    if (cl.vm.count("resume")) {
      throw ConfigError("--start-from violates: --resume continues the stored config (its start "
                        "included)");
    }
    std::vector<std::string> starts;
    for (const auto& spec : cl.vm["start-from"].as<std::vector<std::string>>()) {
      const auto [file, set_name] = SplitGainSetSpec(spec);
      const TuningResult from =
          ParseTuningResult(ReadInputFile(file, "--start-from", std::size_t{256} << 20), file);
      for (auto& key : StartKeys(from, set_name, file)) starts.push_back(std::move(key));
    }
    sets.insert(sets.begin(), starts.begin(), starts.end());
  }
  const bool resume = cl.vm.count("resume") > 0;
  if (resume && cl.vm.count("budget")) {
    throw ConfigError("--budget violates: --resume continues the stored config (its budgets "
                      "included)");
  }
  // What runs, into which folder: each CONFIG (fresh runs), or each DIR of --resume.
  std::vector<TuneConfig> loaded;
  std::vector<std::string> dirs;
  std::vector<std::string> configs;
  std::vector<std::unique_ptr<JournalFile>> journals;
  std::vector<FolderLock> locks;
  if (resume) {
    if (cl.vm.count("config") || cl.vm.count("out")) {
      throw ConfigError("--resume violates: it continues the config and folder stored in "
                        "DIR/journal.jsonl; give no CONFIG and no --out");
    }
    if (cl.vm.count("force")) {
      throw ConfigError("--force violates: it starts a run afresh over an unfinished "
                        "journal; --resume continues that journal instead (give one of them)");
    }
    CheckResumeOverrides(sets);
    for (const auto& dir : cl.vm["resume"].as<std::vector<std::string>>()) {
      const std::string path = dir + "/journal.jsonl";
      if (!std::filesystem::exists(path)) {
        throw ConfigError("--resume = " + dir + " violates: " + path + " does not exist (resume "
                          "needs the journal a `smctune tune` run writes into its folder)");
      }
      for (const auto& earlier : dirs) {
        if (earlier == dir) throw ConfigError("--resume = " + dir + " violates: given twice");
      }
      // The folder is locked before its journal is opened (Open truncates a partial last line).
      locks.push_back(LockOutputFolder(dir, "--resume"));
      journals.push_back(JournalFile::Open(path));
      loaded.push_back(ResumedConfig(journals.back()->header(), path, sets));
      // Every cost in the journal came from its inputs: a journal of other ones is refused.
      const auto changed = ChangedInputs(journals.back()->header().inputs, InputsOf(loaded.back()));
      if (!changed.empty()) {
        std::string what = "--resume = " + dir + " violates: the journal " + path +
                           " was written from other inputs than the run would use (";
        for (std::size_t k = 0; k < changed.size(); ++k) what += (k ? "; " : "") + changed[k];
        throw ConfigError(what + "); start afresh with `smctune tune CONFIG --out " + dir +
                          " --force`");
      }
      dirs.push_back(dir);
      configs.push_back(path);
    }
  } else {
    configs = cl.vm.count("config") ? cl.vm["config"].as<std::vector<std::string>>()
                                    : std::vector<std::string>{"robot_2dof", "hydraulic_axis"};
    // Load and validate every config before the first simulation.
    for (const auto& path : configs) {
      loaded.push_back(LoadTuneConfig(path, sets));
      if (cl.vm.count("budget")) {
        std::vector<std::string> scaled = sets;
        for (auto& o : BudgetOverrides(loaded.back(), cl.vm["budget"].as<long>(), sets)) {
          scaled.push_back(std::move(o));
        }
        loaded.back() = LoadTuneConfig(path, scaled);
      }
    }
    // (A name is a shipped config: messages name the file it found.)
    for (std::size_t i = 0; i < loaded.size(); ++i) configs[i] = loaded[i].source;
    for (std::size_t i = 0; i < loaded.size(); ++i) {
      for (const auto& line : ClampedStartWarnings(loaded[i].problem)) {
        err << "smctune tune: warning: " << configs[i] << ": " << line << "\n";
      }
    }
    for (const auto& config : loaded) {
      dirs.push_back(OutputFolder(config, cl.vm.count("out") ? cl.vm["out"].as<std::string>() : "",
                                  loaded.size() > 1));
    }
    // Every output folder is checked before the first simulation (not after minutes of tuning).
    if (cl.vm.count("out")) CheckOutputFolder(cl.vm["out"].as<std::string>(), "--out");
    for (const auto& dir : dirs) CheckOutputFolder(dir, "the output folder");
    for (std::size_t i = 0; i < loaded.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        if (dirs[i] == dirs[j]) {
          throw ConfigError(configs[j] + " and " + configs[i] + " violate: both would write " +
                            dirs[i] + " (the same plant); tune them in separate runs "
                            "with different --out folders");
        }
      }
    }
    // Every output folder locked before the first simulation, held until the last report.
    for (const auto& dir : dirs) {
      locks.push_back(LockOutputFolder(dir, cl.vm.count("out") ? "--out" : "the output folder"));
    }
    const bool force = cl.vm.count("force") > 0;
    std::vector<bool> keep_old_journal;
    for (const auto& dir : dirs) keep_old_journal.push_back(CheckOldJournal(dir, force));
    std::vector<JournalInputs> inputs;
    for (const auto& config : loaded) inputs.push_back(InputsOf(config));
    for (std::size_t i = 0; i < loaded.size(); ++i) {
      const std::string journal = dirs[i] + "/journal.jsonl";
      if (keep_old_journal[i]) std::filesystem::rename(journal, journal + ".1");
      journals.push_back(JournalFile::Create(
          journal,
          {SmctuneVersion(), loaded[i].source, StoredInFolder(loaded[i].effective, dirs[i]),
           inputs[i]}));
    }
  }
  const bool quiet = cl.vm.count("quiet") > 0;
  SetOptimiserLogging(cl.vm.count("verbose") > 0);
  const StopSignals signals;  // SIGINT, SIGTERM, SIGHUP: stop after the current simulations
  const std::vector<TuneOutcome> outcomes = TuneAll(loaded, dirs, journals, quiet, err);
  // What every config did, in config order: its table and report (the report of what finished
  // where it was stopped), a line for each config a stop kept from starting, then the first
  // config's exception, if any.
  int code = kExitOk;
  bool report_failed = false;  // no report after one that failed
  std::exception_ptr error;
  for (std::size_t i = 0; i < loaded.size(); ++i) {
    const std::string& dir = dirs[i];
    if (outcomes[i].error) {
      if (!error) error = outcomes[i].error;
      continue;
    }
    if (!outcomes[i].started) {
      code = kExitInterrupted;
      err << "smctune tune: stopped before " << configs[i] << " began (resume with `smctune "
          << "tune --resume " << dir << "`)\n";
      continue;
    }
    out << outcomes[i].out;
    if (outcomes[i].code == kExitInterrupted) {
      // The report of what finished; a second Ctrl-C ends it at once (the handler restored the
      // default actions on the first; its files are atomic).
      code = kExitInterrupted;
      if (!no_report) {
        err << "smctune tune: interrupted; writing the report of what finished (resume with "
               "`smctune tune --resume " << dir << "`)\n";
        ReportDirectory(dir, quiet, out, err);
      }
      continue;
    }
    if (no_report || report_failed) continue;
    const int report = ReportDirectory(dir, quiet, out, err);
    if (report != kExitOk) {
      code = report;
      report_failed = true;
    }
  }
  if (error) std::rethrow_exception(error);
  return code;
}

}  // namespace smctune
