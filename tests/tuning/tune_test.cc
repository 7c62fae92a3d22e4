// `smctune tune`: bad inputs, reproducibility, and a complete small run.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <fstream>
#include <nlohmann/json.hpp>

#include "smctune/config/run_config.h"
#include "smctune/config/tune_config.h"
#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/search_space.h"
#include "smctune/report/json_io.h"
#include "smctune/tuning/tune.h"
#include "smctune/objective/robust_objective.h"
#include "smctune/core/config_error.h"
#include "tests/cli_util.h"
#include "tests/sim/tolerances.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

std::string RobotConfig() { return test::ConfigPath("robot_2dof.tune.ini"); }

// A small, fast budget for the robot: 20 global evaluations, 1 local iteration; no report
// unless asked for.
std::vector<std::string> Small(const std::string& out, std::vector<std::string> extra = {},
                               bool report = false) {
  std::vector<std::string> args = {"tune",  RobotConfig(), "--out", out, "--quiet",
                                   "--set", "global.max_evaluations=20",
                                   "--set", "local.max_iterations=1",
                                   "--set", "pareto.enabled=false",
                                   // the searches as before tune.budget_growth (tested below)
                                   "--set", "tune.searches=3", "--set", "tune.budget_growth=1"};
  if (!report) args.push_back("--no-report");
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

// tune.folder: the results go below results/<plant>/ without --out (a working folder of the
// test's own), and below DIR/<plant>/ with --out for several configs.
TEST(TuneFolder, PlacesTheResultsBelowThePlantsFolder) {
  const TuneConfig config = LoadTuneConfig(RobotConfig(), {"tune.folder=study"});
  EXPECT_EQ(OutputFolder(config, "", false), "results/robot_2dof/study");
  EXPECT_EQ(OutputFolder(config, "", true), "results/robot_2dof/study");
  EXPECT_EQ(OutputFolder(config, "out", false), "out");
  EXPECT_EQ(OutputFolder(config, "out", true), "out/robot_2dof/study");
  EXPECT_EQ(OutputFolder(LoadTuneConfig(RobotConfig(), {}), "", false), "results/robot_2dof");

  const std::string cwd = test::FreshOutputDir("tune_folder");
  fs::create_directories(cwd);
  const int code = test::WaitExit(test::SpawnSmctune(
      {"tune", RobotConfig(), "--quiet", "--no-report", "--set", "tune.folder=study", "--set",
       "tune.controllers=intsmc", "--set", "global.max_evaluations=3", "--set",
       "local.max_iterations=1", "--set", "tune.searches=2", "--set", "adversarial.mode=off",
       "--set", "tune.accuracy_check=false", "--set", "pareto.enabled=false"},
      cwd + ".log", 0, cwd));
  EXPECT_EQ(code, 0) << test::ReadFile(cwd + ".log");
  EXPECT_TRUE(fs::exists(cwd + "/results/robot_2dof/study/gains.json"));
  EXPECT_FALSE(fs::exists(cwd + "/results/robot_2dof/gains.json"));
}

struct BadTune {
  std::string name;
  std::string set;
  std::string expected;
  std::string also = "";  // a second --set KEY=VALUE, if any
};
void PrintTo(const BadTune& b, std::ostream* os) { *os << b.name; }

class BadTuneInputs : public ::testing::TestWithParam<BadTune> {};

TEST_P(BadTuneInputs, ExitTwoNamingKeyValueAndRuleAndNothingWritten) {
  const auto& c = GetParam();
  const std::string out = test::FreshOutputDir("tune_bad/" + c.name);
  std::vector<std::string> args = {"tune", RobotConfig(), "--out", out, "--set", c.set};
  if (!c.also.empty()) args.insert(args.end(), {"--set", c.also});
  const auto r = test::RunCliCaptured(args);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr(c.expected));
  EXPECT_FALSE(fs::exists(out));
}

INSTANTIATE_TEST_SUITE_P(
    Tune, BadTuneInputs,
    ::testing::Values(
        BadTune{"inverted_bounds", "bounds.intsmc.lambda=30 1",
                "bounds.intsmc.lambda = 30 1 violates: lower <= upper"},
        BadTune{"equal_bounds_named_as_set", "bounds.intsmc.lambda=3 3",
                "--set: bounds.intsmc.lambda = 3 3 violates: lower < upper"},
        BadTune{"bound_outside_admissible", "bounds.intsmc.alpha1=1.0001 1.5",
                "bounds.intsmc.alpha1 = 1.0001 1.5 violates: both ends inside the admissible range"},
        BadTune{"unknown_algorithm", "global.algorithm=GN_MAGIC",
                "global.algorithm = GN_MAGIC violates: valid choices are: GN_CRS2_LM, GN_DIRECT"},
        BadTune{"unknown_exploration", "global.explore=GN_MAGIC",
                "global.explore = GN_MAGIC violates: valid choices are: none, GN_CRS2_LM"},
        BadTune{"exploration_takes_the_budget", "global.explore_fraction=1",
                "--set: global.explore_fraction = 1 violates: 0 < global.explore_fraction < 1"},
        BadTune{"exploration_for_an_unknown_controller", "global.explore_controllers=intsmc lqr",
                "--set: global.explore_controllers = intsmc lqr violates: all, or controller names "
                "(intsmc, intsmc_ns, ntsmc, pid, pid_ff, smc_bl, sta)"},
        BadTune{"loose_local_tolerance", "local.rel_tol=0.01",
                "local.rel_tol = 0.01 violates: 0 < local.rel_tol <= 1e-3"},
        BadTune{"zero_searches", "tune.searches=0",
                "tune.searches = 0 violates: a whole number in [1, 100]"},
        BadTune{"more_agreeing_than_searches", "tune.agreeing=7",
                "tune.agreeing = 7 violates: at most tune.searches = 6"},
        BadTune{"budget_shrinking", "tune.budget_growth=0.5",
                "--set: tune.budget_growth = 0.5 violates: 1 <= tune.budget_growth <= 16"},
        BadTune{"last_budget_too_large", "tune.budget_growth=16",
                "tune.budget_growth = 16 violates: global.max_evaluations x "
                "tune.budget_growth^floor((tune.searches - 1) / 2) <= 1e8",
                "tune.searches=100"},
        BadTune{"agreement_one", "tune.agreement=1",
                "tune.agreement = 1 violates: 0 < tune.agreement < 1"},
        BadTune{"work_limit_below_one", "tune.work_limit_factor=0.5",
                "tune.work_limit_factor = 0.5 violates: 0 (no work limit"},
        BadTune{"retry_not_a_boolean", "tune.retry_other_method=yes",
                "tune.retry_other_method = yes violates: valid choices are: true, false"},
        BadTune{"zero_restarts", "global.restarts=0",
                "global.restarts = 0 violates: a whole number in [1, 1000]"},
        BadTune{"zero_budget", "global.max_evaluations=0",
                "global.max_evaluations = 0 violates: a whole number in [1,"},
        BadTune{"unknown_aggregation", "tune.aggregation=median",
                "tune.aggregation = median violates: valid choices are: worst, mean, cvar"},
        BadTune{"cvar_level_one", "tune.cvar_level=1",
                "tune.cvar_level = 1 violates: 0 < tune.cvar_level < 1"},
        BadTune{"zero_threads", "tune.threads=0", "tune.threads = 0 violates: a whole number in [1,"},
        BadTune{"unknown_controller", "tune.controllers=intsmc lqr",
                "tune.controllers = intsmc lqr violates: valid choices are: intsmc, intsmc_ns, ntsmc"},
        BadTune{"base_by_set", "config.base=robot_2dof.tune.ini",
                "--set: config.base = robot_2dof.tune.ini violates: a base is named in a config "
                "file's [config] section, not by --set"},
        BadTune{"folder_not_a_name", "tune.folder=../elsewhere",
                "--set: tune.folder = ../elsewhere violates: a folder name of letters, digits, _ "
                "and - (or empty)"},
        BadTune{"uncertainty_range", "uncertainty.m2_scale=1.2 0.8",
                "uncertainty.m2_scale = 1.2 0.8 violates: lower <= upper"},
        BadTune{"uncertainty_inadmissible", "uncertainty.m2_scale=-1 1.2",
                "uncertainty.m2_scale = -1 violates: 0.1 <= uncertainty.m2_scale <= 10"},
        BadTune{"limit_text", "constraints.rms_u=lots",
                "constraints.rms_u = lots violates: published, none, or numbers >= 0"},
        BadTune{"unknown_key", "tune.budget=3", "unknown key tune.budget; valid keys in [tune]"},
        BadTune{"held_out_members", "held_out.members=1",
                "held_out.members = 1 violates: a whole number in [2, 10000]"},
        BadTune{"held_out_inadmissible", "held_out.m2_scale=-1 1",
                "held_out.m2_scale = -1 violates: 0.1 <= held_out.m2_scale <= 10"},
        BadTune{"meaningless_scale", "uncertainty.m2_scale=1e-300 1",
                "uncertainty.m2_scale = 1e-300 violates: 0.1 <= uncertainty.m2_scale <= 10"},
        BadTune{"output_grid_beyond_memory", "simulation.output_interval_s=1e-12",
                "--set: tracking, disturbance_amplitude = 10 rad/s^2, m2_scale = 1: scenario.horizon_s = 20 "
                "with simulation.output_interval_s = 1e-12 violates: 5 trajectories held at once "
                "(tune.threads = 2, plus 3 for the report) would need"},
        BadTune{"held_out_text", "held_out.tracking.q1_0=abc",
                "held_out.tracking.q1_0 = abc violates: one number, or two (lower upper)"},
        BadTune{"settling_without_band", "requirements.tracking.settling_time_s=2",
                "--set: requirements.tracking.settling_time_s = 2 needs "
                "requirements.tracking.settling_band (> 0, output unit), which is not given"},
        BadTune{"requirement_after_the_window", "requirements.tracking.max_error=0.01",
                "requirements.tracking.max_error_after_s = 1000000000 violates: at most the end of the "
                "scored window, 20 s on",
                "requirements.tracking.max_error_after_s=1e9"},
        BadTune{"member_labelled_nominal", "tune.sampling=list",
                "scenario_set.members = nominal violates: \"nominal\" is the reserved label",
                "scenario_set.members=nominal"},
        BadTune{"member_twice", "tune.sampling=list",
                "scenario_set.members = worn worn violates: each label once (\"worn\" is given "
                "twice)",
                "scenario_set.members=worn worn"},
        BadTune{"negative_requirement", "requirements.tracking.overshoot=-0.1",
                "--set: requirements.tracking.overshoot = -0.1 violates: none or a number >= 0"},
        BadTune{"held_out_unknown", "held_out.delta=0 60",
                "unknown key held_out.delta; valid keys in [held_out]"},
        BadTune{"start_missing_gain", "start.ntsmc=beta=3 K=50",
                "start.ntsmc = beta=3 K=50 violates: every gain needs a value; p_over_q has none"},
        BadTune{"start_unknown_gain", "start.ntsmc=beta=3 gamma=2",
                "violates: each word is GAIN=VALUE with GAIN one of beta, p_over_q, K (\"gamma=2\")"},
        BadTune{"start_not_a_number", "start.ntsmc=beta=x p_over_q=1.2 K=50",
                "violates: beta needs a finite number (\"beta=x\")"},
        BadTune{"pareto_factors", "pareto.factors=1.2 -1",
                "pareto.factors = 1.2 -1 violates: one or more numbers > 0"},
        BadTune{"search_local_tolerance", "search.ntsmc.local.rel_tol=1e-9",
                "unknown key search.ntsmc.local.rel_tol (local.rel_tol is shared by every "
                "controller: the tuned and published sets are compared at the local tolerances; "
                "give it in [local]); valid keys in [search.ntsmc.local] are:"},
        BadTune{"pareto_on_unreached", "pareto.on_unreached=skip",
                "pareto.on_unreached = skip violates: valid choices are: stop, continue"},
        BadTune{"pareto_measure", "pareto.measure=peak",
                "pareto.measure = peak violates: valid choices are: max_abs, rms, "
                "total_variation_per_s"},
        BadTune{"start_outside_bounds", "start.ntsmc=beta=3 p_over_q=1.2 K=1e6",
                "violates: K = 1000000 is outside bounds.ntsmc.K = ["},
        BadTune{"polish_negative", "local.polish_evaluations=-5",
                "local.polish_evaluations = -5 violates: a whole number in [0,"},
        BadTune{"polish_global_algorithm", "local.polish_algorithm=GN_CRS2_LM",
                "local.polish_algorithm = GN_CRS2_LM violates: valid choices are: LN_BOBYQA"},
        BadTune{"polish_step_zero", "local.polish_step=0",
                "local.polish_step = 0 violates: 0 < local.polish_step <= 1"},
        BadTune{"polish_starts_unknown", "local.polish_starts=all",
                "local.polish_starts = all violates: valid choices are: best, every"},
        BadTune{"constrained_polish_needs_cobyla", "local.polish_form=constrained",
                "local.polish_form = constrained violates: local.polish_algorithm = LN_COBYLA",
                "local.polish_evaluations=10"},
        BadTune{"controller_constrained_polish_needs_cobyla",
                "search.ntsmc.local.polish_form=constrained",
                "search.ntsmc.local.polish_form = constrained violates: "
                "search.ntsmc.local.polish_algorithm = LN_COBYLA",
                "search.ntsmc.local.polish_evaluations=10"},
        BadTune{"scale_unknown", "scale.ntsmc.p_over_q=log2",
                "scale.ntsmc.p_over_q = log2 violates: valid choices are: linear, log, log_excess"},
        BadTune{"hundred_kilobyte_number", "global.max_evaluations=" + std::string(100000, '1'),
                "--set: global.max_evaluations = " + std::string(60, '1') +
                    "... (100000 characters) violates: must be a number"}),
    [](const auto& param_info) { return param_info.param.name; });

// Resource rules from the config alone, before any member is built: the tuning set's size
// (2^d corners, g^d grid points overflow long before memory does) and the trajectories held at
// once (one per thread, plus the report's).
// `tune --budget N`: N global evaluations, and every other simulation budget scaled by N / the
// config's global.max_evaluations (at least 1, a budget of 0 kept), a key given with --set kept.
TEST(Budget, ScalesEverySimulationBudgetOfTheConfigAndKeepsWhatSetGives) {
  const std::string hydraulic = std::string(SMCTUNE_SOURCE_DIR) + "/configs/hydraulic_axis.tune.ini";
  const TuneConfig config = LoadTuneConfig(hydraulic, {"pareto.max_iterations=9"});
  // 250 global evaluations in the config: a factor of 0.4.
  const auto overrides = BudgetOverrides(config, 100, {"pareto.max_iterations=9"});
  EXPECT_THAT(overrides, ::testing::Contains("global.max_evaluations=100"));
  EXPECT_THAT(overrides, ::testing::Contains("local.max_iterations=16"));        // 40
  EXPECT_THAT(overrides, ::testing::Contains("local.polish_evaluations=120"));   // 300
  EXPECT_THAT(overrides, ::testing::Contains("adversarial.max_evaluations=32"));  // 80
  EXPECT_THAT(overrides, ::testing::Contains("search.ntsmc.global.max_evaluations=300"));  // 750
  for (const auto& o : overrides) {
    EXPECT_EQ(o.rfind("pareto.max_iterations=", 0), std::string::npos) << "--set keeps it";
    EXPECT_EQ(o.rfind("adversarial.refine_evaluations=", 0), std::string::npos) << "0 stays 0";
  }
  // Applied: what the run uses and the effective config it writes.
  std::vector<std::string> sets = {"pareto.max_iterations=9"};
  sets.insert(sets.end(), overrides.begin(), overrides.end());
  const TuneConfig scaled = LoadTuneConfig(hydraulic, sets);
  EXPECT_EQ(scaled.options.global.max_evaluations, 100);
  EXPECT_EQ(scaled.options.pareto.max_iterations, 9);
  EXPECT_EQ(scaled.options.adversarial.search.max_evaluations, 32);
  // Upwards too, and never below 1.
  EXPECT_THAT(BudgetOverrides(config, 2500, {}), ::testing::Contains("local.max_iterations=400"));
  EXPECT_THAT(BudgetOverrides(config, 1, {}), ::testing::Contains("local.max_iterations=1"));
  // Refused: a second way to give the budget, a budget below 1, and with --resume.
  EXPECT_THROW(BudgetOverrides(config, 100, {"global.max_evaluations=50"}), ConfigError);
  EXPECT_THROW(BudgetOverrides(config, 0, {}), ConfigError);
  const std::string out = test::FreshOutputDir("tune_budget");
  auto r = test::RunCliCaptured({"tune", RobotConfig(), "--out", out, "--budget", "0"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--budget = 0 violates: 1 <= --budget <= 1e9"));
  r = test::RunCliCaptured({"tune", "--resume", out, "--budget", "10"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--budget violates: --resume continues the stored config"));
  EXPECT_FALSE(fs::exists(out));
}

TEST(Resources, TuningSetsTooLargeAreRefusedBeforeTheyAreBuilt) {
  const struct {
    std::vector<std::string> set;
    std::string expected;
  } cases[] = {
      {{"tune.sampling=grid", "tune.grid_points=30", "uncertainty.l1_scale=0.9 1.1",
        "uncertainty.l2_scale=0.9 1.1"},
       "--set: tune.sampling = grid with tune.grid_points = 30 over 4 uncertain deviations "
       "(uncertainty.disturbance_amplitude, uncertainty.l1_scale, uncertainty.l2_scale, "
       "uncertainty.m2_scale) violates: the tuning set would have 810001 members (the nominal one "
       "included), more than 10000"},
      {{"tune.sampling=random", "tune.random_samples=10000"},
       "tune.random_samples = 10000 violates: the tuning set would have 10001 members"},
  };
  for (const auto& c : cases) {
    const std::string out = test::FreshOutputDir("tune_resources");
    std::vector<std::string> args = {"tune", RobotConfig(), "--out", out};
    for (const auto& kv : c.set) args.insert(args.end(), {"--set", kv});
    const auto r = test::RunCliCaptured(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_THAT(r.err, HasSubstr(c.expected));
    EXPECT_FALSE(fs::exists(out));
  }
  // Just inside: 1 + 9999 members load (nothing is simulated while loading).
  EXPECT_NO_THROW(LoadTuneConfig(RobotConfig(), {"tune.sampling=random", "tune.random_samples=9999"}));
  // 2^d corners for many deviations: the size is computed, never 1 << d.
  TuneConfig many = LoadTuneConfig(RobotConfig(), {});
  for (int i = 0; i < 70; ++i) many.problem.uncertainty["x" + std::to_string(i)] = {0.0, 1.0};
  EXPECT_GT(TuningSetSize(many.problem), 1e21);
}

TEST(Resources, TheMemoryEstimateCountsATrajectoryPerThreadAndTheReports) {
  // An output interval at which one trajectory takes 15 % of the limit: 1 thread + 3 report
  // copies fit (60 %), 4 threads + 3 do not (105 %).
  const TuneConfig base = LoadTuneConfig(RobotConfig(), {"tune.threads=1"});
  const auto set = BuildTuningSet(base.problem);
  const auto& member = set.front();
  const auto controller = MakeTuningController(base.problem, "intsmc");
  const double coarse = base.problem.simulation.output_interval_s;
  const double per_sample = TrajectoryBytes(*member.plants.truth, *controller,
                                            member.scenario.horizon_s, base.problem.simulation) /
                            (std::floor(member.scenario.horizon_s / coarse) + 1);
  const double interval = member.scenario.horizon_s * per_sample / (0.15 * MemoryLimitBytes());
  const std::string grid = "simulation.output_interval_s=" + FormatSignificant(interval, 17);
  EXPECT_NO_THROW(LoadTuneConfig(RobotConfig(), {"tune.threads=1", grid}));
  try {
    LoadTuneConfig(RobotConfig(), {"tune.threads=4", grid});
    ADD_FAILURE() << "4 threads accepted";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("violates: 7 trajectories held at once (tune.threads = 4, "
                                    "plus 3 for the report)"));
  }
}

// ---- Held-out set ----------------------------------------------------------------------------

TEST(HeldOut, IsDisjointFromTheTuningSetAndALatinHypercubeOfTheDeclaredRanges) {
  for (const char* file : {"robot_2dof.tune.ini", "hydraulic_axis.tune.ini"}) {
    SCOPED_TRACE(file);
    const TuneConfig c = LoadTuneConfig(test::ConfigPath(file), {});
    const auto tuning = BuildTuningSet(c.problem);
    const auto held = BuildHeldOutSet(c.problem);
    const int m = c.problem.held_out.members;
    ASSERT_EQ(held.size(), c.problem.scenario_names.size() * static_cast<std::size_t>(m));
    for (const auto& h : held) {
      for (const auto& t : tuning) EXPECT_FALSE(SameCase(h, t)) << h.label << " = " << t.label;
    }
    // Per scenario and varying range: every one of the m strata holds exactly one member.
    for (std::size_t s = 0; s < c.problem.scenario_names.size(); ++s) {
      const std::string& name = c.problem.scenario_names[s];
      std::map<std::string, std::pair<double, double>> ranges = c.problem.held_out.truth;
      int varying = 0;
      for (const auto& [k, r] : c.problem.held_out.settings.at(name)) ranges["setting:" + k] = r;
      for (const auto& [key, range] : ranges) {
        std::vector<int> hits(static_cast<std::size_t>(m), 0);
        for (int k = 0; k < m; ++k) {
          const auto& member = held[s * static_cast<std::size_t>(m) + static_cast<std::size_t>(k)];
          ASSERT_EQ(member.scenario.name, name);
          const double v = key.rfind("setting:", 0) == 0 ? member.settings.at(key.substr(8))
                                                         : member.truth.at(key);
          if (range.first == range.second) {
            EXPECT_EQ(v, range.first) << key;
            continue;
          }
          ASSERT_GE(v, range.first) << key;
          ASSERT_LT(v, range.second) << key;
          ++hits[static_cast<std::size_t>((v - range.first) / (range.second - range.first) * m)];
        }
        if (range.first == range.second) continue;
        ++varying;
        for (int h : hits) EXPECT_EQ(h, 1) << key;
      }
      EXPECT_GE(varying, 2) << name;
    }
  }
}

TEST(HeldOut, IsReproducibleAndChangesWithItsSeed) {
  const std::string path = test::ConfigPath("hydraulic_axis.tune.ini");
  const auto a = BuildHeldOutSet(LoadTuneConfig(path, {}).problem);
  const auto b = BuildHeldOutSet(LoadTuneConfig(path, {}).problem);
  const auto other = BuildHeldOutSet(LoadTuneConfig(path, {"held_out.seed=3"}).problem);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_TRUE(SameCase(a[k], b[k]));
    EXPECT_FALSE(SameCase(a[k], other[k]));
  }
}

TEST(HeldOut, RangesThatRepeatTheTuningSetAreRejected) {
  // Every range fixed at the paper's values: each held-out case would be the nominal member.
  try {
    LoadTuneConfig(RobotConfig(),
                   {"held_out.m2_scale=1", "held_out.disturbance_amplitude=10",
                    "held_out.disturbance_omega=3", "held_out.tracking.q1_0=1",
                    "held_out.tracking.q2_0=1.5", "held_out.tracking.dq1_0=0",
                    "held_out.tracking.dq2_0=0"});
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("must be disjoint from the tuning set"));
  }
}

// gains.json records a numeric key as a JSON number: every key declared numeric must hold one
// number (global.explore_controllers = intsmc was once written as 0), and the stored config of
// a run with text values set loads again as the same config.
TEST(Tune, TheEffectiveConfigStoresTextAsTextAndLoadsAgain) {
  const TuneConfig config = LoadTuneConfig(
      RobotConfig(), {"global.explore_controllers=intsmc", "global.explore=GN_ESCH",
                      "global.restarts=2", "global.explore_fraction=0.3"});
  for (const auto& e : config.effective) {
    if (!e.numeric) continue;
    char* end = nullptr;
    std::strtod(e.value.c_str(), &end);
    EXPECT_TRUE(!e.value.empty() && *end == '\0') << e.key << " = " << e.value;
  }
  TuningResult stored;
  stored.effective_config = config.effective;
  const TuneConfig again = LoadStoredTuneConfig(
      ParseTuningResult(TuningResultJson(stored), "x/gains.json"), "x/gains.json");
  EXPECT_EQ(again.options.explore_controllers, std::vector<std::string>{"intsmc"});
  EXPECT_EQ(again.options.global.explore_algorithm, "GN_ESCH");
  EXPECT_EQ(again.options.global.restarts, 2);
  EXPECT_EQ(again.options.global.explore_fraction, 0.3);
}

// [search.<controller>] replaces the default search stages for that controller alone; the keys
// it does not give follow the defaults, and only the given ones are in the effective config.
TEST(Tune, AControllersOwnSearchStagesReplaceTheDefaultsForItAlone) {
  const TuneConfig config = LoadTuneConfig(
      RobotConfig(), {"global.max_evaluations=40", "search.ntsmc.global.restarts=2",
                      "search.ntsmc.local.starts=2", "search.ntsmc.global.max_evaluations=30"});
  const TuningOptions ntsmc = config.options.For("ntsmc");
  const TuningOptions intsmc = config.options.For("intsmc");
  EXPECT_EQ(ntsmc.global.restarts, 2);
  EXPECT_EQ(ntsmc.global.candidates, 2);
  EXPECT_EQ(ntsmc.global.max_evaluations, 30);
  EXPECT_EQ(ntsmc.local.max_iterations, config.options.local.max_iterations);  // inherited
  EXPECT_EQ(intsmc.global.restarts, config.options.global.restarts);
  EXPECT_EQ(intsmc.global.max_evaluations, 40);
  EXPECT_EQ(config.options.controller_stages.count("intsmc"), 0u);
  // The seed is the tuning's, whatever the stages were read with (a seed study sets it).
  TuningOptions reseeded = config.options;
  reseeded.global.seed = 7;
  EXPECT_EQ(reseeded.For("ntsmc").global.seed, 7u);
  std::map<std::string, std::string> effective;
  for (const auto& e : config.effective) effective[e.key] = e.value;
  EXPECT_EQ(effective.at("search.ntsmc.global.restarts"), "2");
  EXPECT_EQ(effective.count("search.ntsmc.local.max_iterations"), 0u);
  EXPECT_EQ(effective.count("search.intsmc.global.restarts"), 0u);
  TuningResult stored;
  stored.effective_config = config.effective;
  const TuneConfig again = LoadStoredTuneConfig(
      ParseTuningResult(TuningResultJson(stored), "x/gains.json"), "x/gains.json");
  EXPECT_EQ(again.options.For("ntsmc").global.restarts, 2);
  EXPECT_EQ(again.options.For("intsmc").global.restarts, 1);

  // A run: the NTSMC's global stage is two CRS2 restarts sharing its 30 evaluations, the
  // INTSMC's the default 20 (its DIRECT-L exploration, then one CRS2 run).
  const std::string out = test::FreshOutputDir("tune_controller_stages");
  const auto r = test::RunCliCaptured(
      Small(out, {"search.ntsmc.global.restarts=2", "search.ntsmc.global.max_evaluations=30"}));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = ReadJson(out + "/gains.json");
  const auto crs2_runs = [](const nlohmann::json& global) {
    int n = 0;
    for (const auto& run : global.at("runs")) n += run.at("algorithm") == "GN_CRS2_LM";
    return n;
  };
  int seen = 0;
  for (const auto& g : doc.at("gain_sets")) {
    if (g.at("name") == "tuned_ntsmc") {
      ++seen;
      EXPECT_EQ(crs2_runs(g.at("global")), 2);
      EXPECT_EQ(g.at("global").at("evaluations").get<long>(), 30);
    } else if (g.at("name") == "tuned_intsmc") {
      ++seen;
      EXPECT_EQ(crs2_runs(g.at("global")), 1);
      EXPECT_EQ(g.at("global").at("evaluations").get<long>(), 20);
    }
  }
  EXPECT_EQ(seen, 2);

  // A bad value of a controller's own key is named by that key; one it inherits only once, by
  // the default key.
  const auto bad = test::RunCliCaptured(
      Small(out, {"search.ntsmc.local.starts=0", "global.restarts=x",
                  "search.ntsmc.local.max_iterations=2"}));
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("search.ntsmc.local.starts = 0 violates: a whole number in [1, 100]"),
            std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("global.restarts = x violates"), std::string::npos) << bad.err;
  EXPECT_EQ(bad.err.find("search.ntsmc.global.restarts"), std::string::npos) << bad.err;
  // A bad choice it inherits is reported once, under the default key (not once per controller).
  const auto choice = test::RunCliCaptured(
      Small(out, {"global.algorithm=FOO", "search.ntsmc.local.starts=2"}));
  EXPECT_EQ(choice.code, 2);
  EXPECT_NE(choice.err.find("--set: global.algorithm = FOO violates"), std::string::npos)
      << choice.err;
  EXPECT_EQ(choice.err.find("search."), std::string::npos) << choice.err;
  // A rule that only its own key switches on is reported, naming its keys: the constrained form
  // of [local] with the default algorithm is valid while the polish is off, not for the NTSMC's
  // own polish.
  const auto rule = test::RunCliCaptured(
      Small(out, {"local.polish_form=constrained", "search.ntsmc.local.polish_evaluations=10"}));
  EXPECT_EQ(rule.code, 2);
  EXPECT_NE(rule.err.find("search.ntsmc.local.polish_form = constrained violates: "
                          "search.ntsmc.local.polish_algorithm = LN_COBYLA"),
            std::string::npos) << rule.err;
  const auto unknown = test::RunCliCaptured(Small(out, {"search.ntsmc.global.restrats=2"}));
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.err.find("unknown key search.ntsmc.global.restrats; valid keys in "
                             "[search.ntsmc.global] are: search.ntsmc.global.algorithm"),
            std::string::npos) << unknown.err;
}

TEST(Tune, EachGainsSearchScaleIsAKeyThatDefaultsToTheControllersOwn) {
  const TuneConfig config = LoadTuneConfig(RobotConfig(), {"scale.ntsmc.p_over_q=log_excess",
                                                           "scale.ntsmc.K=linear"});
  std::map<std::string, std::string> effective;
  for (const auto& e : config.effective) effective[e.key] = e.value;
  EXPECT_EQ(effective.at("scale.ntsmc.p_over_q"), "log_excess");
  EXPECT_EQ(effective.at("scale.ntsmc.beta"), "log");       // declared log scale
  EXPECT_EQ(effective.at("scale.intsmc.alpha1"), "linear");  // declared linear
  const auto controller = MakeTuningController(config.problem, "ntsmc");
  const auto space = SearchSpace(*controller, config.problem);
  ASSERT_EQ(space.size(), 3u);  // beta, p/q, K (2nd order)
  EXPECT_TRUE(space[0].log_scale);
  EXPECT_EQ(space[0].log_origin, 0.0);
  EXPECT_TRUE(space[1].log_scale);
  EXPECT_EQ(space[1].log_origin, 1.0);  // the admissible lower bound of p/q
  EXPECT_FALSE(space[2].log_scale);
  // The default config's spaces are the controllers' declared ones.
  const TuneConfig plain = LoadTuneConfig(RobotConfig(), {});
  const auto declared = SearchSpace(*controller, plain.problem);
  for (std::size_t i = 0; i < declared.size(); ++i) {
    EXPECT_EQ(declared[i].log_scale, controller->gain_specs()[i].log_scale);
    EXPECT_EQ(declared[i].log_origin, 0.0);
  }
}

TEST(Tune, SameSeedAndAnyThreadCountGiveIdenticalResults) {
  std::vector<nlohmann::json> docs;
  for (const char* threads : {"1", "2", "2"}) {
    const std::string out = test::FreshOutputDir(std::string("tune_repro_") + threads + "_" +
                                                 std::to_string(docs.size()));
    const auto r = test::RunCliCaptured(Small(out, {std::string("tune.threads=") + threads}));
    ASSERT_EQ(r.code, 0) << r.err;
    auto doc = ReadJson(out + "/gains.json");
    // The phases of the run, one after the other: within its wall time.
    const auto& timing = doc.at("timing");
    double phases = 0;
    for (const auto& [name, seconds] : timing.at("phases_s").items()) phases += seconds.get<double>();
    EXPECT_GT(timing.at("phases_s").at("tuning").get<double>(), 0.0);
    EXPECT_LE(phases, timing.at("total_wall_time_s").get<double>() * (1 + 1e-12));
    doc.erase("timing");
    doc["effective_config"].erase("tune.threads");
    docs.push_back(doc);
  }
  EXPECT_EQ(docs[0], docs[1]) << "1 vs 2 threads";
  EXPECT_EQ(docs[1], docs[2]) << "same seed twice";
}

// The searches' global budgets come in pairs of equal budget, each pair growth x the last, so
// the first two searches are the configured ones and growth 1 is a constant budget.
TEST(SearchBudget, PairsOfEqualBudgetGrowingByTheFactor) {
  const std::vector<double> doubling = {400, 400, 800, 800, 1600, 1600};
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(SearchBudget(400, 2, k), doubling[static_cast<std::size_t>(k)]) << k;
    EXPECT_EQ(SearchBudget(400, 1, k), 400) << k;
  }
  EXPECT_EQ(SearchBudget(333, 1.5, 2), 500);  // 499.5, rounded
}

// The agreement of the searches: the lowest `agreeing` costs within the tolerance of the lowest
// (relative), in any order; fewer searches than agreeing cannot agree. Seeds: the first is the
// tuning's own, the others a prime stride apart.
TEST(SearchAgreement, TheLowestCostsMustLieWithinTheToleranceOfTheLowest) {
  const auto records = [](std::vector<double> costs) {
    std::vector<SearchRecord> r;
    for (double c : costs) r.push_back({1, 10, 10, c, c});
    return r;
  };
  EXPECT_TRUE(Agreement(records({0.5, 0.502}), 2, 0.005).reached);
  EXPECT_FALSE(Agreement(records({0.5, 0.503}), 2, 0.005).reached);
  EXPECT_NEAR(Agreement(records({0.503, 0.9, 0.5}), 2, 0.005).spread, 0.003 / 0.5, 1e-15);
  EXPECT_TRUE(Agreement(records({0.6, 0.5, 0.5001}), 2, 0.005).reached);
  EXPECT_FALSE(Agreement(records({0.6, 0.5, 0.5001}), 3, 0.005).reached);
  EXPECT_FALSE(Agreement(records({0.5}), 2, 0.005).reached);
  EXPECT_TRUE(std::isnan(Agreement(records({0.5}), 2, 0.005).spread));
  EXPECT_EQ(SearchSeed(1, 0), 1u);
  EXPECT_EQ(SearchSeed(1, 1), 7920u);
  EXPECT_EQ(SearchSeed(5, 2), 5u + 2 * 7919u);
}

// Searches until agreement: each search is the single search of its seed (the first is the
// tuning's own: its record is what tune.searches = 1 reaches), the tuned set is the lowest, the
// run stops at the first agreement, and the report says whether they agreed.
TEST(Tune, SearchesRunUntilTheLowestAgreeAndTheLowestWins) {
  const std::string multi = test::FreshOutputDir("tune_searches_multi");
  ASSERT_EQ(test::RunCliCaptured(Small(multi, {"tune.controllers=ntsmc", "tune.searches=3",
                                               "tune.budget_growth=2", "adversarial.mode=off"},
                                       true))
                .code,
            0);
  const auto doc = ReadJson(multi + "/gains.json");
  const auto& set = doc.at("gain_sets").back();
  ASSERT_EQ(set.at("name"), "tuned_ntsmc");
  const auto& searches = set.at("searches");
  const auto& runs = searches.at("runs");
  ASSERT_GE(runs.size(), 2u);
  ASSERT_LE(runs.size(), 3u);
  std::vector<SearchRecord> records;
  long evaluations = 0;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    EXPECT_EQ(runs[k].at("seed").get<unsigned>(), SearchSeed(1, static_cast<int>(k)));
    // The budgets come in pairs, doubling (tune.budget_growth = 2): 20, 20, 40.
    EXPECT_EQ(runs[k].at("budget").get<long>(), k < 2 ? 20 : 40);
    records.push_back({runs[k].at("seed").get<unsigned>(), runs[k].at("budget").get<long>(),
                       runs[k].at("evaluations").get<long>(),
                       runs[k].at("global_cost").get<double>(), runs[k].at("cost").get<double>()});
    evaluations += records.back().evaluations;
  }
  EXPECT_EQ(set.at("evaluations").get<long>(), evaluations);
  const SearchAgreement a = Agreement(records, 2, 0.005);
  EXPECT_EQ(searches.at("agreed").get<bool>(), a.reached);
  EXPECT_EQ(runs.size() < 3u, a.reached);  // stopped at the first agreement, else ran all
  const auto chosen = searches.at("chosen").get<std::size_t>();
  for (const auto& r : records) EXPECT_LE(records[chosen].cost, r.cost);
  const std::string report = test::ReadFile(multi + "/report.md");
  EXPECT_THAT(report, HasSubstr(a.reached ? "tuned_ntsmc: " + std::to_string(runs.size()) +
                                                " independent searches"
                                          : "**tuned_ntsmc: the searches did not agree**"));

  const std::string single = test::FreshOutputDir("tune_searches_single");
  ASSERT_EQ(test::RunCliCaptured(Small(single, {"tune.controllers=ntsmc", "tune.searches=1",
                                                "adversarial.mode=off"}))
                .code,
            0);
  const auto one = ReadJson(single + "/gains.json").at("gain_sets").back();
  EXPECT_FALSE(one.contains("searches"));
  EXPECT_EQ(one.at("global").at("cost").get<double>(), records[0].global_cost);
  EXPECT_EQ(one.at("evaluations").get<long>(), records[0].evaluations);
}

// The progress of the local stage stays within the budget it announces (the counter used to run
// past it: 168/128), and its line names the stage's tolerance, at which its best cost is taken.
TEST(Tune, TheLocalStageStaysWithinTheBudgetItAnnounces) {
  struct Watch : TuningObserver {
    TuningStage stage = TuningStage::kGlobal;
    std::string method;
    long budget = 0, most = 0;
    void OnStageStart(const std::string&, TuningStage s, const std::string& m, long b) override {
      stage = s;
      if (s == TuningStage::kLocal) method = m, budget = b;
    }
    void OnEvaluation(long done, double) override {
      if (stage == TuningStage::kLocal) most = std::max(most, done);
    }
  } watch;
  const TuneConfig config = LoadTuneConfig(
      RobotConfig(), {"tune.controllers=intsmc", "global.max_evaluations=20", "local.starts=2",
                      "pareto.enabled=false", "tune.searches=1",
                      "local.max_iterations=3", "adversarial.mode=off",
                      "tune.accuracy_check=false", "held_out.members=2"});
  Tune(config.problem, config.options, &watch);
  EXPECT_EQ(watch.method, "Ceres at rel_tol 1e-08");
  EXPECT_GT(watch.most, 20);
  EXPECT_LE(watch.most, watch.budget);
}

// OnBestGains comes with every evaluation that lowers the best cost seen, before its
// OnEvaluation, and its gains cost exactly that: a fresh objective on the same tuning set and at
// the global stage's settings gives the same bits for the global stage's last best. (Evaluate
// takes the gains as simulated; Encode then Cost would round-trip them through the search
// coordinates, and a last-bit change of a gain can move an adaptive integrator's steps. After
// the stages, the sensitivity's probes at the local tolerances may still lower the best seen.)
TEST(Tune, TheObserverGetsTheGainsOfEveryNewBestCost) {
  struct Watch : TuningObserver {
    bool global = false;
    double reported = HUGE_VAL;  // the best cost of the last OnEvaluation
    std::vector<double> costs;
    Gains last_global;
    double last_global_cost = HUGE_VAL;
    long out_of_order = 0;
    void OnStageStart(const std::string&, TuningStage s, const std::string&, long) override {
      global = s == TuningStage::kGlobal;
    }
    void OnStageEnd() override { global = false; }
    void OnBestGains(const Gains& gains, double best) override {
      if (!(best < reported)) ++out_of_order;
      costs.push_back(best);
      if (global) last_global = gains, last_global_cost = best;
    }
    void OnEvaluation(long, double best) override {
      if (best < reported && (costs.empty() || costs.back() != best)) ++out_of_order;
      reported = best;
    }
  } watch;
  const TuneConfig config = LoadTuneConfig(
      RobotConfig(), {"tune.controllers=intsmc", "global.max_evaluations=12", "global.explore=none",
                      "local.enabled=false", "pareto.enabled=false", "adversarial.mode=off",
                      "tune.accuracy_check=false", "held_out.members=2"});
  Tune(config.problem, config.options, &watch);
  ASSERT_GE(watch.costs.size(), 2u) << "the case must lower the best cost after its first evaluation";
  EXPECT_EQ(watch.out_of_order, 0);
  EXPECT_TRUE(std::is_sorted(watch.costs.rbegin(), watch.costs.rend()));
  EXPECT_EQ(watch.costs.back(), watch.reported);
  ASSERT_LT(watch.last_global_cost, HUGE_VAL);
  const ScenarioSet set = BuildNormalisedScenarioSet(config.problem, 1);
  const auto controller = MakeTuningController(config.problem, "intsmc");
  const RobustObjective fresh(*controller, set.members, SearchSpace(*controller, config.problem),
                              config.problem.simulation, config.problem.objective);
  EXPECT_EQ(fresh.Evaluate(watch.last_global).cost, watch.last_global_cost);
}

// simulation.method = auto: Tune chooses once (the robot at the published INTSMC gains on the
// first member is not stiff: Adams 3254 right-hand sides, BDF 1408 with the default Newton
// coefficient), integrates everything with it and records the choice.
TEST(Tune, AutoChoosesTheIntegratorOnceAndRecordsIt) {
  const TuneConfig config = LoadTuneConfig(
      test::ConfigPath("robot_2dof.tune.ini"),
      {"simulation.method=auto", "simulation.newton_coef=1e-4", "tune.controllers=intsmc",
       "global.max_evaluations=3",
       "local.enabled=false", "adversarial.mode=off", "held_out.members=2",
       "pareto.enabled=false"});
  const TuningResult result = Tune(config.problem, config.options);
  EXPECT_EQ(result.simulation_method, IntegrationMethod::kAdams);
  EXPECT_THAT(result.method_choice, HasSubstr("adams (simulation.method = auto, not stiff"));
  EXPECT_THAT(result.method_choice, HasSubstr("with the intsmc start gains"));
  ASSERT_FALSE(result.gain_sets.empty());
  EXPECT_THAT(result.gain_sets.front().accuracy.reference, HasSubstr("adams, rel_tol 1e-08"));
  const TuningResult again = ParseTuningResult(TuningResultJson(result), "gains.json");
  EXPECT_EQ(again.simulation_method, IntegrationMethod::kAdams);
  EXPECT_EQ(again.method_choice, result.method_choice);
}

// local.starts = 3 refines from the three best distinct global points: its first start is the
// single-start stage exactly, so the result can only be as good or better.
TEST(Tune, SeveralLocalStartsBeginWithTheSingleStartAndKeepTheBest) {
  std::map<std::string, nlohmann::json> tuned;
  for (const char* starts : {"1", "3"}) {
    const std::string out = test::FreshOutputDir(std::string("tune_starts_") + starts);
    const auto r = test::RunCliCaptured(Small(out, {"tune.controllers=intsmc",
                                                    "adversarial.mode=off", "tune.accuracy_check=false",
                                                    std::string("local.starts=") + starts}));
    ASSERT_EQ(r.code, 0) << r.err;
    const auto doc = ReadJson(out + "/gains.json");
    for (const auto& g : doc["gain_sets"]) {
      if (g["name"] == "tuned_intsmc") tuned[starts] = g;
    }
  }
  const auto& one = tuned.at("1");
  const auto& three = tuned.at("3");
  EXPECT_FALSE(one["local"].contains("starts"));
  ASSERT_EQ(three["local"]["starts"].size(), 3u);
  const auto& first = three["local"]["starts"][0];
  EXPECT_EQ(first["start_cost"], one["local"]["start_cost"]);
  EXPECT_EQ(first["final_cost"], one["local"]["accepted"].get<bool>() ? one["local"]["final_cost"]
                                                                      : one["local"]["start_cost"]);
  double lowest = first["final_cost"];
  for (const auto& st : three["local"]["starts"]) lowest = std::min(lowest, st["final_cost"].get<double>());
  EXPECT_EQ(three["local"]["accepted"].get<bool>() ? three["local"]["final_cost"].get<double>()
                                                   : three["local"]["start_cost"].get<double>(),
            lowest);
  EXPECT_LE(three["robust_objective"].get<double>(), one["robust_objective"].get<double>() * (1 + 1e-9));
}

// The tuned set is compared with the published one where the local stage chose it, at the local
// stage's tolerances: at a loose tuning tolerance (BDF at rel_tol 1e-3 here; docs/accuracy.md makes
// 1e-6 as loose at stiff corners) the integration error can rank them the other way, and the
// published gains used to be kept silently although the tuned ones are better.
TEST(Tune, TheTunedSetIsComparedWithThePublishedOneAtTheLocalStagesTolerances) {
  const TuneConfig config = LoadTuneConfig(
      RobotConfig(), {"tune.controllers=intsmc", "global.max_evaluations=20",
                      "local.starts=3", "local.max_iterations=3", "constraints.on=nominal",
                      "pareto.enabled=false", "adversarial.mode=off",
                      "tune.accuracy_check=false", "held_out.members=2", "simulation.method=bdf",
                      "simulation.rel_tol=1e-3", "simulation.abs_tol=1e-4"});
  const TuningResult result = Tune(config.problem, config.options);
  ASSERT_EQ(result.gain_sets.size(), 2u);
  const GainSetResult& published = result.gain_sets[0];
  const GainSetResult& tuned = result.gain_sets[1];
  ASSERT_EQ(published.name, "published_intsmc");
  ASSERT_EQ(tuned.name, "tuned_intsmc");
  // The case ranks them the wrong way at the tuning's tolerance (else it tests nothing).
  EXPECT_GE(tuned.evaluation.cost, published.evaluation.cost);
  const ScenarioSet set = BuildNormalisedScenarioSet(config.problem, 1);
  const auto controller = MakeTuningController(config.problem, "intsmc");
  const RobustObjective tight(*controller, set.members, SearchSpace(*controller, config.problem),
                              config.options.LocalSimulation(config.problem.simulation),
                              config.problem.objective);
  EXPECT_NE(tuned.gains, published.gains);
  EXPECT_LT(tight.Evaluate(tuned.gains).cost, tight.Evaluate(published.gains).cost);
}

// local.polish_evaluations: NLopt's derivative-free search from the local stage's best point on
// the true cost, recorded in gains.json and kept only where it is lower. The final costs are
// at the tuning's tolerances, the polish compares at the local stage's (100x tighter): they may
// differ by the convergence bound (tests/sim/tolerances.h) but no more.
TEST(Tune, ThePolishStartsAtTheLocalStagesBestAndNeverRaisesTheCost) {
  std::map<std::string, nlohmann::json> tuned;
  for (const char* polish : {"0", "25"}) {
    const std::string out = test::FreshOutputDir(std::string("tune_polish_") + polish);
    const auto r = test::RunCliCaptured(Small(out, {"tune.controllers=intsmc", "adversarial.mode=off",
                                                    "tune.accuracy_check=false",
                                                    std::string("local.polish_evaluations=") + polish}));
    ASSERT_EQ(r.code, 0) << r.err;
    const auto doc = ReadJson(out + "/gains.json");
    for (const auto& g : doc["gain_sets"]) {
      if (g["name"] == "tuned_intsmc") tuned[polish] = g;
    }
  }
  const auto& without = tuned.at("0");
  const auto& with = tuned.at("25");
  EXPECT_FALSE(without.contains("polish"));
  ASSERT_TRUE(with.contains("polish"));
  const auto& p = with["polish"];
  EXPECT_EQ(p["algorithm"], "LN_SBPLX");
  // Its budget, and one more where it found a lower point: the check that every run there succeeds.
  EXPECT_EQ(p["evaluations"], 25 + (p["accepted"].get<bool>() ? 1 : 0));
  const auto& local = without["local"];
  EXPECT_EQ(p["start_cost"], local["accepted"].get<bool>() ? local["final_cost"] : local["start_cost"]);
  EXPECT_LE(p["final_cost"].get<double>(), p["start_cost"].get<double>());
  EXPECT_EQ(p["accepted"].get<bool>(), p["final_cost"] < p["start_cost"]);
  EXPECT_LE(with["robust_objective"].get<double>(),
            without["robust_objective"].get<double>() * (1 + test::DefaultToleranceBound("robot_2dof", "adams")));
}

// local.polish_form = constrained: COBYLA on the constrained form from the same point, within
// its budget (plus the check of an improved point), never raising the cost, named in gains.json
// and in the report's Convergence section; and not the same search as LN_COBYLA on the
// penalised cost (local.polish_form = penalty), which starts from the same local end.
TEST(Tune, TheConstrainedPolishIsRecordedAndReportedAndIsNotThePenalisedOne) {
  std::map<std::string, nlohmann::json> polish;
  for (const std::string form : {"constrained", "penalty"}) {
    const std::string out = test::FreshOutputDir("tune_polish_" + form);
    const auto r = test::RunCliCaptured(
        Small(out, {"tune.controllers=intsmc", "adversarial.mode=off", "tune.accuracy_check=false",
                    "local.polish_evaluations=25", "local.polish_form=" + form,
                    "local.polish_algorithm=LN_COBYLA"},
              form == "constrained"));
    ASSERT_EQ(r.code, 0) << r.err;
    const auto doc = ReadJson(out + "/gains.json");
    EXPECT_EQ(doc["effective_config"]["local.polish_form"], form);
    for (const auto& g : doc["gain_sets"]) {
      if (g["name"] == "tuned_intsmc") polish[form] = g.at("polish");
    }
    ASSERT_EQ(polish.count(form), 1u) << form;
    if (form != "constrained") continue;
    const auto& p = polish[form];
    EXPECT_EQ(p["algorithm"], "LN_COBYLA (constrained form)");
    EXPECT_GE(p["evaluations"].get<long>(), 2);
    EXPECT_LE(p["evaluations"].get<long>(), 25 + 1);
    std::ifstream in(out + "/report.md");
    const std::string report((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_THAT(report, HasSubstr("- tuned_intsmc: polish by LN_COBYLA (constrained form), " +
                                  std::to_string(p["evaluations"].get<long>()) +
                                  " evaluations in all ("));
  }
  const auto& constrained = polish.at("constrained");
  const auto& penalised = polish.at("penalty");
  EXPECT_EQ(penalised["algorithm"], "LN_COBYLA");
  EXPECT_EQ(constrained["start_cost"], penalised["start_cost"]);  // the same local end
  // Different searches from it: they do not end at the same cost after the same evaluations.
  EXPECT_TRUE(constrained["final_cost"] != penalised["final_cost"] ||
              constrained["evaluations"] != penalised["evaluations"]);
}

// local.polish_starts = every: each start's end is polished (the same Ceres runs as without the
// polish, then at most polish_evaluations more each, and one to check an improved point), and
// the lowest polished end wins: here the best start's polish is accepted (the gains move).
TEST(Tune, ThePolishOfEveryStartPolishesEachEndAndKeepsTheLowest) {
  constexpr long kPolish = 60;
  std::map<long, nlohmann::json> tuned;
  for (const long polish : {0L, kPolish}) {
    const std::string out = test::FreshOutputDir("tune_polish_every_" + std::to_string(polish));
    const auto r = test::RunCliCaptured(
        Small(out, {"tune.controllers=intsmc", "adversarial.mode=off", "tune.accuracy_check=false",
                    "tune.searches=1", "local.starts=2", "local.start_separation=0.05",
                    "local.polish_starts=every",
                    "local.polish_evaluations=" + std::to_string(polish)}));
    ASSERT_EQ(r.code, 0) << r.err;
    const auto doc = ReadJson(out + "/gains.json");
    for (const auto& g : doc["gain_sets"]) {
      if (g["name"] == "tuned_intsmc") tuned[polish] = g;
    }
  }
  const auto& without = tuned.at(0)["local"]["starts"];
  const auto& with = tuned.at(kPolish)["local"]["starts"];
  ASSERT_EQ(without.size(), 2u);
  ASSERT_EQ(with.size(), 2u);
  double lowest_before = HUGE_VAL, lowest_after = HUGE_VAL;
  long polish_evaluations = 0;
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(with[k]["start_cost"], without[k]["start_cost"]) << k;
    EXPECT_LE(with[k]["final_cost"].get<double>(), without[k]["final_cost"].get<double>()) << k;
    const long extra = with[k]["evaluations"].get<long>() - without[k]["evaluations"].get<long>();
    EXPECT_GT(extra, 0) << k;
    EXPECT_LE(extra, kPolish + 1) << k;
    polish_evaluations += extra;
    lowest_before = std::min(lowest_before, without[k]["final_cost"].get<double>());
    lowest_after = std::min(lowest_after, with[k]["final_cost"].get<double>());
  }
  const auto& p = tuned.at(kPolish)["polish"];
  EXPECT_EQ(p["start_cost"].get<double>(), lowest_before);
  EXPECT_EQ(p["final_cost"].get<double>(), lowest_after);
  EXPECT_EQ(p["evaluations"].get<long>(), polish_evaluations);
  EXPECT_EQ(tuned.at(kPolish)["evaluations"].get<long>() - tuned.at(0)["evaluations"].get<long>(),
            polish_evaluations);
  ASSERT_TRUE(p["accepted"].get<bool>());  // the case this test is for
  EXPECT_LT(lowest_after, lowest_before);
  EXPECT_NE(tuned.at(kPolish)["gains"], tuned.at(0)["gains"]);
  EXPECT_LE(tuned.at(kPolish)["robust_objective"].get<double>(),
            tuned.at(0)["robust_objective"].get<double>() *
                (1 + test::DefaultToleranceBound("robot_2dof", "adams")));
}

TEST(Tune, WritesEveryGainSetWithStagesAndEffort) {
  const std::string out = test::FreshOutputDir("tune_small");
  const auto r = test::RunCliCaptured(Small(out, {}, /*report=*/true));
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
    ASSERT_EQ(g["scenario_effort"].size(), 5u);  // effort on every member
    for (const auto& member : g["scenario_effort"]) EXPECT_EQ(member.size(), 2u);  // two torques
    EXPECT_TRUE(g["limit_breaks"].is_array());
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
  // tune runs the report at the end (its content is tested in report_test).
  EXPECT_TRUE(fs::exists(out + "/report.md"));
  EXPECT_TRUE(fs::exists(out + "/held_out.csv"));
}

}  // namespace
}  // namespace smctune

namespace smctune {
namespace {

// tune --start-from FILE:SET: the search starts at the stored gains exactly (start.<controller>
// in the effective config, FormatNumber's shortest exact decimals), so one global evaluation
// already has the stored cost; a point re-decoded from log coordinates moves by ulps, which
// may change the adaptive steps: up to the integrator's rel_tol (1e-6) in the cost.
TEST(Tune, StartFromAGainsJsonBeginsAtItsGains) {
  const std::string out = test::FreshOutputDir("tune_start_from");
  const std::string stored = std::string(SMCTUNE_SOURCE_DIR) + "/results/robot_2dof/gains.json";
  const auto r = test::RunCliCaptured(
      {"tune", RobotConfig(), "--out", out, "--quiet", "--no-report", "--start-from",
       stored + ":tuned_intsmc", "--set", "tune.controllers=intsmc", "--set",
       "global.max_evaluations=1", "--set", "local.enabled=false", "--set",
       "adversarial.mode=off", "--set", "tune.accuracy_check=false", "--set",
       "pareto.enabled=false"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto from = nlohmann::ordered_json::parse(test::ReadFile(stored));  // gains in order
  const auto doc = ReadJson(out + "/gains.json");
  double stored_cost = 0;
  std::string start;
  for (const auto& g : from["gain_sets"]) {
    if (g["name"] != "tuned_intsmc") continue;
    stored_cost = g["robust_objective"].get<double>();
    for (const auto& [name, value] : g["gains"].items()) {
      start += (start.empty() ? "" : " ") + name + "=" + FormatNumber(value.get<double>());
    }
  }
  EXPECT_EQ(doc["effective_config"]["start.intsmc"], start);
  EXPECT_EQ(doc["effective_config"]["start.ntsmc"], "");
  for (const auto& g : doc["gain_sets"]) {
    if (g["name"] != "tuned_intsmc") continue;
    EXPECT_EQ(g["global"]["evaluations"], 1);
    EXPECT_NEAR(g["robust_objective"].get<double>(), stored_cost, 1e-6 * stored_cost);
  }
}

// Requirements on a plant with a known answer: y'' = w^2 (1 - y) - 2 zeta w y' (the input does not
// act, so every gain set has the same response), a unit step from rest. Overshoot
// exp(-pi zeta / sqrt(1 - zeta^2)), settling into a band and the final error have closed forms;
// the tuning set is zeta = 0.2, 0.4 (nominal), 0.6. The whole path is checked: tune config ->
// scenario set -> CVODE -> response metrics -> requirement breaks in the result.
constexpr const char* kStepPlant = R"(
[plant]
name = step_lag
summary = second-order lag answering a unit step, input unused (test plant)
order = 2
[states]
names = y v
units = m m/s
scales = 1 1
lower = -10 -10
upper = 10 10
[inputs]
names = u
units = 1
lower = -1
upper = 1
[outputs]
names = y
units = m
[parameters]
w = 2 1/s positive
[truth]
zeta = 0.4 1 positive nominal 0.4 uncertainty 0.2 0.6
[dynamics]
y = v
v = w^2*(1 - y) - 2*zeta*w*v
[chain]
y.0 = y
y.1 = v
[control]
f.y = 0
b.y.u = 1
[scenario.step]
horizon_s = 10 s positive
[reference]
y.0 = 1
y.1 = 0
y.2 = 0
[initial]
y = 0
v = 0
[preset.intsmc]
c1 = 1
c2 = 1
alpha1 = 1.01
lambda = 1
K = 0.1
[simulation]
method = adams
control_period_s = 0
rel_tol = 1e-10
abs_tol = 1e-12
)";

struct StepLag {
  double zeta, w = 2;
  double y(double t) const {
    const double wd = w * std::sqrt(1 - zeta * zeta);
    return 1 - std::exp(-zeta * w * t) *
                   (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t));
  }
  double overshoot() const {
    return std::exp(-std::acos(-1.0) * zeta / std::sqrt(1 - zeta * zeta));
  }
  // The last time |1 - y| = band, by a dense scan and bisection of the closed form.
  double settling(double band, double end) const {
    double last = 0;
    const int n = 1000000;
    for (int k = 0; k <= n; ++k) {
      if (std::abs(1 - y(end * k / n)) > band) last = end * k / n;
    }
    double lo = last, hi = last + end / n;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      (std::abs(1 - y(mid)) > band ? lo : hi) = mid;
    }
    return lo;
  }
};

TEST(Tune, RequirementsOnALinearPlantMatchTheirClosedForms) {
  const std::string dir = test::FreshOutputDir("step_lag_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir + "/step_lag.plant.ini") << kStepPlant;
  const double overshoot_limit = 0.2, settling_limit = 4.0, band = 0.02;
  std::ofstream(dir + "/step_lag.tune.ini")
      << "[plant]\nfile = step_lag.plant.ini\n[tune]\ncontrollers = intsmc\n"
         "sampling = corners\nnormalisation = none\nthreads = 1\n"
         "[constraints]\nmax_abs_u = none\nrms_u = none\ntotal_variation_per_s = none\n"
         "saturated_fraction = none\n[requirements]\nstep.overshoot = "
      << overshoot_limit << "\nstep.settling_time_s = " << settling_limit
      << "\nstep.settling_band = " << band
      << "\nstep.final_error = 1e-3\n[global]\nmax_evaluations = 4\n[local]\n"
         "max_iterations = 1\n[held_out]\nmembers = 2\n[adversarial]\nmode = off\n";
  const TuneConfig config = LoadTuneConfig(dir + "/step_lag.tune.ini", {});
  const TuningResult result = Tune(config.problem, config.options);
  ASSERT_EQ(result.members.size(), 3u);
  const GainSetResult& published = result.gain_sets.front();
  ASSERT_EQ(published.evaluation.response.size(), 3u);
  // Tolerances: the 1 ms output grid misses the overshoot peak by at most h/2, where y drops by
  // |y''| h^2 / 8 <= w^2 h^2 / 8 = 5e-7; the integration error at rel 1e-10 adds < 1e-8 (the
  // response is O(1)). The settling time is the first grid point after the crossing (<= h).
  const double h = 1e-3, grid = 4 * h * h / 8 + 1e-8;
  std::map<double, std::set<std::string>> expected_breaks;
  for (std::size_t s = 0; s < result.members.size(); ++s) {
    const StepLag lag{result.members[s].truth.at("zeta")};
    SCOPED_TRACE("zeta = " + std::to_string(lag.zeta));
    const ResponseMetrics& m = published.evaluation.response[s][0];
    EXPECT_NEAR(m.overshoot, lag.overshoot(), grid);
    const double settling = lag.settling(band, 10);
    EXPECT_GE(m.settling_time_s, settling - 1e-8);
    EXPECT_LE(m.settling_time_s, settling + h + 1e-8);
    EXPECT_NEAR(m.final_error, std::abs(1 - lag.y(10)), 1e-8);
    // What the closed form says must break (beyond the 1 % reporting tolerance).
    if (lag.overshoot() > overshoot_limit * 1.01) expected_breaks[lag.zeta].insert("overshoot");
    if (settling > settling_limit * 1.01) expected_breaks[lag.zeta].insert("settling_time_s");
    if (std::abs(1 - lag.y(10)) > 1e-3 * 1.01) expected_breaks[lag.zeta].insert("final_error");
  }
  // The light-damped members break (overshoot 0.53 and 0.25 against 0.2), the zeta = 0.6 one
  // meets every requirement.
  ASSERT_EQ(expected_breaks.size(), 2u);
  EXPECT_EQ(expected_breaks.count(0.6), 0u);
  // Every gain set sees the same response (the input does not act), so every one reports the
  // same breaks: the tuner cannot trade a requirement away.
  for (const auto& set : result.gain_sets) {
    SCOPED_TRACE(set.name);
    std::map<double, std::set<std::string>> reported;
    for (const auto& b : set.evaluation.requirement_breaks) {
      reported[result.members[static_cast<std::size_t>(b.member)].truth.at("zeta")].insert(b.limit);
    }
    EXPECT_EQ(reported, expected_breaks);
    EXPECT_GT(set.evaluation.penalty, 0);
  }
}

// The local stage survives a start point it cannot evaluate: at local.rel_tol = 1e-16 every
// simulation of the stage fails (CVODE: too much accuracy requested), Ceres ends with "Residual and
// Jacobian evaluation failed", the derivative-free fallback runs from the same start with the
// stage's budget, and the tuned gains stay the global stage's. Ceres' own log (glog) stays off
// stderr. Runs the real binary: glog writes to the process's stderr, not to a stream.
TEST(Tune, ALocalStageThatCannotEvaluateFallsBackAndStaysQuiet) {
  const std::string dir = test::FreshOutputDir("local_fallback_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir + "/step_lag.plant.ini") << kStepPlant;
  std::ofstream(dir + "/step_lag.tune.ini")
      << "[plant]\nfile = step_lag.plant.ini\n[tune]\ncontrollers = intsmc\n"
         "sampling = corners\nnormalisation = none\nthreads = 2\n"
         "[constraints]\nmax_abs_u = none\nrms_u = none\ntotal_variation_per_s = none\n"
         "saturated_fraction = none\n[global]\nmax_evaluations = 6\n[local]\n"
         "max_iterations = 1\nrel_tol = 1e-16\nabs_tol = 1e-18\n[held_out]\nmembers = 2\n"
         "[adversarial]\nmode = off\n";
  const std::string out = dir + "/out";
  const std::string command = std::string(SMCTUNE_BINARY) + " tune " + dir +
                              "/step_lag.tune.ini --no-report --quiet --out " + out + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) output += buffer;
  ASSERT_EQ(WEXITSTATUS(pclose(pipe)), 0) << output;
  EXPECT_THAT(output, ::testing::Not(HasSubstr("InitGoogleLogging")));
  EXPECT_THAT(output, ::testing::Not(HasSubstr("trust_region_minimizer")));
  const auto gains = nlohmann::json::parse(test::ReadFile(out + "/gains.json"));
  const auto& tuned = gains["gain_sets"][1];
  ASSERT_EQ(tuned["name"], "tuned_intsmc");
  const std::string message = tuned["local"]["message"];
  EXPECT_THAT(message, HasSubstr("Residual and Jacobian evaluation failed"));
  EXPECT_THAT(message, HasSubstr("then LN_SBPLX from the same start"));
  EXPECT_EQ(tuned["local"]["accepted"], false);
  // The fallback's budget is the stage's: (2n + 1) max_iterations evaluations, plus Ceres' one.
  EXPECT_LE(tuned["local"]["evaluations"].get<long>(), 2 * (2 * 5 + 1) * 1 + 2);
}

// `tune --no-report` with several configs tunes every one of them (it stopped after the first).
TEST(Tune, NoReportStillRunsEveryConfig) {
  const std::string dir = test::FreshOutputDir("no_report_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir + "/step_lag.plant.ini") << kStepPlant;
  const std::string tail = "[tune]\ncontrollers = intsmc\nsampling = corners\n"
                           "normalisation = none\n[constraints]\nmax_abs_u = none\n"
                           "rms_u = none\ntotal_variation_per_s = none\nsaturated_fraction = "
                           "none\n[global]\nmax_evaluations = 2\n[local]\nenabled = false\n"
                           "[held_out]\nmembers = 2\n[adversarial]\nmode = off\n";
  std::ofstream(dir + "/a.tune.ini") << "[plant]\nfile = step_lag.plant.ini\n" << tail;
  std::ofstream(dir + "/b.tune.ini") << "[plant]\nfile = " << test::ConfigPath("../problems/duffing.plant.ini")
                                     << "\n" << tail;
  const auto r = test::RunCliCaptured({"tune", dir + "/a.tune.ini", dir + "/b.tune.ini",
                                       "--no-report", "--quiet", "--out", dir + "/out"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir + "/out/step_lag/gains.json"));
  EXPECT_TRUE(fs::exists(dir + "/out/duffing/gains.json"));
}

// An explicit scenario list (tune.sampling = list): the nominal point, then the listed members
// in order with their labels and truth values (the rest at the nominal point's); bad lists are
// refused naming the member's key, the value and the rule.
TEST(ScenarioList, MembersAreTheNominalPointThenTheListAsGiven) {
  const std::string dir = test::FreshOutputDir("scenario_list_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir + "/step_lag.plant.ini") << kStepPlant;
  const std::string path = dir + "/list.tune.ini";
  std::ofstream(path) << "[plant]\nfile = step_lag.plant.ini\n[tune]\nsampling = list\n"
                         "normalisation = none\n[constraints]\nmax_abs_u = none\nrms_u = none\n"
                         "total_variation_per_s = none\nsaturated_fraction = none\n"
                         "[scenario_set]\nmembers = light heavy\nlight = zeta=0.2\n"
                         "heavy = zeta=0.9\n";
  const TuneConfig config = LoadTuneConfig(path, {});
  const auto members = BuildTuningSet(config.problem);
  ASSERT_EQ(members.size(), 3u);
  EXPECT_TRUE(members[0].nominal);
  EXPECT_EQ(members[0].truth.at("zeta"), 0.4);
  EXPECT_EQ(members[1].label, "step, light");
  EXPECT_EQ(members[1].truth.at("zeta"), 0.2);
  EXPECT_EQ(members[2].label, "step, heavy");
  EXPECT_EQ(members[2].truth.at("zeta"), 0.9);  // outside the uncertainty box: allowed
  // Round trip through the effective config (what gains.json stores).
  bool listed = false;
  for (const auto& e : config.effective) listed = listed || (e.key == "scenario_set.heavy" && e.value == "zeta=0.9");
  EXPECT_TRUE(listed);

  const auto refused = [&](std::vector<std::string> sets, const std::string& expected) {
    try {
      LoadTuneConfig(path, sets);
      ADD_FAILURE() << "accepted: " << expected;
    } catch (const ConfigError& e) {
      EXPECT_THAT(e.what(), HasSubstr(expected));
    }
  };
  refused({"scenario_set.light=damping=0.2"},
          "scenario_set.light sets damping, which is not a truth deviation of step_lag; valid "
          "names are: zeta");
  refused({"scenario_set.light=zeta=-1"}, "scenario_set.light: zeta = -1 violates: 0 < zeta");
  refused({"scenario_set.light=zeta=0.4"},
          "scenario_set.light repeats the nominal point (the same truth values)");
  refused({"scenario_set.heavy=zeta=0.2"},
          "scenario_set.heavy repeats scenario_set.light (the same truth values)");
  refused({"scenario_set.light=zeta:0.2"},
          "--set: scenario_set.light = zeta:0.2 violates: NAME=VALUE pairs of truth deviations");
  refused({"scenario_set.members=heavy"},
          "unknown key scenario_set.light; valid keys in [scenario_set] are: "
          "scenario_set.members, scenario_set.heavy");
  try {
    LoadTuneConfig("", {"plant.file=" + dir + "/step_lag.plant.ini", "tune.sampling=list",
                        "tune.normalisation=none", "constraints.max_abs_u=none",
                        "constraints.rms_u=none", "constraints.total_variation_per_s=none",
                        "constraints.saturated_fraction=none"});
    ADD_FAILURE() << "an empty list was accepted";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("tune.sampling = list needs members: scenario_set.members is empty"));
  }
  refused({"tune.sampling=corners"},
          "scenario_set.members = light heavy is given but tune.sampling = corners");
  refused({"scenario_set.extra=zeta=0.3"}, "unknown key scenario_set.extra");
}

// The accuracy guard on the case where BDF is silently wrong (docs/accuracy.md: |x|^(alpha-1) with
// alpha
// near 1 breaks difference-quotient Jacobians): hydraulic tracking, continuous control, gains
// c = (1, 3, 2), alpha1 = 1.05, lambda = 4, K = 8. With CVODE's default Newton coefficient
// (0.1) BDF at the default tolerances is off by about 4 % in the x RMSE and the guard flags it;
// with smctune's default (simulation.newton_coef = 1e-4) BDF passes, and so does Adams.
TEST(AccuracyGuard, FlagsBdfWithCvodesNewtonDefaultAndPassesTheDefaults) {
  struct Case {
    const char* method;
    const char* newton_coef;
    bool flagged;
  };
  for (const Case& c : {Case{"bdf", "0.1", true}, Case{"bdf", "1e-4", false},
                        Case{"adams", "0.1", false}}) {
    SCOPED_TRACE(std::string(c.method) + ", newton_coef " + c.newton_coef);
    const TuneConfig config = LoadTuneConfig(
        test::ConfigPath("hydraulic_axis.tune.ini"),
        {"scenario.names=tracking", "uncertainty.delta=60", "tune.controllers=intsmc",
         std::string("simulation.method=") + c.method, "simulation.control_period_s=0",
         "simulation.rel_tol=1e-6", "simulation.abs_tol=1e-8",
         std::string("simulation.newton_coef=") + c.newton_coef});
    const auto members = BuildTuningSet(config.problem);
    ASSERT_EQ(members.size(), 1u);
    const auto controller = MakeTuningController(config.problem, "intsmc");
    Gains gains(6);
    gains << 1, 3, 2, 1.05, 4, 8;
    RobustObjective objective(*controller, members, SearchSpace(*controller, config.problem),
                              config.problem.simulation, config.problem.objective);
    GainSetResult set;
    set.name = "case";
    set.controller = "intsmc";
    set.gains = gains;
    set.evaluation = objective.Evaluate(gains);
    ASSERT_TRUE(set.evaluation.ok);
    const AccuracyCheck check = CheckAccuracy(config.problem, config.options, members, set);
    ASSERT_TRUE(check.run);
    EXPECT_EQ(check.flagged, c.flagged) << check.note;
    if (c.flagged) {
      EXPECT_GT(check.max_relative_difference, 0.02);  // measured 0.042
      EXPECT_THAT(check.note, HasSubstr("differs by"));
    } else {
      EXPECT_LT(check.max_relative_difference, config.options.accuracy_bound);
    }
  }
}

// A plant file's [scenario_set] is the tune config's default list: the coupled tanks tune on
// nominal, worn and clogged; tune.sampling = corners still samples the box instead.
TEST(ScenarioList, APlantFilesListIsTheDefault) {
  const TuneConfig config = LoadTuneConfig(test::ConfigPath("coupled_tanks.tune.ini"), {});
  EXPECT_EQ(config.problem.sampling, Sampling::kList);
  const auto members = BuildTuningSet(config.problem);
  ASSERT_EQ(members.size(), 3u);
  EXPECT_EQ(members[0].label, "tracking, nominal");
  EXPECT_EQ(members[1].label, "tracking, worn");
  EXPECT_EQ(members[1].truth.at("pump_scale"), 0.85);
  EXPECT_EQ(members[1].truth.at("leak"), 3e-6);
  EXPECT_EQ(members[2].label, "tracking, clogged");
  const TuneConfig corners =
      LoadTuneConfig(test::ConfigPath("coupled_tanks.tune.ini"), {"tune.sampling=corners"});
  EXPECT_EQ(BuildTuningSet(corners.problem).size(), 1u + 8u);  // nominal + 2^3 corners
}

}  // namespace
}  // namespace smctune
