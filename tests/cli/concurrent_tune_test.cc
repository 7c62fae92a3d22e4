// `smctune tune A B C`: configs tuned at once (tune_command.cc, TuneAll: as many at once as
// tune.threads) end exactly as each tuned alone, print their tables in config order, and stop
// together on Ctrl-C (one not begun is named), each resumable to the gains.json of the run alone.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/test_util.h"

namespace smctune {
namespace {

namespace fs = std::filesystem;

// Three configs, two at once (tune.threads = 2): the third starts when one of the others ends.
const std::vector<std::string> kPlants = {"robot_2dof", "coupled_tanks", "duffing"};

// A few seconds per config on 2 cores: the INTSMC, a short global stage, one local start.
std::vector<std::string> SmallTune(const std::vector<std::string>& plants, const std::string& out) {
  std::vector<std::string> args = {"tune"};
  for (const auto& p : plants) args.push_back(test::ConfigPath(p + ".tune.ini"));
  for (const char* key :
       {"tune.controllers=intsmc", "global.max_evaluations=40", "local.max_iterations=1",
        "local.starts=1",
        "adversarial.mode=off", "tune.accuracy_check=false", "pareto.enabled=false",
        "tune.threads=2", "tune.searches=3", "tune.budget_growth=1"}) {
    args.insert(args.end(), {"--set", key});
  }
  args.insert(args.end(), {"--no-report", "--out", out});
  return args;
}

// gains.json without the wall times, its plant file as an absolute path (stored relative to
// the gains.json's folder, which differs between the runs compared).
nlohmann::json Comparable(const std::string& path) {
  nlohmann::json doc = nlohmann::json::parse(test::ReadFile(path));
  doc.erase("timing");
  auto& file = doc["effective_config"]["plant.file"];
  if (file.is_string() && !file.get<std::string>().empty()) {
    file = fs::weakly_canonical(fs::path(path).parent_path() / file.get<std::string>()).string();
  }
  return doc;
}

int Costs(const std::string& journal) {
  std::ifstream in(journal);
  int n = 0;
  for (std::string line; std::getline(in, line);) n += line.find("\"type\":\"cost\"") != std::string::npos;
  return n;
}

// Each plant tuned alone, made once.
const std::map<std::string, nlohmann::json>& Alone() {
  static const std::map<std::string, nlohmann::json> alone = [] {
    std::map<std::string, nlohmann::json> m;
    for (const auto& p : kPlants) {
      const std::string dir = test::FreshOutputDir("concurrent/alone_" + p);
      const std::string log = dir + ".log";
      EXPECT_EQ(test::WaitExit(test::SpawnSmctune(SmallTune({p}, dir), log)), 0)
          << test::ReadFile(log);
      m[p] = Comparable(dir + "/gains.json");
    }
    return m;
  }();
  return alone;
}

TEST(ConcurrentTune, ConfigsTunedAtOnceEndAsEachTunedAlone) {
  const std::string parent = test::FreshOutputDir("concurrent/together");
  const std::string log = parent + ".log";
  ASSERT_EQ(test::WaitExit(test::SpawnSmctune(SmallTune(kPlants, parent), log)), 0)
      << test::ReadFile(log);
  for (const auto& p : kPlants) {
    const nlohmann::json together = Comparable(parent + "/" + p + "/gains.json");
    EXPECT_EQ(together, Alone().at(p))
        << p << ": " << nlohmann::json::diff(Alone().at(p), together).dump().substr(0, 400);
  }
  // The tables in the order of the configs.
  const std::string text = test::ReadFile(log);
  std::size_t previous = 0;
  for (const auto& p : kPlants) {
    const auto at = text.find("## " + p);
    ASSERT_NE(at, std::string::npos) << p;
    EXPECT_GE(at, previous) << p;
    previous = at;
  }
}

TEST(ConcurrentTune, CtrlCStopsEveryConfigAndEachResumesToItsRunAlone) {
  const std::string parent = test::FreshOutputDir("concurrent/interrupted");
  const std::string log = parent + ".log";
  const int pid = test::SpawnSmctune(SmallTune(kPlants, parent), log);
  bool sent = false;
  for (int i = 0; i < 6000 && !sent; ++i) {  // up to 5 min of polling
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    bool both = true;  // the two that run at once
    for (int k = 0; k < 2; ++k) {
      both = both && Costs(parent + "/" + kPlants[static_cast<std::size_t>(k)] + "/journal.jsonl") >= 3;
    }
    if (both) {
      kill(pid, SIGINT);
      sent = true;
    }
  }
  ASSERT_TRUE(sent) << test::ReadFile(log);
  ASSERT_EQ(test::WaitExit(pid), 130) << test::ReadFile(log);
  // The two running configs stop with their best so far; the third, not begun, is named.
  std::vector<std::string> resume = {"tune", "--no-report"};
  for (const auto& p : kPlants) {
    const std::string gains = parent + "/" + p + "/gains.json";
    if (p == kPlants.back() && !fs::exists(gains)) {
      EXPECT_THAT(test::ReadFile(log), ::testing::HasSubstr("stopped before " +
                                                            test::ConfigPath(p + ".tune.ini") +
                                                            " began (resume with"));
    } else {
      EXPECT_EQ(nlohmann::json::parse(test::ReadFile(gains)).at("status"), "interrupted") << p;
    }
    resume.insert(resume.end(), {"--resume", parent + "/" + p});
  }
  const std::string resume_log = parent + ".resume.log";
  ASSERT_EQ(test::WaitExit(test::SpawnSmctune(resume, resume_log)), 0)
      << test::ReadFile(resume_log);
  for (const auto& p : kPlants) {
    const nlohmann::json resumed = Comparable(parent + "/" + p + "/gains.json");
    EXPECT_EQ(resumed, Alone().at(p))
        << p << ": " << nlohmann::json::diff(Alone().at(p), resumed).dump().substr(0, 400);
  }
}

}  // namespace
}  // namespace smctune
