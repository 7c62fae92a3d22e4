// smctune seed-study: the study itself (RunSeedStudy), its config check (SeedStudyMismatch),
// the command's bad inputs, and the report's section.

#include "smctune/tuning/seed_study.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "smctune/config/tune_config.h"
#include "smctune/core/config_error.h"
#include "smctune/report/json_io.h"
#include "smctune/report/markdown.h"
#include "tests/cli_util.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

const std::vector<std::string> kSmall = {
    "tune.controllers=intsmc", "global.max_evaluations=6", "local.max_iterations=1",
    "local.starts=1", "held_out.members=2", "tune.searches=3", "tune.budget_growth=1"};

TEST(SeedStudySet, SpreadBestAndGapFollowTheirDefinitions) {
  SeedStudySet s{"tuned_intsmc", {0.50, 0.40, 0.44}, {10, 10, 10}};
  EXPECT_DOUBLE_EQ(s.spread(), 0.50 / 0.40 - 1);
  EXPECT_DOUBLE_EQ(s.best(), 0.40);
  EXPECT_DOUBLE_EQ(s.worst_gap(), 0.50 / 0.40 - 1);
  s.reference_cost = 0.25;
  s.reference_evaluations = 100;  // a reference below every seed lowers the best known
  EXPECT_DOUBLE_EQ(s.best(), 0.25);
  EXPECT_DOUBLE_EQ(s.worst_gap(), 0.50 / 0.25 - 1);
  EXPECT_DOUBLE_EQ(s.spread(), 0.50 / 0.40 - 1);
  // Without the accuracy guard no cost is confirmed: the best known is the lowest of all.
  EXPECT_FALSE(s.best_confirmed());
  EXPECT_FALSE(s.all_checked());
  // A cost the accuracy guard flagged does not set the best known (unless all are flagged).
  s.accuracy.resize(3);
  for (auto& a : s.accuracy) a.run = true;
  s.reference_accuracy.run = true;
  EXPECT_TRUE(s.all_checked());
  s.reference_accuracy.flagged = true;
  s.accuracy[1].flagged = true;
  EXPECT_DOUBLE_EQ(s.best(), 0.44);
  EXPECT_TRUE(s.best_confirmed());
  EXPECT_DOUBLE_EQ(s.worst_gap(), 0.50 / 0.44 - 1);
  // A cost the guard did not check does not set it either.
  s.accuracy[2].run = false;
  EXPECT_DOUBLE_EQ(s.best(), 0.50);
  EXPECT_FALSE(s.all_checked());
  s.accuracy[0].flagged = true;
  EXPECT_DOUBLE_EQ(s.best(), 0.25);
  EXPECT_FALSE(s.best_confirmed());
}

// Seed 1 of the study is the tuning of seed 1: the same cost to the bit; the reference run has
// the larger budget, a controller with its own stages its own budget times the factor.
TEST(SeedStudy, SeedOneIsTheTuningAtSeedOneAndTheReferenceHasTheLargerBudget) {
  auto keys = kSmall;
  keys.push_back("search.intsmc.global.max_evaluations=5");
  keys.push_back("adversarial.mode=off");
  keys.push_back("pareto.enabled=false");
  keys.push_back("tune.accuracy_check=false");
  const TuneConfig config = LoadTuneConfig(test::ConfigPath("robot_2dof.tune.ini"), keys);
  const TuningResult tuned = Tune(config.problem, config.options);
  const SeedStudyResult study = RunSeedStudy(config.problem, config.options, {2, 2});
  ASSERT_EQ(study.seeds, (std::vector<unsigned>{1, 2}));
  EXPECT_EQ(study.global_evaluations, 6);
  EXPECT_EQ(study.reference_global_evaluations, 12);
  ASSERT_EQ(study.sets.size(), 1u);
  const SeedStudySet& s = study.sets.front();
  EXPECT_EQ(s.name, "tuned_intsmc");
  EXPECT_EQ(s.global_evaluations, 5);
  EXPECT_EQ(s.reference_global_evaluations, 10);
  EXPECT_EQ(SeedStudyBudgets(study), "tuned_intsmc 5, the reference 10 global evaluations");
  SeedStudyResult shared = study;
  shared.sets.front().global_evaluations = 6;
  shared.sets.front().reference_global_evaluations = 12;
  EXPECT_EQ(SeedStudyBudgets(shared), "6 global evaluations, the reference 12");
  for (const auto& g : tuned.gain_sets) {
    if (g.name == "tuned_intsmc") {
      EXPECT_EQ(s.costs.front(), g.evaluation.cost);
      // Where each seed ended: seed 1's gains are the tuning's, bit for bit.
      EXPECT_EQ(s.gain_names, g.gain_names);
      ASSERT_EQ(s.gains.size(), 2u);
      EXPECT_EQ(s.gains.front(), g.gains);
    }
  }
  EXPECT_GT(s.reference_evaluations, s.evaluations.front());
  EXPECT_EQ(s.reference_gains.size(), static_cast<Eigen::Index>(s.gain_names.size()));
  // The gains survive seed_study.json exactly; a file with other gain names is refused.
  const std::string json = SeedStudyJson(study, "robot_2dof.tune.ini", {});
  const SeedStudySet again = ParseSeedStudy(json, "seed_study.json").study.sets.front();
  EXPECT_EQ(again.gain_names, s.gain_names);
  ASSERT_EQ(again.gains.size(), 2u);
  EXPECT_EQ(again.gains[1], s.gains[1]);
  EXPECT_EQ(again.reference_gains, s.reference_gains);
  EXPECT_EQ(again.global_evaluations, 5);
  EXPECT_EQ(again.reference_global_evaluations, 10);
  nlohmann::json doc = nlohmann::json::parse(json);
  doc["gain_sets"][0]["gains"][1].erase("K");
  try {
    ParseSeedStudy(doc.dump(), "seed_study.json");
    ADD_FAILURE() << "a seed's gains without K were read";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("seed_study.json: tuned_intsmc: every gain set needs the gains"));
  }
}

// With the tuning's accuracy guard on, every seed's cost is checked; a flagged one is marked in
// the table with its note, and the checks survive seed_study.json.
TEST(SeedStudy, EveryCostIsCheckedAndAFlaggedOneIsMarkedWithItsNote) {
  auto keys = kSmall;
  keys.push_back("adversarial.mode=off");
  keys.push_back("pareto.enabled=false");
  const TuneConfig config = LoadTuneConfig(test::ConfigPath("robot_2dof.tune.ini"), keys);
  ASSERT_TRUE(config.options.accuracy_check);
  SeedStudyResult study = RunSeedStudy(config.problem, config.options, {2, 0});
  ASSERT_EQ(study.sets.size(), 1u);
  SeedStudySet& s = study.sets.front();
  ASSERT_EQ(s.accuracy.size(), 2u);
  for (const auto& a : s.accuracy) {
    EXPECT_TRUE(a.run);
    EXPECT_GT(a.compared, 0);
  }
  EXPECT_THAT(SeedStudyTable(study), Not(HasSubstr("(!)")));
  s.accuracy[1].flagged = true;
  s.accuracy[1].note = "RMSE of q1 differs by 1.8e-01";
  const std::string table = SeedStudyTable(study);
  EXPECT_THAT(table, HasSubstr(" (!) |"));
  EXPECT_THAT(table, HasSubstr("tuned_intsmc, seed 2: the accuracy guard flagged this cost: RMSE of q1"));
  const StoredSeedStudy again =
      ParseSeedStudy(SeedStudyJson(study, "robot_2dof.tune.ini", {}), "seed_study.json");
  ASSERT_EQ(again.study.sets.front().accuracy.size(), 2u);
  EXPECT_TRUE(again.study.sets.front().flagged());
  EXPECT_EQ(SeedStudyTable(again.study), table);
}

TEST(SeedStudyMismatch, IgnoresWhatCannotChangeTheTunedGainsOnly) {
  const std::vector<ConfigEntry> a = {{"tune.seed", "1"}, {"tune.threads", "2"},
                                      {"adversarial.mode", "check"}, {"global.max_evaluations", "300"}};
  std::vector<ConfigEntry> b = {{"tune.seed", "3"}, {"tune.threads", "1"},
                                {"adversarial.mode", "off"}, {"global.max_evaluations", "300"}};
  EXPECT_EQ(SeedStudyMismatch(a, b), "");
  // How many searches a tuning runs until two agree: each search is the study's.
  b.push_back({"tune.searches", "6"});
  b.push_back({"tune.budget_growth", "2"});
  EXPECT_EQ(SeedStudyMismatch(a, b), "");
  b.resize(4);
  b.back().value = "600";
  EXPECT_EQ(SeedStudyMismatch(a, b),
            "global.max_evaluations = 300 in the study, 600 in the tuning");
  b.pop_back();
  EXPECT_THAT(SeedStudyMismatch(a, b), HasSubstr("(absent) in the tuning"));
  // A controller's stage key given with the value it inherits is no difference; another is.
  b = a;
  b.push_back({"search.ntsmc.global.max_evaluations", "300"});
  EXPECT_EQ(SeedStudyMismatch(a, b), "");
  b.back().value = "750";
  EXPECT_EQ(SeedStudyMismatch(a, b),
            "search.ntsmc.global.max_evaluations = 300 in the study, 750 in the tuning");
  // The adversarial loop in refine mode re-tunes: no study (its runs have the loop off) applies.
  EXPECT_EQ(SeedStudyInapplicable(a), "");
  b = a;
  b[2].value = "refine";
  EXPECT_THAT(SeedStudyInapplicable(b), HasSubstr("the tuning has adversarial.mode = refine"));
}

// A study written before a key existed lacks it in its effective config; completed with the
// defaults (as the report and the regression tests compare them) it applies to a tuning whose
// value of that key is the default, and not to one with another value.
TEST(SeedStudyMismatch, AKeyAbsentFromAnOlderFileIsItsDefault) {
  const TuneConfig tuning = LoadTuneConfig(test::ConfigPath("robot_2dof.tune.ini"), {});
  std::vector<ConfigEntry> older;
  for (const auto& e : tuning.effective) {
    if (e.key != "global.restarts") older.push_back(e);
  }
  ASSERT_EQ(older.size() + 1, tuning.effective.size());
  EXPECT_THAT(SeedStudyMismatch(older, tuning.effective), HasSubstr("global.restarts = (absent)"));
  EXPECT_EQ(SeedStudyMismatch(CompletedEffectiveConfig(older, "study"), tuning.effective), "");
  const TuneConfig other =
      LoadTuneConfig(test::ConfigPath("robot_2dof.tune.ini"), {"global.restarts=2"});
  EXPECT_EQ(SeedStudyMismatch(CompletedEffectiveConfig(older, "study"), other.effective),
            "global.restarts = 1 in the study, 2 in the tuning");
  older.push_back({"global.restarts", "many", true});
  EXPECT_THROW(CompletedEffectiveConfig(older, "study"), ConfigError);
}

// simulation.stiff_switch_steps is the one key whose default is not the behaviour from before
// it: a file without it ran with no switch, and is completed so. It acts on ERK runs only, so it
// is no difference where both configs name adams or bdf (the robot's), and one elsewhere.
TEST(SeedStudyMismatch, TheStiffSwitchIsZeroInAnOlderFileAndMattersUnderErkOnly) {
  for (const char* plant : {"robot_2dof.tune.ini", "hydraulic_axis.tune.ini"}) {
    SCOPED_TRACE(plant);
    const TuneConfig tuning = LoadTuneConfig(test::ConfigPath(plant), {});
    std::vector<ConfigEntry> older;
    for (const auto& e : tuning.effective) {
      if (e.key != "simulation.stiff_switch_steps") older.push_back(e);
    }
    ASSERT_EQ(older.size() + 1, tuning.effective.size());
    const std::vector<ConfigEntry> completed = CompletedEffectiveConfig(older, "study");
    const auto it = std::find_if(completed.begin(), completed.end(), [](const ConfigEntry& e) {
      return e.key == "simulation.stiff_switch_steps";
    });
    ASSERT_NE(it, completed.end());
    EXPECT_EQ(it->value, "0");
    const bool erk_possible = tuning.problem.simulation.method != IntegrationMethod::kBdf &&
                              tuning.problem.simulation.method != IntegrationMethod::kAdams;
    EXPECT_EQ(SeedStudyMismatch(completed, tuning.effective).empty(), !erk_possible)
        << SeedStudyMismatch(completed, tuning.effective);
  }
}

struct BadStudy {
  std::string name;
  std::vector<std::string> args;
  std::string expected;
};
void PrintTo(const BadStudy& b, std::ostream* os) { *os << b.name; }
class BadSeedStudyInputs : public ::testing::TestWithParam<BadStudy> {};

TEST_P(BadSeedStudyInputs, ExitTwoNamingTheValueAndTheRuleAndNothingWritten) {
  const std::string out = test::FreshOutputDir("seed_study_bad/" + GetParam().name);
  std::vector<std::string> args = {"seed-study", test::ConfigPath("robot_2dof.tune.ini"), "--out", out};
  args.insert(args.end(), GetParam().args.begin(), GetParam().args.end());
  const auto r = test::RunCliCaptured(args);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr(GetParam().expected));
  EXPECT_FALSE(fs::exists(out));
}

INSTANTIATE_TEST_SUITE_P(
    SeedStudy, BadSeedStudyInputs,
    ::testing::Values(
        BadStudy{"one_seed", {"--seeds", "1"}, "--seeds = 1 violates: a whole number in [2, 1000]"},
        BadStudy{"small_reference", {"--reference-budget", "0.5"},
                 "--reference-budget = 0.5 violates: 0 (none) or a factor in [1, 1000]"},
        BadStudy{"unknown_key", {"--set", "tune.budget=3"}, "unknown key tune.budget"},
        BadStudy{"seeds_text", {"--seeds", "many"}, "--seeds"}),
    [](const auto& param_info) { return param_info.param.name; });

// The report shows a study of its own config, and says why it does not show one of another.
TEST(SeedStudy, TheReportShowsAStudyOfItsConfigAndExplainsAnother) {
  const std::string out = test::FreshOutputDir("seed_study_report");
  std::vector<std::string> study = {"seed-study", test::ConfigPath("robot_2dof.tune.ini"), "--out",
                                    out, "--seeds", "2", "--reference-budget", "0", "--quiet"};
  std::vector<std::string> tune = {"tune", test::ConfigPath("robot_2dof.tune.ini"), "--out", out,
                                   "--quiet", "--set", "pareto.enabled=false", "--set",
                                   "adversarial.mode=off"};
  for (const auto& k : kSmall) {
    for (auto* args : {&study, &tune}) {
      args->push_back("--set");
      args->push_back(k);
    }
  }
  ASSERT_EQ(test::RunCliCaptured(study).code, 0);
  ASSERT_EQ(test::RunCliCaptured(tune).code, 0);
  const std::string md = test::ReadFile(out + "/report.md");
  EXPECT_THAT(md, HasSubstr("## Dependence on the search seed"));
  EXPECT_THAT(md, HasSubstr("The same config tuned at seeds 1 2"));
  tune.push_back("--set");
  tune.push_back("global.max_evaluations=7");
  ASSERT_EQ(test::RunCliCaptured(tune).code, 0);
  EXPECT_THAT(test::ReadFile(out + "/report.md"),
              HasSubstr("is not shown: it studied another config (global.max_evaluations = 6 in "
                        "the study, 7 in the tuning)"));
  // A study whose config this version does not accept (a key it no longer has) is not shown,
  // and the report is still written.
  nlohmann::json doc = nlohmann::json::parse(test::ReadFile(out + "/seed_study.json"));
  doc["effective_config"]["global.obsolete_key"] = 1;
  std::ofstream(out + "/seed_study.json") << doc.dump(1);
  const auto r = test::RunCliCaptured({"report", out, "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string invalid = test::ReadFile(out + "/report.md");
  EXPECT_THAT(invalid, HasSubstr("seed_study.json is not shown"));
  EXPECT_THAT(invalid, HasSubstr("global.obsolete_key"));
  // Nor one whose recorded gains are not the tuning set's gains (a hand-edited file).
  tune.resize(tune.size() - 2);  // the studied config again
  ASSERT_EQ(test::RunCliCaptured(tune).code, 0);
  doc["effective_config"].erase("global.obsolete_key");
  std::ofstream(out + "/seed_study.json") << doc.dump(1);  // its keys sorted: still the same gains
  ASSERT_EQ(test::RunCliCaptured({"report", out, "--quiet"}).code, 0);
  const std::string sorted = test::ReadFile(out + "/report.md");
  EXPECT_THAT(sorted, HasSubstr("The same config tuned at seeds 1 2"));
  EXPECT_THAT(sorted, Not(HasSubstr("is not shown")));
  for (auto& g : doc["gain_sets"][0]["gains"]) g.erase("K");
  std::ofstream(out + "/seed_study.json") << doc.dump(1);
  ASSERT_EQ(test::RunCliCaptured({"report", out, "--quiet"}).code, 0);
  // (nlohmann::json sorts the keys: the study names the gains alphabetically, which is no
  // mismatch by itself.)
  EXPECT_THAT(test::ReadFile(out + "/report.md"),
              HasSubstr("is not shown: it studied another config (tuned_intsmc has the gains "
                        "alpha1, c1, c2, lambda in the study, c1, c2, alpha1, lambda, K in the "
                        "tuning)"));
}

}  // namespace
}  // namespace smctune
