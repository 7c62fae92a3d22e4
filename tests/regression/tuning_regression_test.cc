// Optimum-quality regression tests (TuningRegression): they read the committed output of a
// tuning, results/<plant>/gains.json (never writing there), re-run the tuner and check that
//   1. the stored gains reproduce the stored robust objective,
//   2. a reduced-budget tune (well under a minute) reaches within a stated margin of it;
// on both seed plants and a plant file (the pattern for a user's own plant: docs/user-guide.md).
// Committed-data checks (CommittedResults) read the files alone:
//   - the tuned INTSMC is no worse than the published INTSMC, and the local stage never
//     worsened the result;
//   - each tuned set lies within the seed study's measured band above the best value known
//     (results/<plant>/seed_study.json, `smctune seed-study` on the same config).

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "smctune/config/run_config.h"
#include "smctune/config/tune_config.h"
#include "smctune/core/ini_file.h"
#include "smctune/report/json_io.h"
#include "smctune/tuning/seed_study.h"
#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/search_space.h"
#include "tests/sim/tolerances.h"
#include "tests/cli_util.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

// `folder`: below results/ ("robot_2dof", or a study's "robot_2dof/baselines").
nlohmann::json Stored(const std::string& folder) {
  std::ifstream in(std::string(SMCTUNE_SOURCE_DIR) + "/results/" + folder + "/gains.json");
  EXPECT_TRUE(in.good()) << "results/" << folder << "/gains.json is missing: run `smctune tune`";
  return nlohmann::json::parse(in);
}

const nlohmann::json& GainSet(const nlohmann::json& doc, const std::string& name) {
  for (const auto& g : doc["gain_sets"]) {
    if (g["name"] == name) return g;
  }
  ADD_FAILURE() << "no gain set " << name;
  static const nlohmann::json empty;
  return empty;
}

std::string ConfigOf(const std::string& plant) {
  return test::ConfigPath(plant + ".tune.ini");
}

// 1. A run with zero global iterations beyond the start... is not possible with NLopt, so the
// stored gains of each tuned set of results/<folder> are re-evaluated through the same objective
// by a tune run of `config` whose search box is the single stored point: every gain's bounds
// pinned to [g, g(1 + 1e-12)].
void ExpectStoredGainsReproduce(const std::string& folder, const std::string& config,
                                const std::string& plant) {
  const auto doc = Stored(folder);
  int checked = 0;
  for (const auto& set : doc["gain_sets"]) {
    const std::string name = set["name"];
    if (name.rfind("tuned_", 0) != 0) continue;
    const std::string controller = set["controller"];
    // (A controller's own stages, [search.<controller>], win over [global] and [local]: pinned
    // too. The adversarial check and the guard do not change the objective: off.)
    const std::string own = "search." + controller + ".";
    std::vector<std::string> pins = {"tune.controllers=" + controller, "local.enabled=false",
                                     "global.max_evaluations=1", "pareto.enabled=false",
                                     "adversarial.mode=off", "tune.accuracy_check=false",
                                     own + "local.enabled=false", own + "global.max_evaluations=1",
                                     own + "global.restarts=1", own + "global.explore=none"};
    for (const auto& [gain, value] : set["gains"].items()) {
      const double g = value.get<double>();
      pins.push_back("bounds." + controller + "." + gain + "=" + FormatNumber(g) + " " +
                     FormatNumber(g * (1 + 1e-12)));
    }
    std::string tag = folder + name;
    std::replace(tag.begin(), tag.end(), '/', '_');
    const std::string out = test::FreshOutputDir("regression_reproduce_" + tag);
    std::vector<std::string> args = {"tune", config, "--out", out, "--quiet", "--no-report"};
    for (const auto& p : pins) {
      args.push_back("--set");
      args.push_back(p);
    }
    const auto r = test::RunCliCaptured(args);
    ASSERT_EQ(r.code, 0) << r.err;
    std::ifstream in(out + "/gains.json");
    const auto again = nlohmann::json::parse(in);
    const double stored = set["robust_objective"], reproduced =
                                                    GainSet(again, name)["robust_objective"];
    // The objective is deterministic, but a 1e-12 relative move of the gains can change the
    // adaptive integrator's step sequence, and so the result by up to its error at the config's
    // tolerances: the convergence study's bound on every RMSE (DefaultToleranceBound), twice
    // for the cost 0.5 J^2. (Measured: 4.5e-6 relative on the robot's tuned INTSMC, a point the
    // local stage kept as the lowest it evaluated; 1e-6 had been assumed.)
    const double bound =
        2 * test::DefaultToleranceBound(plant, doc["effective_config"]["simulation.method"]);
    EXPECT_NEAR(reproduced, stored, bound * stored) << name;
    ++checked;
  }
  EXPECT_GE(checked, 2);
}

class TuningRegression : public ::testing::TestWithParam<std::string> {};

TEST_P(TuningRegression, StoredGainsReproduceTheStoredObjective) {
  ExpectStoredGainsReproduce(GetParam(), ConfigOf(GetParam()), GetParam());
}

// The baseline study (docs/controllers.md): every law's committed tuned set, the same way.
class BaselineStudy : public ::testing::TestWithParam<std::string> {};

TEST_P(BaselineStudy, StoredGainsReproduceTheStoredObjective) {
  ExpectStoredGainsReproduce(GetParam() + "/baselines",
                             test::ConfigPath(GetParam() + ".baselines.tune.ini"), GetParam());
}

// 2. The stored optimum came from the default budget; a tenth of its global and polish budgets
// plus two local iterations must come within a margin of it. Measured when the results were
// committed: robot 0.49969 vs stored 0.44752 (ratio 1.117: with the command range checked at
// every integrator step, 250 global evaluations of every search end in the published set's
// basin); hydraulic 0.46902 vs 0.45786 (ratio 1.024: 25 global evaluations end at the published
// set, as the full 250 do, and 30 of the constrained polish's 300 get a quarter of its way). The
// margins leave about 5 % above those ratios.
// The Duffing plant file (configs/duffing.tune.ini, 200 global evaluations): 20 reach 0.23682
// against the stored 0.19177 (ratio 1.235: its stored set came from the sixth search, 800
// evaluations, the reduced tune's best from its second).
const std::map<std::string, double> kPlantFileMargin = {{"duffing", 1.30}};
double Margin(const std::string& plant) {
  if (plant == "robot_2dof") return 1.17;
  if (plant == "hydraulic_axis") return 1.08;
  return kPlantFileMargin.at(plant);
}

TEST_P(TuningRegression, ReducedBudgetReachesTheStoredOptimumWithinMargin) {
  const auto doc = Stored(GetParam());
  const double stored = GainSet(doc, "tuned_intsmc")["robust_objective"];
  const std::string out = test::FreshOutputDir("regression_reduced_" + GetParam());
  const auto& effective = doc["effective_config"];
  const long budget = effective["global.max_evaluations"].get<long>() / 10;
  const long polish = effective["local.polish_evaluations"].get<long>() / 10;
  const auto r = test::RunCliCaptured(
      {"tune", ConfigOf(GetParam()), "--out", out, "--quiet", "--set", "tune.controllers=intsmc",
       "--set", "global.max_evaluations=" + std::to_string(budget), "--set",
       "local.polish_evaluations=" + std::to_string(polish), "--set", "local.max_iterations=2",
       "--set", "pareto.enabled=false"});
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(out + "/gains.json");
  const double reduced = GainSet(nlohmann::json::parse(in), "tuned_intsmc")["robust_objective"];
  EXPECT_LE(reduced, Margin(GetParam()) * stored);
}

// Checks of the committed files alone (no tuning runs here): what results/ states must hold
// together. A code change cannot fail them; a stale or hand-edited result does.
class CommittedResults : public ::testing::TestWithParam<std::string> {};

// The tuned set beats the published one, and the local stage never worsens the global one.
TEST_P(CommittedResults, TunedBeatsPublishedAndTheLocalStageNeverWorsens) {
  const auto doc = Stored(GetParam());
  EXPECT_EQ(doc["status"], "complete");
  const double published = GainSet(doc, "published_intsmc")["robust_objective"];
  const double tuned = GainSet(doc, "tuned_intsmc")["robust_objective"];
  EXPECT_LE(tuned, published);
  for (const char* name : {"tuned_intsmc", "tuned_ntsmc"}) {
    const auto& set = GainSet(doc, name);
    const auto& local = set["local"];
    EXPECT_LE(local["final_cost"].get<double>(), local["start_cost"].get<double>()) << name;
    // The local stage runs at tighter integrator tolerances; judged back at the defaults, its
    // result may differ from the global stage's cost by the default tolerance bound at most.
    const double bound = test::DefaultToleranceBound(GetParam(),
                                                     doc["effective_config"]["simulation.method"]);
    EXPECT_LE(set["robust_objective"].get<double>(),
              set["global"]["cost"].get<double>() * (1 + 2 * bound))
        << name;
  }
}

// The seed study of the committed config: seed 1 is the committed tuning (same code, same
// config: equal up to the reproduction bound of test 1), and every tuned set lies at most the
// worst seed's measured distance above the best value known (the lowest of the five seeds and
// the 10x-budget reference), and not below it: a tuner change that moves the optimum outside
// that band fails here until the study is run again.
TEST_P(CommittedResults, EveryTunedSetLiesInTheSeedStudysBandAboveTheBestKnown) {
  const std::string dir = std::string(SMCTUNE_SOURCE_DIR) + "/results/" + GetParam();
  if (!std::filesystem::exists(dir + "/seed_study.json")) {
    GTEST_SKIP() << "results/" << GetParam() << "/seed_study.json is not committed: run "
                 << "`smctune seed-study " << "configs/" << GetParam() << ".tune.ini`";
  }
  const TuningResult tuned = ParseTuningResult(test::ReadFile(dir + "/gains.json"), "gains.json");
  const StoredSeedStudy stored =
      ParseSeedStudy(test::ReadFile(dir + "/seed_study.json"), "seed_study.json");
  ASSERT_EQ(SeedStudyInapplicable(tuned.effective_config), "");
  // Both completed with their defaults (a file written before a key existed lacks it).
  ASSERT_EQ(SeedStudyMismatch(CompletedEffectiveConfig(stored.effective_config, "seed_study.json"),
                              CompletedEffectiveConfig(tuned.effective_config, "gains.json")),
            "")
      << "results/" << GetParam() << "/seed_study.json: run `smctune seed-study` again";
  const auto doc = Stored(GetParam());
  const double bound =
      2 * test::DefaultToleranceBound(GetParam(), doc["effective_config"]["simulation.method"]);
  ASSERT_FALSE(stored.study.sets.empty());
  // A study made with one search per seed (before tune.searches: its config lacks the key) is
  // not the committed tuning at seed 1, which runs searches until two agree; the band still holds.
  bool one_search = true;
  for (const auto& e : stored.effective_config) one_search = one_search && e.key != "tune.searches";
  for (const auto& set : stored.study.sets) {
    const double cost = GainSet(doc, set.name)["robust_objective"];
    if (!one_search) {
      EXPECT_NEAR(cost, set.costs.front(), bound * cost) << set.name << ": seed 1";
    }
    EXPECT_LE(cost, set.best() * (1 + set.worst_gap()) * (1 + bound)) << set.name;
    EXPECT_GE(cost, set.best() * (1 - bound)) << set.name << ": below the best known";
  }
}

INSTANTIATE_TEST_SUITE_P(SeedPlants, TuningRegression,
                         ::testing::Values("robot_2dof", "hydraulic_axis"),
                         [](const auto& param_info) { return param_info.param; });
INSTANTIATE_TEST_SUITE_P(PlantFiles, TuningRegression, ::testing::Values("duffing"),
                         [](const auto& param_info) { return param_info.param; });
INSTANTIATE_TEST_SUITE_P(SeedPlants, BaselineStudy,
                         ::testing::Values("robot_2dof", "hydraulic_axis"),
                         [](const auto& param_info) { return param_info.param; });
INSTANTIATE_TEST_SUITE_P(SeedPlants, CommittedResults,
                         ::testing::Values("robot_2dof", "hydraulic_axis"),
                         [](const auto& param_info) { return param_info.param; });

}  // namespace
}  // namespace smctune
