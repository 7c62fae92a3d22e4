// Nothing half-written, ever: `simulate`, `tune` and `report` killed with SIGKILL at random
// moments leave only complete, valid files (atomic writes); the next run into the same folder
// succeeds and removes the temporaries the killed one left; and two runs into one folder are
// refused (the folder lock) rather than interleaved.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "smctune/core/atomic_file.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using ::testing::HasSubstr;

pid_t Spawn(const std::vector<std::string>& args, const std::string& log = "/dev/null",
            double write_pause_s = 0) {
  return test::SpawnSmctune(args, log, write_pause_s);
}
int Wait(pid_t pid) { return test::WaitExit(pid); }

std::string ReadAll(const fs::path& path) { return test::ReadFile(path.string()); }

// Why the file is not a complete file of its kind ("" if it is).
std::string Incomplete(const fs::path& path) {
  const std::string text = ReadAll(path);
  const std::string ext = path.extension().string();
  if (text.empty()) return "empty";
  if (path.filename() == "journal.jsonl.1") {
    // An unfinished run's journal, kept by --force as it was: a kill in a write may have left a
    // partial last line (which --resume drops); every line before it is JSON.
    std::istringstream in(text.substr(0, text.rfind('\n') + 1));
    std::string line;
    for (int row = 1; std::getline(in, line); ++row) {
      if (!nlohmann::json::accept(line)) return "line " + std::to_string(row) + " is not JSON";
    }
    return "";
  }
  if (ext == ".json") {
    return nlohmann::json::accept(text) ? "" : "not valid JSON";
  }
  if (ext == ".png") {
    static const std::string kSignature = "\x89PNG\r\n\x1a\n";
    static const std::string kEnd("\0\0\0\0IEND\xae\x42\x60\x82", 12);
    const bool ok = text.compare(0, kSignature.size(), kSignature) == 0 && text.size() >= 20 &&
                    text.compare(text.size() - kEnd.size(), kEnd.size(), kEnd) == 0;
    return ok ? "" : "PNG without its signature or IEND chunk";
  }
  if (text.back() != '\n') return "does not end with a newline";
  if (ext == ".csv") {  // every row as many fields as the header
    std::istringstream in(text);
    std::string line;
    std::getline(in, line);
    const auto fields = std::count(line.begin(), line.end(), ',');
    for (int row = 2; std::getline(in, line); ++row) {
      if (std::count(line.begin(), line.end(), ',') != fields) {
        return "row " + std::to_string(row) + " has another number of fields than the header";
      }
    }
    return "";
  }
  if (ext == ".md" || ext == ".gp") return "";
  if (ext == ".html") {
    return text.size() >= 8 && text.compare(text.size() - 8, 8, "</html>\n") == 0
               ? ""
               : "HTML without its closing tag";
  }
  if (ext == ".svg") {
    return text.rfind("</svg>") != std::string::npos ? "" : "SVG without its closing tag";
  }
  if (ext == ".jsonl") {  // the tune journal: every line a JSON document
    std::istringstream in(text);
    std::string line;
    for (int row = 1; std::getline(in, line); ++row) {
      if (!nlohmann::json::accept(line)) return "line " + std::to_string(row) + " is not JSON";
    }
    return "";
  }
  return "an unexpected file";
}

// Every file below `dir` complete; returns the number of temporaries (left by a killed run).
int ExpectOnlyCompleteFiles(const std::string& dir, const std::string& context) {
  int temporaries = 0;
  if (!fs::exists(dir)) return 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string name = e.path().filename().string();
    if (IsTemporaryFileName(name)) {
      ++temporaries;
      continue;
    }
    EXPECT_EQ(Incomplete(e.path()), "") << context << ": " << e.path();
  }
  return temporaries;
}

struct KillCase {
  std::string name;
  std::vector<std::string> args;  // without --out
  bool needs_gains = false;       // report: DIR/gains.json first
};
void PrintTo(const KillCase& c, std::ostream* os) { *os << c.name; }

// A tune of a few seconds (3 global evaluations of the INTSMC, no adversarial or accuracy check).
std::vector<std::string> SmallTune() {
  return {"tune", test::ConfigPath("robot_2dof.tune.ini"), "--quiet",
          "--set", "global.max_evaluations=3", "--set", "local.max_iterations=1",
          "--set", "tune.controllers=intsmc", "--set", "adversarial.mode=off",
          "--set", "tune.accuracy_check=false", "--set", "pareto.enabled=false",
          "--set", "tune.searches=3", "--set", "tune.budget_growth=1"};
}

// A gains.json of the small tune, made once.
const std::string& GainsJson() {
  static const std::string text = [] {
    const std::string dir = test::FreshOutputDir("kill/gains_source");
    auto args = SmallTune();
    args.insert(args.end(), {"--no-report", "--out", dir});
    EXPECT_EQ(Wait(Spawn(args)), 0);
    return ReadAll(dir + "/gains.json");
  }();
  return text;
}

class KilledRuns : public ::testing::TestWithParam<KillCase> {};

TEST_P(KilledRuns, LeaveOnlyCompleteFilesAndTheNextRunSucceeds) {
  const auto& c = GetParam();
  const std::string dir = test::FreshOutputDir("kill/" + c.name);
  auto args = c.args;
  if (c.needs_gains) {
    args.push_back(dir);
    fs::create_directories(dir);
    std::ofstream(dir + "/gains.json") << GainsJson();
  } else {
    args.insert(args.end(), {"--out", dir});
  }
  // One complete run gives the duration the kill moments are drawn from.
  constexpr double kPause = 0.05;
  const auto start = Clock::now();
  ASSERT_EQ(Wait(Spawn(args, "/dev/null", kPause)), 0);
  const double duration = std::chrono::duration<double>(Clock::now() - start).count();
  // Kill moments uniform over the run (fixed seed), into the folder the earlier runs left.
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> moment(0.0, duration);
  constexpr int kKills = 6;
  int killed_mid_run = 0, temporaries = 0;
  for (int k = 0; k < kKills; ++k) {
    const double at = moment(rng);
    const pid_t pid = Spawn(args, "/dev/null", kPause);
    std::this_thread::sleep_for(std::chrono::duration<double>(at));
    kill(pid, SIGKILL);
    killed_mid_run += Wait(pid) == 128 + SIGKILL ? 1 : 0;
    temporaries += ExpectOnlyCompleteFiles(dir, c.name + " killed at " + std::to_string(at) + " s");
  }
  EXPECT_GE(killed_mid_run, kKills / 2) << "most kills land before the run ends";
  // The next run into the same folder succeeds, leaves only complete files and no temporaries.
  const std::string log = dir + ".final.log";
  ASSERT_EQ(Wait(Spawn(args, log)), 0) << ReadAll(log);
  EXPECT_EQ(ExpectOnlyCompleteFiles(dir, c.name + " after the kills"), 0);
  RecordProperty("temporaries_left_by_kills", temporaries);
}

INSTANTIATE_TEST_SUITE_P(
    Cli, KilledRuns,
    ::testing::Values(
        KillCase{"simulate",
                 {"simulate", test::ConfigPath("hydraulic_axis_intsmc_tracking.ini"), "--quiet"}},
        KillCase{"tune", [] {  // the report's files: the report case
                   auto args = SmallTune();
                   // Each run starts afresh over the killed one's journal (kept as .1).
                   args.insert(args.end(), {"--no-report", "--force"});
                   return args;
                 }()},
        KillCase{"report", {"report", "--quiet"}, true}),
    [](const auto& param_info) { return param_info.param.name; });

// A run killed while gnuplot draws a figure takes gnuplot with it: the child would otherwise
// write its temporary after the next run had cleaned the folder (seen once under load). The
// fake gnuplot marks that it started, sleeps, then writes its output file; it must be killed
// before that.
TEST(KilledRuns, GnuplotDiesWithTheRunThatStartedIt) {
  const std::string dir = test::FreshOutputDir("kill/gnuplot");
  fs::create_directories(dir);
  std::ofstream(dir + "/gains.json") << GainsJson();
  const std::string marker = dir + ".started", script = dir + ".fake_gnuplot.sh";
  fs::remove(marker);  // an earlier run's
  std::ofstream(script) << "#!/bin/sh\n"
                           "[ \"$1\" = --version ] && exit 0\n"
                           "echo $$ > '" << marker << "'\n"
                           "sleep 2\n"
                           "out=$(printf '%s' \"$2\" | sed \"s/.*outfile='\\([^']*\\)'.*/\\1/\")\n"
                           "echo drawn > \"$out\"\n";
  fs::permissions(script, fs::perms::owner_all);
  ::setenv("SMCTUNE_GNUPLOT", script.c_str(), 1);
  const pid_t pid = Spawn({"report", "--quiet", dir});
  ::unsetenv("SMCTUNE_GNUPLOT");
  bool started = false;
  for (int i = 0; i < 1200 && !started; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    started = fs::exists(marker) && ReadAll(marker).find('\n') != std::string::npos;
  }
  kill(pid, SIGKILL);
  EXPECT_EQ(Wait(pid), 128 + SIGKILL);
  ASSERT_TRUE(started) << "the report never ran gnuplot";
  // Wait for the fake to end (killed, or after its sleep had it survived), not for a time.
  const std::string pid_line = ReadAll(marker);
  const std::string fake = "/proc/" + pid_line.substr(0, pid_line.find('\n'));
  const auto running = [&] {
    std::ifstream stat(fake + "/stat");
    std::string number, name, state;
    return stat >> number >> name >> state && state != "Z";  // a zombie has ended
  };
  for (int i = 0; i < 1000 && running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_FALSE(running()) << "the fake gnuplot outlived its sleep";
  EXPECT_EQ(ExpectOnlyCompleteFiles(dir, "after gnuplot's sleep"), 0);
}

// SIGINT (Ctrl-C), SIGTERM (kill, a batch system) and SIGHUP (a closed terminal) stop a tune
// alike: the best so far, the report of what finished, exit 130. Each is sent once the journal
// holds five evaluations (an event, not a time).
TEST(Signals, InterruptWritesTheBestSoFarAndTheReportOfWhatFinishedAndExits130) {
  for (const int signal : {SIGINT, SIGTERM, SIGHUP}) {
    SCOPED_TRACE(strsignal(signal));
    const std::string out = test::FreshOutputDir("tune_interrupt_" + std::to_string(signal));
    const int pid = test::SpawnSmctune({"tune", test::ConfigPath("robot_2dof.tune.ini"), "--out", out, "--quiet", "--set",
                                        "global.max_evaluations=100000", "--set",
                                        "global.max_time_s=120", "--set", "tune.controllers=intsmc"});
    const std::string journal = out + "/journal.jsonl";
    const auto costs = [&] {
      std::ifstream in(journal);
      int n = 0;
      for (std::string line; std::getline(in, line);) n += line.find("\"type\":\"cost\"") != std::string::npos;
      return n;
    };
    for (int i = 0; i < 3000 && costs() < 5; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ASSERT_GE(costs(), 5);
    kill(pid, signal);
    EXPECT_EQ(test::WaitExit(pid), 130);
    ASSERT_TRUE(fs::exists(out + "/gains.json"));
    // The report of what finished: the published set and the interrupted search's best point.
    EXPECT_THAT(test::ReadFile(out + "/report.md"), HasSubstr("tuned_intsmc"));
    const auto doc = nlohmann::json::parse(test::ReadFile(out + "/gains.json"));
    EXPECT_EQ(doc["status"], "interrupted");
    bool found = false;
    for (const auto& g : doc["gain_sets"]) {
      if (g["name"] == "tuned_intsmc") {
        found = true;
        EXPECT_EQ(g["global"]["algorithm_status"], "interrupted");
        // No worse than the start (the published gains, cost 0.5): the start point is re-decoded
        // from log coordinates, which moves the gains by an ulp and the cost by ~1e-10.
        EXPECT_LE(g["robust_objective"].get<double>(), 0.5 * (1 + 1e-6));
      }
    }
    EXPECT_TRUE(found);
  }
}

// A second signal ends the process at once: here during the report of what finished, which a
// first SIGINT started (the log's "interrupted; writing the report" line is the event). The
// best-so-far gains.json, written before, stays whole.
TEST(Signals, ASecondSignalEndsTheRunAtOnce) {
  const std::string out = test::FreshOutputDir("tune_second_signal");
  const std::string log = out + ".log";
  const int pid = test::SpawnSmctune({"tune", test::ConfigPath("robot_2dof.tune.ini"), "--out", out,
                                      "--set", "global.max_evaluations=100000", "--set",
                                      "global.max_time_s=120", "--set", "tune.controllers=intsmc"},
                                     log);
  const auto lines = [&](const std::string& file, const std::string& text) {
    std::ifstream in(file);
    int n = 0;
    for (std::string line; std::getline(in, line);) n += line.find(text) != std::string::npos;
    return n;
  };
  const std::string journal = out + "/journal.jsonl";
  for (int i = 0; i < 3000 && lines(journal, "\"type\":\"cost\"") < 5; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(pid, SIGINT);
  for (int i = 0; i < 30000 && lines(log, "writing the report of what finished") == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_EQ(lines(log, "writing the report of what finished"), 1) << ReadAll(log);
  kill(pid, SIGTERM);
  EXPECT_EQ(test::WaitExit(pid), 128 + SIGTERM) << ReadAll(log);
  EXPECT_EQ(nlohmann::json::parse(ReadAll(out + "/gains.json"))["status"], "interrupted");
  EXPECT_EQ(ExpectOnlyCompleteFiles(out, "after the second signal"), 0);
}

// Two runs into one folder: the second is refused with exit 2 while the first holds the lock;
// once the first is killed (the kernel drops its lock), a run into the folder succeeds.
TEST(FolderLock, ASecondRunIntoTheSameFolderIsRefusedUntilTheFirstEnds) {
  const std::string dir = test::FreshOutputDir("kill/lock");
  auto tune = SmallTune();
  tune.insert(tune.end(), {"--set", "global.max_evaluations=100000", "--set",
                           "global.max_time_s=120", "--no-report", "--out", dir});
  const pid_t first = Spawn(tune);
  // Wait until the first run holds the lock: it writes its journal's header after taking it.
  const auto journal_started = [&] {
    std::error_code ec;
    return fs::file_size(dir + "/journal.jsonl", ec) > 0 && !ec;
  };
  for (int i = 0; i < 6000 && !journal_started(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(journal_started());
  const std::string log = test::FreshOutputDir("kill/lock_log") + ".txt";
  const std::vector<std::string> simulate = {
      "simulate", test::ConfigPath("robot_2dof_intsmc_tracking.ini"), "--quiet", "--out", dir};
  EXPECT_EQ(Wait(Spawn(simulate, log)), 2);
  EXPECT_THAT(ReadAll(log), HasSubstr("--out = " + dir + " violates: another smctune run is "
                                      "writing into this folder"));
  EXPECT_FALSE(fs::exists(dir + "/trajectory.csv"));
  kill(first, SIGKILL);
  Wait(first);
  EXPECT_EQ(Wait(Spawn(simulate, log)), 0) << ReadAll(log);
  EXPECT_TRUE(fs::exists(dir + "/trajectory.csv"));
}

}  // namespace
}  // namespace smctune
