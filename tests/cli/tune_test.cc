// `smctune tune`: bad inputs, reproducibility, and a complete small run.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>
#include <nlohmann/json.hpp>

#include "src/cli/cli.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

std::string RobotConfig() { return test::ConfigPath("robot_2dof.tune.ini"); }

// A small, fast budget for the robot: 20 global evaluations, 1 local iteration.
std::vector<std::string> Small(const std::string& out, std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {"tune",  RobotConfig(), "--out", out, "--quiet",
                                   "--set", "global.max_evaluations=20",
                                   "--set", "local.max_iterations=1"};
  for (const auto& e : extra) {
    args.push_back("--set");
    args.push_back(e);
  }
  return args;
}

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

struct BadTune {
  std::string name;
  std::string set;
  std::string expected;
};
void PrintTo(const BadTune& b, std::ostream* os) { *os << b.name; }

class BadTuneInputs : public ::testing::TestWithParam<BadTune> {};

TEST_P(BadTuneInputs, ExitTwoNamingKeyValueAndRuleAndNothingWritten) {
  const auto& c = GetParam();
  const std::string out = test::FreshOutputDir("tune_bad/" + c.name);
  const auto r = test::RunCliCaptured({"tune", RobotConfig(), "--out", out, "--set", c.set});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr(c.expected));
  EXPECT_FALSE(fs::exists(out));
}

INSTANTIATE_TEST_SUITE_P(
    Tune, BadTuneInputs,
    ::testing::Values(
        BadTune{"inverted_bounds", "bounds.intsmc.lambda=30 1",
                "bounds.intsmc.lambda = 30 1 violates: lower <= upper"},
        BadTune{"bound_outside_admissible", "bounds.intsmc.alpha1=1.0001 1.5",
                "bounds.intsmc.alpha1 = 1.0001 1.5 violates: both ends inside the admissible range"},
        BadTune{"unknown_algorithm", "global.algorithm=GN_MAGIC",
                "global.algorithm = GN_MAGIC violates: valid choices are: GN_CRS2_LM, GN_DIRECT"},
        BadTune{"zero_budget", "global.max_evaluations=0",
                "global.max_evaluations = 0 violates: a whole number in [1,"},
        BadTune{"unknown_aggregation", "tune.aggregation=median",
                "tune.aggregation = median violates: valid choices are: worst, mean, cvar"},
        BadTune{"cvar_level_one", "tune.cvar_level=1",
                "tune.cvar_level = 1 violates: 0 < tune.cvar_level < 1"},
        BadTune{"zero_threads", "tune.threads=0", "tune.threads = 0 violates: a whole number in [1,"},
        BadTune{"unknown_controller", "tune.controllers=intsmc pid",
                "tune.controllers = intsmc pid violates: valid choices are: intsmc, ntsmc"},
        BadTune{"uncertainty_range", "uncertainty.m2_scale=1.2 0.8",
                "uncertainty.m2_scale = 1.2 0.8 violates: lower <= upper"},
        BadTune{"uncertainty_inadmissible", "uncertainty.m2_scale=-1 1.2",
                "uncertainty.m2_scale = -1 violates: 0 < uncertainty.m2_scale"},
        BadTune{"limit_text", "constraints.rms_u=lots",
                "constraints.rms_u = lots violates: published, none, or a number >= 0"},
        BadTune{"unknown_key", "tune.budget=3", "unknown key tune.budget; valid keys in [tune]"}),
    [](const auto& param_info) { return param_info.param.name; });

TEST(Tune, SameSeedAndAnyThreadCountGiveIdenticalResults) {
  std::vector<nlohmann::json> docs;
  for (const char* threads : {"1", "2", "2"}) {
    const std::string out = test::FreshOutputDir(std::string("tune_repro_") + threads + "_" +
                                                 std::to_string(docs.size()));
    const auto r = test::RunCliCaptured(Small(out, {std::string("tune.threads=") + threads}));
    ASSERT_EQ(r.code, 0) << r.err;
    auto doc = ReadJson(out + "/gains.json");
    doc.erase("timing");
    doc["effective_config"].erase("tune.threads");
    docs.push_back(doc);
  }
  EXPECT_EQ(docs[0], docs[1]) << "1 vs 2 threads";
  EXPECT_EQ(docs[1], docs[2]) << "same seed twice";
}

TEST(Tune, WritesEveryGainSetWithStagesAndEffort) {
  const std::string out = test::FreshOutputDir("tune_small");
  const auto r = test::RunCliCaptured(Small(out));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = ReadJson(out + "/gains.json");
  EXPECT_EQ(doc["status"], "complete");
  std::vector<std::string> names;
  for (const auto& g : doc["gain_sets"]) names.push_back(g["name"]);
  EXPECT_THAT(names, ::testing::ElementsAre("published_intsmc", "published_ntsmc", "tuned_intsmc",
                                            "tuned_ntsmc"));
  EXPECT_EQ(doc["scenarios"].size(), 5u);  // 4 corners + the nominal member
  for (const auto& g : doc["gain_sets"]) {
    EXPECT_TRUE(g["ok"].get<bool>());
    EXPECT_EQ(g["scenario_rmse"].size(), 5u);
    EXPECT_EQ(g["nominal_effort"].size(), 2u);  // two joint torques
    if (g["name"].get<std::string>().rfind("tuned", 0) == 0) {
      EXPECT_EQ(g["global"]["evaluations"], 20);
      // The local stage is accepted only when it improves the robust objective.
      const double start = g["local"]["start_cost"], final_cost = g["local"]["final_cost"];
      EXPECT_LE(final_cost, start);
      EXPECT_EQ(g["local"]["accepted"].get<bool>(), final_cost < start);
    }
  }
  // The published INTSMC is the normalisation: every score is 1 and the objective 0.5.
  EXPECT_DOUBLE_EQ(doc["gain_sets"][0]["robust_objective"].get<double>(), 0.5);
  for (const auto& v : doc["versions"]) EXPECT_FALSE(v.get<std::string>().empty());
  EXPECT_THAT(r.out, HasSubstr("wrote " + out + "/gains.json"));
}

}  // namespace
}  // namespace smctune

namespace smctune {
namespace {

// Ctrl-C: the search ends cleanly, the best gains so far are written marked "interrupted", and
// the exit code is 130. Runs the real binary and sends it SIGINT after the first evaluations.
TEST(Tune, InterruptWritesTheBestSoFarAndExits130) {
  const std::string out = test::FreshOutputDir("tune_interrupt");
  const std::vector<std::string> args = {SMCTUNE_BINARY, "tune", RobotConfig(), "--out", out,
                                         "--quiet", "--set", "global.max_evaluations=100000",
                                         "--set", "global.max_time_s=120"};
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, STDOUT_FILENO);
    dup2(null, STDERR_FILENO);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::seconds(3));
  kill(pid, SIGINT);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  ASSERT_TRUE(fs::exists(out + "/gains.json"));
  const auto doc = ReadJson(out + "/gains.json");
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

}  // namespace
}  // namespace smctune
