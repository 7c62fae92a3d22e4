// `smctune tune --resume DIR`: a run interrupted (SIGINT) or killed (SIGKILL) at several points
// of its stages, then resumed, ends with the gains.json of the uninterrupted run: every field
// but the wall times, bit for bit (the numbers are written exactly), also when the resumed run
// uses another thread count. The kill points are found in the journal itself (a stage line, a
// number of evaluations), so they land in the same place on a fast and on a loaded machine.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/test_util.h"

namespace smctune {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Both controllers, two searches each (tune.agreeing = 2: always both), two local starts each,
// and an adversarial round that adds a member and re-tunes: every kind of record the journal
// holds (about 15 s on 2 cores).
std::vector<std::string> SmallTune(const std::string& dir, const std::string& threads) {
  return {"tune", test::ConfigPath("robot_2dof.tune.ini"), "--quiet", "--no-report",
          "--set", "global.max_evaluations=10", "--set", "local.max_iterations=1",
          "--set", "local.starts=2", "--set", "adversarial.mode=refine",
          "--set", "adversarial.max_evaluations=6", "--set", "adversarial.max_rounds=1",
          "--set", "adversarial.refine_evaluations=4", "--set", "tune.accuracy_check=false",
          "--set", "pareto.enabled=false", "--set", "tune.searches=2",
          "--set", "tune.threads=" + threads, "--out", dir};
}

// gains.json without what differs between any two runs: the wall times, and the thread count
// in the effective config (the result does not depend on it).
nlohmann::json Comparable(const std::string& path) {
  nlohmann::json doc = nlohmann::json::parse(test::ReadFile(path));
  doc.erase("timing");
  doc["effective_config"].erase("tune.threads");
  return doc;
}

// Counts the journal's lines that contain `text`.
int Lines(const std::string& journal, const std::string& text) {
  std::ifstream in(journal);
  int n = 0;
  for (std::string line; std::getline(in, line);) n += line.find(text) != std::string::npos;
  return n;
}

struct Interruption {
  std::string name;
  int signal;
  std::string text;  // sent once the journal has `count` lines containing `text`
  int count;
  std::string resume_threads;
};
// What one interrupted and resumed run left (its gains.json, as Comparable).
nlohmann::json InterruptAndResume(const Interruption& c) {
  const std::string dir = test::FreshOutputDir("resume/" + c.name);
  const std::string journal = dir + "/journal.jsonl";
  const int pid = test::SpawnSmctune(SmallTune(dir, "2"), dir + ".first.log");
  bool sent = false;
  for (int i = 0; i < 6000 && !sent; ++i) {  // up to 5 min of polling
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (fs::exists(journal) && Lines(journal, c.text) >= c.count) {
      kill(pid, c.signal);
      sent = true;
    }
  }
  EXPECT_TRUE(sent) << test::ReadFile(dir + ".first.log");
  const int first = test::WaitExit(pid);
  if (c.signal == SIGINT) {
    // Stopped cleanly: best-so-far gains.json marked interrupted.
    EXPECT_EQ(first, 130) << test::ReadFile(dir + ".first.log");
    const auto doc = nlohmann::json::parse(test::ReadFile(dir + "/gains.json"));
    EXPECT_EQ(doc.at("status"), "interrupted");
  } else {
    EXPECT_EQ(first, 128 + SIGKILL);
  }
  const std::string log = dir + ".resume.log";
  EXPECT_EQ(test::WaitExit(test::SpawnSmctune(
                {"tune", "--resume", dir, "--no-report", "--set", "tune.threads=" + c.resume_threads},
                log)),
            0)
      << test::ReadFile(log);
  EXPECT_THAT(test::ReadFile(log), HasSubstr("taken from it instead of simulated again"));
  return fs::exists(dir + "/gains.json") ? Comparable(dir + "/gains.json") : nlohmann::json();
}

// One test for all interruption points, so that the uninterrupted run is made once.
TEST(Resume, AfterSigintOrSigkillAtAnyStageEndsWithTheUninterruptedGainsJson) {
  const std::string dir = test::FreshOutputDir("resume/uninterrupted");
  ASSERT_EQ(test::WaitExit(test::SpawnSmctune(SmallTune(dir, "2"))), 0);
  const nlohmann::json expected = Comparable(dir + "/gains.json");
  const std::vector<Interruption> interruptions = {
      // In the INTSMC's global stage, after 5 evaluations.
      {"sigkill_global", SIGKILL, "\"type\":\"cost\"", 5, "2"},
      // In the INTSMC's local stage, after its first start: resumed on one thread.
      {"sigkill_local", SIGKILL, "\"type\":\"local_start\"", 1, "1"},
      // In the INTSMC's second search.
      {"sigkill_second_search", SIGKILL, "\"event\":\"global stage begins\"", 2, "2"},
      // In the NTSMC's global stage (Ctrl-C).
      {"sigint_second_controller", SIGINT, "\"event\":\"global stage begins\"", 3, "2"},
      // In the adversarial re-tuning of the INTSMC.
      {"sigkill_adversarial_retune", SIGKILL, "\"event\":\"global stage begins\"", 5, "2"}};
  for (const auto& c : interruptions) {
    SCOPED_TRACE(c.name);
    const nlohmann::json resumed = InterruptAndResume(c);
    EXPECT_EQ(resumed.value("status", ""), "complete");
    EXPECT_EQ(resumed, expected) << "differences: "
                                 << nlohmann::json::diff(expected, resumed).dump().substr(0, 400);
  }
}

TEST(Resume, RefusesAFolderWithoutAJournalAndOverridesOtherThanThreads) {
  const std::string dir = test::FreshOutputDir("resume/refused");
  fs::create_directories(dir);
  const std::string log = dir + ".log";
  EXPECT_EQ(test::WaitExit(test::SpawnSmctune({"tune", "--resume", dir}, log)), 2);
  EXPECT_THAT(test::ReadFile(log), HasSubstr("journal.jsonl does not exist"));
  std::ofstream(dir + "/journal.jsonl") << "{\"type\":\"cost\"}\n";
  EXPECT_EQ(test::WaitExit(test::SpawnSmctune({"tune", "--resume", dir}, log)), 2);
  EXPECT_THAT(test::ReadFile(log), HasSubstr("line 1 is not a journal record"));
  EXPECT_EQ(test::WaitExit(test::SpawnSmctune(
                {"tune", "--resume", dir, "--set", "global.max_evaluations=5"}, log)),
            2);
  EXPECT_THAT(test::ReadFile(log), HasSubstr("only tune.threads may change"));
  EXPECT_EQ(test::WaitExit(test::SpawnSmctune(
                {"tune", test::ConfigPath("robot_2dof.tune.ini"), "--resume", dir}, log)),
            2);
  EXPECT_THAT(test::ReadFile(log), HasSubstr("give no CONFIG and no --out"));
}

// A journal is bound to what produced it: a fresh tune replaces a finished run's journal but
// refuses an unfinished one (kept as journal.jsonl.1 with --force), and --resume refuses a
// journal whose plant file has changed since, naming the file.
TEST(Resume, AJournalIsBoundToItsPlantFileAndAnUnfinishedOneIsKept) {
  const std::string dir = test::FreshOutputDir("resume/inputs");
  const std::string plant = dir + ".duffing.plant.ini";
  fs::create_directories(fs::path(dir).parent_path());
  fs::copy_file(fs::path(test::ConfigPath("")).parent_path().parent_path() /
                    "problems/duffing.plant.ini",
                plant, fs::copy_options::overwrite_existing);
  const std::string log = dir + ".log", journal = dir + "/journal.jsonl";
  const std::vector<std::string> tune = {
      "tune", test::ConfigPath("duffing.tune.ini"), "--quiet", "--no-report", "--out", dir,
      "--set", "plant.file=" + fs::absolute(plant).string(), "--set", "global.max_evaluations=6",
      "--set", "tune.searches=1", "--set", "tune.controllers=intsmc", "--set", "local.enabled=false",
      "--set", "adversarial.mode=off", "--set", "pareto.enabled=false",
      "--set", "tune.accuracy_check=false"};
  ASSERT_EQ(test::WaitExit(test::SpawnSmctune(tune, log)), 0) << test::ReadFile(log);
  ASSERT_EQ(test::WaitExit(test::SpawnSmctune(tune, log)), 0) << test::ReadFile(log);  // finished
  // A killed run: its journal without the last line (the mark of a finished run).
  const std::string whole = test::ReadFile(journal);
  const std::string cut = whole.substr(0, whole.rfind('\n', whole.size() - 2) + 1);
  std::ofstream(journal, std::ios::trunc) << cut;
  EXPECT_EQ(test::WaitExit(test::SpawnSmctune(tune, log)), 2);
  EXPECT_THAT(test::ReadFile(log), HasSubstr("holds the journal of a run that did not finish"));
  EXPECT_EQ(test::ReadFile(journal), cut);
  std::vector<std::string> forced = tune;
  forced.push_back("--force");
  ASSERT_EQ(test::WaitExit(test::SpawnSmctune(forced, log)), 0) << test::ReadFile(log);
  EXPECT_EQ(test::ReadFile(journal + ".1"), cut);
  EXPECT_EQ(Lines(journal, "\"event\":\"finished\""), 1);
  // The plant file edited after the run: the resume is refused, naming it.
  std::ofstream(journal, std::ios::trunc) << cut;
  std::ofstream(plant, std::ios::app) << "# edited\n";
  EXPECT_EQ(test::WaitExit(test::SpawnSmctune({"tune", "--resume", dir}, log)), 2);
  EXPECT_THAT(test::ReadFile(log), HasSubstr(".duffing.plant.ini changed since the journal was "
                                             "written (CRC-32 "));
  EXPECT_EQ(test::WaitExit(test::SpawnSmctune({"tune", "--resume", dir, "--force"}, log)), 2);
  EXPECT_THAT(test::ReadFile(log), HasSubstr("--force violates"));
  // A journal that is a folder: refused by both, naming it.
  fs::remove(journal);
  fs::create_directories(journal);
  EXPECT_EQ(test::WaitExit(test::SpawnSmctune({"tune", "--resume", dir}, log)), 2);
  EXPECT_THAT(test::ReadFile(log), HasSubstr(journal + ": not a file"));
  EXPECT_EQ(test::WaitExit(test::SpawnSmctune(tune, log)), 2);
  EXPECT_THAT(test::ReadFile(log), HasSubstr(journal + " is not a file"));
}

// A result folder reads the same from any working folder: gains.json and the journal store the
// plant file relative to their own folder, and `report`, `simulate --gains` and `--resume` run
// from elsewhere.
TEST(Resume, APlantFileResultResumesReportsAndSimulatesFromAnotherFolder) {
  const std::string root = test::FreshOutputDir("resume/travel");
  const std::string other = root + "/other";
  fs::create_directories(other);
  const std::string dir = fs::absolute(root + "/result").string();
  const std::string log = root + ".log";
  // From the repository's root, as a user runs it: the config and its plant file below the
  // working folder (the effective config records plant.file relative to it).
  const std::string source = fs::path(test::ConfigPath("")).parent_path().parent_path().string();
  const std::vector<std::string> tune = {
      "tune", "configs/duffing.tune.ini", "--quiet", "--no-report", "--out", dir,
      "--set", "global.max_evaluations=6", "--set", "tune.searches=1", "--set",
      "tune.controllers=intsmc", "--set", "local.enabled=false", "--set", "adversarial.mode=off",
      "--set", "pareto.enabled=false", "--set", "tune.accuracy_check=false"};
  ASSERT_EQ(test::WaitExit(test::SpawnSmctune(tune, log, 0, source)), 0) << test::ReadFile(log);
  const auto doc = nlohmann::json::parse(test::ReadFile(dir + "/gains.json"));
  EXPECT_EQ(doc.at("format_version"), 2);
  const std::string stored = doc.at("effective_config").at("plant.file");
  EXPECT_TRUE(fs::path(stored).is_relative()) << stored;
  EXPECT_TRUE(fs::equivalent(fs::path(dir) / stored,
                             fs::path(test::ConfigPath("")).parent_path().parent_path() /
                                 "problems/duffing.plant.ini"))
      << stored;
  const nlohmann::json expected = Comparable(dir + "/gains.json");
  EXPECT_EQ(test::WaitExit(test::SpawnSmctune({"report", dir, "--quiet"}, log, 0, other)), 0)
      << test::ReadFile(log);
  EXPECT_EQ(test::WaitExit(test::SpawnSmctune({"simulate", "--gains", dir + "/gains.json",
                                               "--quiet", "--out", "sim"},
                                              log, 0, other)),
            0)
      << test::ReadFile(log);
  EXPECT_TRUE(fs::exists(other + "/sim/summary.json"));
  // The run cut before its end (the last line marks it finished), resumed from `other`.
  const std::string journal = dir + "/journal.jsonl";
  const std::string whole = test::ReadFile(journal);
  std::ofstream(journal, std::ios::trunc) << whole.substr(0, whole.rfind('\n', whole.size() - 2) + 1);
  ASSERT_EQ(test::WaitExit(test::SpawnSmctune({"tune", "--resume", dir, "--quiet", "--no-report"},
                                              log, 0, other)),
            0)
      << test::ReadFile(log);
  EXPECT_EQ(Comparable(dir + "/gains.json"), expected);
}

}  // namespace
}  // namespace smctune
