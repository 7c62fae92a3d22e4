// `simulate --gains FILE[:SET]`: the gain set chosen from a gains.json, the run that reproduces
// the report's nominal case exactly, and the refusals (exit 2, nothing written).

#include "smctune/config/gain_set_run.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <fstream>
#include <nlohmann/json.hpp>

#include "smctune/config/tune_config.h"
#include "smctune/core/config_error.h"
#include "smctune/core/ini_file.h"
#include "smctune/report/json_io.h"
#include "tests/cli_util.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

TEST(SplitGainSetSpec, TakesTheSetAfterTheLastColonOfTheFileName) {
  EXPECT_EQ(SplitGainSetSpec("a/gains.json"), std::make_pair(std::string("a/gains.json"), std::string()));
  EXPECT_EQ(SplitGainSetSpec("a/gains.json:tuned_ntsmc"),
            std::make_pair(std::string("a/gains.json"), std::string("tuned_ntsmc")));
  EXPECT_EQ(SplitGainSetSpec("odd:dir/gains.json"),
            std::make_pair(std::string("odd:dir/gains.json"), std::string()));
}

TEST(FindGainSet, TheWinnerIsTheTunedSetOfLowestCost) {
  TuningResult r;
  for (const auto& [name, cost, tuned] :
       std::vector<std::tuple<std::string, double, bool>>{{"published_intsmc", 0.1, false},
                                                         {"tuned_intsmc", 0.4, true},
                                                         {"tuned_ntsmc", 0.3, true}}) {
    GainSetResult g;
    g.name = name;
    g.tuned = tuned;
    g.evaluation.cost = cost;
    r.gain_sets.push_back(g);
  }
  EXPECT_EQ(FindGainSet(r, "", "f").name, "tuned_ntsmc");
  EXPECT_EQ(FindGainSet(r, "published_intsmc", "f").name, "published_intsmc");
  try {
    FindGainSet(r, "tuned_pid", "f");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("--gains f:tuned_pid violates: no gain set tuned_pid; valid "
                                    "choices are: published_intsmc, tuned_intsmc, tuned_ntsmc"));
  }
}

// A small tune, then every gain set simulated from its gains.json: the same run as the tuning's
// on its nominal member (plant, member, window, integrator and gains), so the same RMSE up to
// the summation order; the report's nominal table computes it as simulate does.
TEST(SimulateGains, ReproducesTheTuningsNominalRun) {
  const std::string dir = test::FreshOutputDir("gains_run_tune");
  const auto tune = test::RunCliCaptured(
      {"tune", test::ConfigPath("robot_2dof.tune.ini"), "--out", dir, "--quiet", "--no-report",
       "--set", "global.max_evaluations=4", "--set", "local.enabled=false", "--set",
       "adversarial.mode=off", "--set", "tune.accuracy_check=false", "--set",
       "pareto.enabled=false", "--set", "tune.searches=3", "--set", "tune.budget_growth=1"});
  ASSERT_EQ(tune.code, 0) << tune.err;
  const auto doc = ReadJson(dir + "/gains.json");
  for (const auto& g : doc["gain_sets"]) {
    const std::string name = g["name"];
    SCOPED_TRACE(name);
    const std::string out = test::FreshOutputDir("gains_run_" + name);
    const auto r = test::RunCliCaptured(
        {"simulate", "--gains", dir + "/gains.json:" + name, "--out", out, "--quiet"});
    ASSERT_EQ(r.code, 0) << r.err;
    const auto summary = ReadJson(out + "/summary.json");
    EXPECT_EQ(summary["effective_config"]["controller.name"], g["controller"]);
    const auto& rmse = g["scenario_rmse"][0];  // member 0: the first scenario's nominal member
    // The same run; the objective sums the squared errors in another order than the metrics, so
    // the two RMSEs may differ by the rounding of a sum of N = 20001 terms: N * eps relative.
    const double bound = 20001 * std::numeric_limits<double>::epsilon();
    for (const auto& [channel, k] : {std::pair<const char*, int>{"e_q1", 0}, {"e_q2", 1}}) {
      const double simulated = summary["metrics"]["rmse"][channel]["value"].get<double>();
      const double tuned = rmse[k].get<double>();
      EXPECT_LE(std::abs(simulated - tuned), bound * tuned) << channel;
    }
  }
  // Without :SET, the winner.
  const std::string out = test::FreshOutputDir("gains_run_winner");
  const auto r = test::RunCliCaptured({"simulate", "--gains", dir + "/gains.json", "--out", out});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("robot_2dof / "));
}

TEST(SimulateGains, BadInputsExitTwoAndWriteNothing) {
  const std::string fixture =
      std::string(SMCTUNE_SOURCE_DIR) + "/tests/data/report_fixture/gains.json";
  struct Case {
    std::vector<std::string> args;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {{"--gains", fixture + ":tuned_pid"}, "no gain set tuned_pid; valid choices are:"},
      {{"--gains", "no/such/gains.json"}, "no/such/gains.json"},
      {{"--gains", fixture, "--scenario", "regulation"},
       "--scenario regulation violates: " + fixture + " has no tuned scenario of that name; "
       "valid choices are: tracking"},
      {{test::ConfigPath("hydraulic_axis_intsmc_tracking.ini"), "--gains", fixture},
       "its gains were tuned for plant robot_2dof"},
      {{test::ConfigPath("robot_2dof_intsmc_tracking.ini"), "--gains", fixture, "--scenario",
        "tracking"},
       "--scenario violates: it selects the tuned scenario of --gains without CONFIG"},
      {{test::ConfigPath("robot_2dof_intsmc_tracking.ini"), "--gains",
        test::ConfigPath("robot_2dof_intsmc_tracking.ini")},
       "not a gains.json written by smctune tune"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.expected);
    const std::string out = test::FreshOutputDir("gains_run_bad");
    std::vector<std::string> args = {"simulate"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    args.insert(args.end(), {"--out", out});
    const auto r = test::RunCliCaptured(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_THAT(r.err, HasSubstr(c.expected));
    EXPECT_FALSE(fs::exists(out));
  }
}

// report --gains: a set imported into its own tuning is evaluated on the members rebuilt from
// their records, which are the tuning's: the same simulations, so the same cost and scores
// exactly (nothing is decoded or re-tuned on the way).
TEST(ImportedGainSet, OnItsOwnTuningReproducesItsStoredEvaluationExactly) {
  const std::string path = std::string(SMCTUNE_SOURCE_DIR) + "/results/robot_2dof/gains.json";
  const TuningResult result = ParseTuningResult(ReadInputFile(path, "gains.json", 1 << 28), path);
  TuneConfig config = LoadStoredTuneConfig(result, path);
  if (config.problem.simulation.method == IntegrationMethod::kAuto) {
    config.problem.simulation.method = result.simulation_method;
  }
  config.options.accuracy_check = false;
  const GainSetResult& stored = FindGainSet(result, "tuned_intsmc", path);
  const GainSetResult imported =
      ImportedGainSet(config.problem, config.options, result, stored, path);
  EXPECT_EQ(imported.name, "imported_tuned_intsmc");
  EXPECT_FALSE(imported.tuned);
  EXPECT_EQ(imported.evaluation.cost, stored.evaluation.cost);
  EXPECT_EQ(imported.evaluation.scenario_score, stored.evaluation.scenario_score);
  // A set whose law cannot take this plant's gains is refused, naming both.
  GainSetResult wrong = stored;
  wrong.gain_names = {"c1", "c2", "c3", "alpha1", "lambda", "K"};
  try {
    ImportedGainSet(config.problem, config.options, result, wrong, "other.json");
    FAIL() << "gains of another order were accepted";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("--gains = other.json violates: tuned_intsmc has the gains c1"));
  }
}

}  // namespace
}  // namespace smctune
