// The fault campaign: a small plant-file tune is killed at many points of its run (SIGKILL,
// SIGTERM, SIGINT) and resumed, and a journal is damaged in many ways (truncated, a byte
// flipped, lines swapped, deleted or repeated, the header moved, the plant file edited) and
// resumed. Every outcome must be one of two: the uninterrupted run's gains.json (every field but
// the wall times), or a refusal (exit 2) with a message naming the journal or the plant file.
// The counts are printed and recorded as test properties (docs/commands.md quotes them).
// SMCTUNE_FAULT_KILLS=N sets the kills per signal (default 4).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/test_util.h"

namespace smctune {
namespace {

namespace fs = std::filesystem;

// The Duffing plant file's INTSMC and NTSMC, two searches each, with local stages: every kind of
// journal record, about a second per run.
std::vector<std::string> Tune(const std::string& plant, const std::string& dir) {
  return {"tune", test::ConfigPath("duffing.tune.ini"), "--quiet", "--no-report", "--out", dir,
          "--set", "plant.file=" + plant, "--set", "global.max_evaluations=12",
          "--set", "local.max_iterations=1", "--set", "tune.searches=2",
          "--set", "adversarial.mode=off", "--set", "pareto.enabled=false",
          "--set", "tune.accuracy_check=false", "--set", "tune.threads=2"};
}

nlohmann::json Comparable(const std::string& path) {
  nlohmann::json doc = nlohmann::json::parse(test::ReadFile(path));
  doc.erase("timing");
  doc["effective_config"].erase("tune.threads");
  return doc;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t end = text.find('\n', at);
    lines.push_back(text.substr(at, end == std::string::npos ? std::string::npos : end - at));
    if (end == std::string::npos) break;
    at = end + 1;
  }
  return lines;
}
std::string Joined(const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& l : lines) text += l + "\n";
  return text;
}

int CostLines(const std::string& journal) {
  int n = 0;
  for (const auto& l : Lines(test::ReadFile(journal))) n += l.find("\"type\":\"cost\"") != std::string::npos;
  return n;
}

// Kills per signal: 4 in the suite; SMCTUNE_FAULT_KILLS=N for a longer campaign by hand.
int KillsPerSignal() {
  const char* given = std::getenv("SMCTUNE_FAULT_KILLS");
  const int n = given != nullptr ? std::atoi(given) : 0;
  return n > 0 ? n : 4;
}

struct Outcomes {
  int equal = 0, refused = 0, other = 0;
};

TEST(FaultCampaign, EveryKillAndEveryDamagedJournalEndsEqualOrRefused) {
  const std::string root = test::FreshOutputDir("fault_campaign");
  fs::create_directories(root);
  const std::string plant = fs::absolute(root + "/duffing.plant.ini").string();
  fs::copy_file(fs::path(test::ConfigPath("")).parent_path().parent_path() /
                    "problems/duffing.plant.ini",
                plant, fs::copy_options::overwrite_existing);
  const std::string reference_dir = root + "/reference";
  ASSERT_EQ(test::WaitExit(test::SpawnSmctune(Tune(plant, reference_dir), root + "/reference.log")), 0)
      << test::ReadFile(root + "/reference.log");
  const nlohmann::json reference = Comparable(reference_dir + "/gains.json");
  const std::string finished = test::ReadFile(reference_dir + "/journal.jsonl");
  const int costs = CostLines(reference_dir + "/journal.jsonl");
  ASSERT_GT(costs, 20);

  Outcomes kills, damages;
  // Resumes `dir` and sorts the outcome; a refusal must name what it refused.
  const auto resume = [&](const std::string& dir, Outcomes* out, const std::string& what) {
    const std::string log = dir + ".resume.log";
    const int code = test::WaitExit(test::SpawnSmctune({"tune", "--resume", dir, "--quiet",
                                                        "--no-report"}, log));
    const std::string text = test::ReadFile(log);
    if (code == 0 && fs::exists(dir + "/gains.json") && Comparable(dir + "/gains.json") == reference) {
      ++out->equal;
    } else if (code == 2 && (text.find("journal.jsonl") != std::string::npos ||
                             text.find("plant file") != std::string::npos)) {
      ++out->refused;
    } else {
      ++out->other;
      ADD_FAILURE() << what << ": exit " << code << ", " << text.substr(0, 400);
    }
  };

  // Kills: each signal at journal points drawn uniformly over the run's cost records.
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> point(1, costs - 1);
  int n = 0;
  for (int signal : {SIGKILL, SIGTERM, SIGINT}) {
    for (int k = 0; k < KillsPerSignal(); ++k, ++n) {
      const int at = point(rng);
      const std::string dir = root + "/kill_" + std::to_string(n);
      const int pid = test::SpawnSmctune(Tune(plant, dir), dir + ".log");
      bool sent = false;
      for (int i = 0; i < 20000 && !sent; ++i) {
        if (fs::exists(dir + "/journal.jsonl") && CostLines(dir + "/journal.jsonl") >= at) {
          kill(pid, signal);
          sent = true;
        } else {
          std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
      }
      const int code = test::WaitExit(pid);
      // A run that finished before the signal landed is resumed all the same (it replays).
      EXPECT_TRUE(code == 0 || code == 130 || code == 128 + SIGKILL) << "signal " << signal;
      resume(dir, &kills, "kill " + std::to_string(n));
    }
  }

  // Damaged journals: the finished one without its mark (a killed run), then one fault each.
  const std::vector<std::string> whole = [&] {
    auto lines = Lines(finished);
    lines.pop_back();  // the mark of a finished run
    return lines;
  }();
  std::uniform_int_distribution<std::size_t> record(1, whole.size() - 1);
  std::vector<std::pair<std::string, std::string>> damaged;  // what, journal text
  for (int k = 0; k < 4; ++k) {  // cut at a byte: a partial last line
    const std::string text = Joined(whole);
    std::uniform_int_distribution<std::size_t> byte(text.find('\n') + 1, text.size() - 2);
    damaged.push_back({"truncated", text.substr(0, byte(rng))});
  }
  for (int k = 0; k < 6; ++k) {  // a byte flipped in a complete line (the header included)
    auto lines = whole;
    auto& line = lines[k == 0 ? 0 : record(rng)];
    std::uniform_int_distribution<std::size_t> at(0, line.size() - 1);
    line[at(rng)] ^= static_cast<char>(1 << (k % 7));
    damaged.push_back({"byte flipped", Joined(lines)});
  }
  for (int k = 0; k < 3; ++k) {  // two records swapped
    auto lines = whole;
    std::swap(lines[record(rng)], lines[record(rng)]);
    damaged.push_back({"lines swapped", Joined(lines)});
  }
  for (int k = 0; k < 3; ++k) {  // a record deleted
    auto lines = whole;
    lines.erase(lines.begin() + static_cast<long>(record(rng)));
    damaged.push_back({"line deleted", Joined(lines)});
  }
  for (int k = 0; k < 2; ++k) {  // a record repeated
    auto lines = whole;
    const std::size_t r = record(rng);
    lines.insert(lines.begin() + static_cast<long>(r), lines[r]);
    damaged.push_back({"line repeated", Joined(lines)});
  }
  {  // the header moved below a record
    auto lines = whole;
    std::swap(lines[0], lines[1]);
    damaged.push_back({"header moved", Joined(lines)});
  }
  damaged.push_back({"plant file edited", Joined(whole)});
  for (std::size_t d = 0; d < damaged.size(); ++d) {
    const std::string dir = root + "/damaged_" + std::to_string(d);
    fs::create_directories(dir);
    std::ofstream(dir + "/journal.jsonl", std::ios::binary) << damaged[d].second;
    const bool edit = damaged[d].first == "plant file edited";
    if (edit) std::ofstream(plant, std::ios::app) << "# edited after the run\n";
    resume(dir, &damages, damaged[d].first + " (" + std::to_string(d) + ")");
    if (edit) {
      EXPECT_EQ(damages.refused, 1 + 6 + 1) << "the flips, the header and the model are refused";
    }
  }
  std::printf("fault campaign: %d kills: %d equal, %d refused; %zu damaged journals: %d equal, "
              "%d refused\n",
              n, kills.equal, kills.refused, damaged.size(), damages.equal, damages.refused);
  RecordProperty("kills_equal", kills.equal);
  RecordProperty("damaged_equal", damages.equal);
  RecordProperty("damaged_refused", damages.refused);
  EXPECT_EQ(kills.equal, n) << "a killed run resumes to the uninterrupted answer";
  EXPECT_EQ(kills.other + damages.other, 0);
}

}  // namespace
}  // namespace smctune
