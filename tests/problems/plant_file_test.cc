// Plant files: the seed plants as files reproduce the compiled plants, check-plant, every
// bad-file case (message, exit code, nothing written), and tune + report on a plant file.

#include "smctune/problems/plant_check.h"
#include "smctune/problems/plant_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include "smctune/config/run_config.h"
#include "smctune/config/tune_config.h"
#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/search_space.h"
#include "smctune/core/config_error.h"
#include "smctune/sim/simulate.h"
#include "tests/cli_util.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

std::string Problem(const std::string& file) {
  return std::string(SMCTUNE_SOURCE_DIR) + "/problems/" + file;
}

// ---- Equivalence with the compiled plants -------------------------------------------------------

struct Equivalence {
  std::string plant, file, controller, scenario;
};
void PrintTo(const Equivalence& e, std::ostream* os) {
  *os << e.plant << "_" << e.controller << "_" << e.scenario;
}

class SeedPlantFiles : public ::testing::TestWithParam<Equivalence> {};

// The plant file and the C++ plant are the same equations written twice, evaluated in a
// different order (rounding differs in the last bits). Both runs use tight CVODE tolerances
// (rel 1e-10, abs 1e-12): each is then within a few 1e-9 of the exact trajectory (the
// convergence study of tests/sim/convergence_test.cc measures global errors of about 10x the
// tolerance for these cases), so every signal must agree to 1e-7 of its RMS, which leaves a
// factor 10 for the error amplification of the switching laws. At the default 1e-6 the two
// differ by up to ~2e-5 of the RMS (the adaptive steps are chosen differently), as the
// convergence study predicts for independent implementations.
TEST_P(SeedPlantFiles, ReproduceTheCompiledPlantsTrajectories) {
  const auto& c = GetParam();
  const std::vector<std::string> common = {"controller.name=" + c.controller,
                                           "scenario.name=" + c.scenario,
                                           "simulation.rel_tol=1e-10", "simulation.abs_tol=1e-12"};
  auto with = [&](std::vector<std::string> extra) {
    extra.insert(extra.end(), common.begin(), common.end());
    return extra;
  };
  const RunConfig compiled = LoadRunConfig("", with({"plant.name=" + c.plant}));
  const RunConfig file = LoadRunConfig("", with({"plant.file=" + Problem(c.file)}));
  const SimulationResult a = test::SimulateRun(compiled);
  const SimulationResult b = test::SimulateRun(file);
  ASSERT_TRUE(a.ok()) << a.message;
  ASSERT_TRUE(b.ok()) << b.message;
  ASSERT_EQ(a.trajectory.num_samples(), b.trajectory.num_samples());
  auto compare = [](const Eigen::MatrixXd& x, const Eigen::MatrixXd& y, const char* what) {
    ASSERT_EQ(x.cols(), y.cols());
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
      const double rms = std::sqrt(x.col(j).squaredNorm() / static_cast<double>(x.rows()));
      const double diff = (x.col(j) - y.col(j)).cwiseAbs().maxCoeff();
      EXPECT_LE(diff, 1e-7 * rms + 1e-300) << what << " column " << j;
    }
  };
  compare(a.trajectory.states, b.trajectory.states, "states");
  compare(a.trajectory.reference, b.trajectory.reference, "reference");
  compare(a.trajectory.errors, b.trajectory.errors, "errors");
  compare(a.trajectory.inputs, b.trajectory.inputs, "inputs");
  compare(a.trajectory.sliding, b.trajectory.sliding, "sliding");
}

INSTANTIATE_TEST_SUITE_P(
    PlantFiles, SeedPlantFiles,
    ::testing::Values(
        Equivalence{"robot_2dof", "robot_2dof.plant.ini", "intsmc", "tracking"},
        Equivalence{"robot_2dof", "robot_2dof.plant.ini", "ntsmc", "tracking"},
        Equivalence{"hydraulic_axis", "hydraulic_axis.plant.ini", "intsmc", "tracking"},
        Equivalence{"hydraulic_axis", "hydraulic_axis.plant.ini", "ntsmc", "tracking"},
        Equivalence{"hydraulic_axis", "hydraulic_axis.plant.ini", "intsmc", "regulation"},
        Equivalence{"hydraulic_axis", "hydraulic_axis.plant.ini", "ntsmc", "regulation"}),
    [](const auto& param_info) {
      const auto& p = param_info.param;
      return p.plant + "_" + p.controller + "_" + p.scenario;
    });

// The same model on many threads at once (the tuner's use): instances are re-entrant.
TEST(DeclarativePlant, IsReentrantAcrossThreads) {
  for (const char* code : {"interpreted", "native"}) {
    const RunConfig run = LoadRunConfig("", {"plant.file=" + Problem("robot_2dof.plant.ini"),
                                             "plant.code=" + std::string(code),
                                             "controller.name=intsmc"});
    const SimulationResult reference = test::SimulateRun(run);
    std::vector<SimulationResult> results(4);
    std::vector<std::thread> threads;
    for (auto& r : results) threads.emplace_back([&] { r = test::SimulateRun(run); });
    for (auto& t : threads) t.join();
    for (const auto& r : results) {
      ASSERT_TRUE(r.ok());
      EXPECT_EQ(r.trajectory.states, reference.trajectory.states) << code;
    }
  }
}

// Native code that cannot be built (here: no compiler) leaves the model interpreted, with the
// reason (LoadPlantFile prints it as a warning), and the model works as before.
TEST(PlantFiles, NativeCodeWithoutACompilerFallsBackToTheInterpreter) {
  PlantFileOptions options;
  options.code = PlantCode::kNative;
  options.native.compiler = "/nonexistent/c++";
  options.native.cache_dir = test::FreshOutputDir("native_without_compiler");  // empty: compile
  const auto model = ParsePlantFile(ReadIniText(Problem("duffing.plant.ini")), options);
  EXPECT_FALSE(model->native());
  EXPECT_THAT(model->native_note, HasSubstr("cannot run the C++ compiler '/nonexistent/c++'"));
  const PlantEntry entry = MakeDeclarativeEntry(model);
  const auto plant = entry.make_plant(DefaultValues(entry.params), DefaultValues(entry.truth));
  Eigen::VectorXd xdot(plant->num_states());
  plant->CalcDerivatives(0.0, Eigen::VectorXd::Zero(plant->num_states()),
                         Eigen::VectorXd::Zero(plant->num_inputs()), xdot);
  EXPECT_TRUE(xdot.allFinite());
}

// ---- check-plant ---------------------------------------------------------------------------------

TEST(CheckPlant, PassesOnEveryShippedPlantFile) {
  for (const auto& file : test::ShippedPlantFiles()) {
    const auto r = test::RunCliCaptured({"check-plant", Problem(file)});
    EXPECT_EQ(r.code, 0) << file << "\n" << r.out << r.err;
    EXPECT_THAT(r.out, HasSubstr("plant file OK")) << file;
    EXPECT_THAT(r.out, HasSubstr("| d/dt ")) << file;
  }
}

// A small valid plant (a damped mass on a spring) that the cases below break one way each.
const char* const kSpring = R"([plant]
name = spring
order = 2
[states]
names = x v
units = m m/s
[inputs]
names = F
units = N
lower = -10
upper = 10
[outputs]
names = x
units = m
[parameters]
m = 1 kg positive
c = 0.5 N*s/m
k = 2 N/m
[truth]
m_scale = 1 1 positive nominal 1 uncertainty 0.9 1.1
[dynamics]
x = v
v = (F - c*v - k*x)/(m*m_scale)
[chain]
x.0 = x
x.1 = v
[control]
f.x = -(c*v + k*x)/m
b.x.F = 1/m
[scenario.step]
horizon_s = 5 s
x_0 = 0.1 m
[reference]
x.0 = 0
x.1 = 0
x.2 = 0
[initial]
x = x_0
v = 0
[preset.intsmc]
c1 = 1
c2 = 1
alpha1 = 1.01
lambda = 5
K = 2
)";

std::string WritePlant(const std::string& name, const std::string& text) {
  const std::string dir = test::FreshOutputDir("plant_files/" + name);
  fs::create_directories(dir);
  const std::string path = dir + "/" + name + ".plant.ini";
  std::ofstream(path) << text;
  return path;
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// The line of the first occurrence of `text` in kSpring (1-based).
int LineOf(const std::string& text) {
  const std::string s = kSpring;
  return 1 + static_cast<int>(std::count(s.begin(), s.begin() + static_cast<long>(s.find(text)), '\n'));
}

TEST(CheckPlant, TheValidExampleIsValidAndTunable) {
  const auto r = test::RunCliCaptured({"check-plant", WritePlant("spring_ok", kSpring)});
  EXPECT_EQ(r.code, 0) << r.out << r.err;
}

struct BadPlant {
  std::string name, from, to;
  std::vector<std::string> expected;  // substrings of the message
};
void PrintTo(const BadPlant& b, std::ostream* os) { *os << b.name; }

class BadPlantFiles : public ::testing::TestWithParam<BadPlant> {};

TEST_P(BadPlantFiles, ExitTwoWithFileLineKeyAndRuleAndNothingWritten) {
  const auto& c = GetParam();
  const std::string path = WritePlant(c.name, Replace(kSpring, c.from, c.to));
  const auto check = test::RunCliCaptured({"check-plant", path});
  EXPECT_EQ(check.code, 2) << check.out << check.err;
  for (const auto& e : c.expected) EXPECT_THAT(check.err, HasSubstr(e)) << check.err;
  // The same file in a simulate config: exit 2, nothing written.
  const std::string out = test::FreshOutputDir("plant_files_out/" + c.name);
  const std::string config = path + ".simulate.ini";
  std::ofstream(config) << "[plant]\nfile = " << c.name << ".plant.ini\n[controller]\nname = intsmc\n";
  const auto sim = test::RunCliCaptured({"simulate", config, "--out", out});
  EXPECT_EQ(sim.code, 2) << sim.err;
  EXPECT_THAT(sim.err, HasSubstr(config + ": plant.file = " + c.name + ".plant.ini: "));
  EXPECT_FALSE(fs::exists(out));
}

INSTANTIATE_TEST_SUITE_P(
    PlantFiles, BadPlantFiles,
    ::testing::Values(
        BadPlant{"syntax", "v = (F - c*v - k*x)/(m*m_scale)", "v = (F - c*v - k*x))/(m*m_scale)",
                 {".plant.ini:" + std::to_string(LineOf("v = (F - c*v")) + ": dynamics.v = (F - c*v - k*x))/(m*m_scale): syntax error",
                  "at position 16\n    (F - c*v - k*x))/(m*m_scale)\n                   ^"}},
        BadPlant{"unknown_symbol", "v = (F - c*v - k*x)/(m*m_scale)", "v = (F - c*v - kk*x)/(m*m_scale)",
                 {"dynamics.v = (F - c*v - kk*x)/(m*m_scale): unknown symbol 'kk' at position 12",
                  "declared symbols here: t, x, v, F, F_sign, m, c, k, m_scale"}},
        BadPlant{"input_in_chain", "x.1 = v", "x.1 = v + F",
                 {"chain.x.1 = v + F: symbol 'F' is not available in this section",
                  "declared symbols here: t, x, v, m, c, k, m_scale"}},
        BadPlant{"units_count", "units = m m/s", "units = m",
                 {"states.units = m violates: one unit per name (2 names in states.names)"}},
        BadPlant{"outputs_count", "names = x\nunits = m\n[parameters]", "names = x v\nunits = m m/s\n[parameters]",
                 {"outputs.names = x v violates: one tracked output per input (1 inputs)"}},
        BadPlant{"order_too_high", "order = 2", "order = 3",
                 {"chain.x.2 is missing", "reference.x.3 is missing"}},
        BadPlant{"chain_beyond_order", "x.1 = v\n[control]", "x.1 = v\nx.2 = 0\n[control]",
                 {"chain.x.2 does not match plant.order = 2: [chain] holds k = 0..1 for each output"}},
        BadPlant{"b_zero", "b.x.F = 1/m", "b.x.F = 0*m",
                 {"scenario step: at the initial state (input signs 1) [control] B is singular (b = 0)"}},
        BadPlant{"f_not_finite", "f.x = -(c*v + k*x)/m", "f.x = -(c*v + k*x)/(x - 0.1 + v)",
                 {"scenario step: at the initial state (input signs 1) [control] f or B is not finite"}},
        BadPlant{"missing_dynamics", "v = (F - c*v - k*x)/(m*m_scale)\n", "",
                 {"dynamics.v is missing (an expression is required)"}},
        BadPlant{"unknown_section", "[chain]", "[chains]",
                 {"chains.x.0 is in an unknown section [chains]", "chain.x.0 is missing"}},
        BadPlant{"reserved_name", "k = 2 N/m", "sin = 2 N/m",
                 {"[parameters]: 'sin' is reserved"}},
        BadPlant{"bad_parameter", "c = 0.5 N*s/m", "c = fast N*s/m",
                 {"parameters.c = fast N*s/m violates: a finite value first"}},
        BadPlant{"limits_order", "[chain]", "[limits]\nx = 0.1 -0.1\n[chain]",
                 {"limits.x = 0.1 -0.1 violates: two numbers lower < upper in the state's unit (m"}},
        BadPlant{"limits_unit", "[chain]", "[limits]\nx = -1 1 mm\n[chain]",
                 {"limits.x = -1 1 mm violates: two numbers lower < upper"}},
        BadPlant{"limits_unknown_state", "[chain]", "[limits]\ny = -1 1\n[chain]",
                 {"limits.y is not a key this plant declares"}},
        BadPlant{"scenario_set_unknown_truth", "[preset.intsmc]",
                 "[scenario_set]\nmembers = heavy\nheavy = mass=2\n[preset.intsmc]",
                 {"scenario_set.heavy = mass=2 violates: NAME=VALUE pairs of [truth] deviations; "
                  "\"mass=2\" is not one"}},
        BadPlant{"scenario_set_missing_member", "[preset.intsmc]",
                 "[scenario_set]\nmembers = heavy\n[preset.intsmc]",
                 {"scenario_set.heavy is missing (scenario_set.members lists heavy)"}},
        BadPlant{"scale_uncertainty_meaningless", "m_scale = 1 1 positive nominal 1 uncertainty 0.9 1.1",
                 "m_scale = 1 1 positive nominal 1 uncertainty 1e-300 1.1",
                 {"truth.m_scale: uncertainty lo = 1e-300 violates: 0.1 <= uncertainty lo <= 10 (a "
                  "dimensionless positive deviation with nominal 1 is a scale factor"}},
        BadPlant{"range_outside", "m_scale = 1 1 positive nominal 1 uncertainty 0.9 1.1",
                 "m_scale = 1 1 positive range 0.5 2 nominal 1 uncertainty 0.9 1.1 held_out 0.4 1.1",
                 {"truth.m_scale: held_out lo = 0.4 violates: 0.5 <= held_out lo <= 2"}},
        BadPlant{"range_reversed", "k = 2 N/m", "k = 2 N/m range 3 1",
                 {"parameters.k = 2 N/m range 3 1 violates: range needs two numbers lo < hi"}},
        BadPlant{"name_too_long", "k = 2 N/m", "k" + std::string(100, 'k') + " = 2 N/m",
                 {"violates: the name must be an identifier [A-Za-z_][A-Za-z0-9_]* of at most 100 "
                  "characters"}},
        BadPlant{"no_scenario", "[scenario.step]\nhorizon_s = 5 s\nx_0 = 0.1 m", "",
                 {"no scenario: declare at least one [scenario.NAME] section"}}),
    [](const auto& param_info) { return param_info.param.name; });

// A scale factor set to a meaningless value in a config is refused with the rule before any run
// (it used to end in a solver failure at t ~ 1e-22 s); a plant-file range widens the rule.
TEST(PlantFiles, MeaninglessScaleFactorsAreRefusedWithTheRule) {
  const std::string path = WritePlant("scale_rule", kSpring);
  const std::string config = path + ".simulate.ini";
  std::ofstream(config) << "[plant]\nfile = scale_rule.plant.ini\n[controller]\nname = intsmc\n";
  const std::string out = test::FreshOutputDir("plant_files_out/scale_rule");
  for (const char* value : {"1e-300", "0.05", "11", "1e+300"}) {
    const auto r = test::RunCliCaptured(
        {"simulate", config, "--set", std::string("scenario.m_scale=") + value, "--out", out});
    EXPECT_EQ(r.code, 2) << value << r.err;
    EXPECT_THAT(r.err, HasSubstr(std::string("--set: scenario.m_scale = ") + value +
                                 " violates: 0.1 <= scenario.m_scale <= 10"));
    EXPECT_FALSE(fs::exists(out));
  }
  const std::string wide = WritePlant(
      "scale_wide", Replace(kSpring, "m_scale = 1 1 positive", "m_scale = 1 1 positive range 0.01 100"));
  const std::string wide_config = wide + ".simulate.ini";
  std::ofstream(wide_config) << "[plant]\nfile = scale_wide.plant.ini\n[controller]\nname = intsmc\n";
  const auto ok = test::RunCliCaptured(
      {"simulate", wide_config, "--set", "scenario.m_scale=0.05", "--out", out, "--quiet"});
  EXPECT_EQ(ok.code, 0) << ok.err;
}

// [limits]: a run fails when a state leaves its failure region, with one message naming the
// state, the value, the limits and the time: the first output-grid point outside, within one
// grid step after the crossing of the closed-form free response.
TEST(PlantFiles, LeavingTheFailureRegionEndsTheRunWithTheStateLimitAndTime) {
  // x(0) = 0.1 m and the spring pulls it back through 0 toward -0.1: a lower limit of -0.05 m
  // is crossed on the first swing unless the controller holds x; with F limited to 1e-9 N it
  // cannot.
  std::string text = Replace(kSpring, "lower = -10\nupper = 10", "lower = -1e-9\nupper = 1e-9");
  text = Replace(text, "[chain]", "[limits]\nx = -0.05 inf m\n[chain]");
  const std::string path = WritePlant("spring_limits", text);
  const RunConfig run = LoadRunConfig("", {"plant.file=" + path, "controller.name=intsmc"});
  const SimulationResult r = SimulateRun(run);
  ASSERT_EQ(r.status, SimulationStatus::kStateLimit) << r.message;
  EXPECT_THAT(r.message, HasSubstr("x = -0.05"));
  EXPECT_THAT(r.message, HasSubstr(" m left its limits [-0.05, inf] m at t = "));
  // The free response x = 0.1 e^(-a t)(cos wd t + a/wd sin wd t), a = c/2m, wd = sqrt(k/m - a^2),
  // crosses -0.05 at t*; the run stops at the first grid point after it (1 ms grid).
  const double a = 0.25, wd = std::sqrt(2 - a * a);
  const auto x = [&](double t) {
    return 0.1 * std::exp(-a * t) * (std::cos(wd * t) + a / wd * std::sin(wd * t));
  };
  double lo = 0.5, hi = std::acos(-1.0) / wd;  // x falls monotonically to its first minimum
  ASSERT_LT(x(hi), -0.05);
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (x(mid) > -0.05 ? lo : hi) = mid;
  }
  // Slack: the integration error (rel 1e-6 on x ~ 0.05 m) over |x'| ~ 0.1 m/s, < 1e-5 s.
  EXPECT_GE(r.t_reached, lo - 1e-5);
  EXPECT_LE(r.t_reached, lo + 1e-3 + 1e-5);
  // check-plant accepts the file (the limits are not a defect).
  EXPECT_EQ(test::RunCliCaptured({"check-plant", path}).code, 0);
}

// A division by zero in [dynamics] is named as such (it was reported as "f, B finite"): the
// section, the expression's state and its value.
TEST(CheckPlant, NamesTheSectionThatIsNotFinite) {
  const std::string text = Replace(kSpring, "v = (F - c*v - k*x)/(m*m_scale)",
                                   "v = (F - c*v - k*x)/(m*m_scale*(x < 0.5))");
  const auto r = test::RunCliCaptured({"check-plant", WritePlant("spring_div0", text)});
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("| [dynamics], [chain], f, B finite; B non-singular | "));
  EXPECT_THAT(r.out, ::testing::ContainsRegex("dynamics\\.v = -?(inf|nan) at t = "));
}

// A chain form that does not match the truth model is found (exit 1) and located.
TEST(CheckPlant, FindsAChainFormThatDisagreesWithTheDynamics) {
  const std::string wrong_f = Replace(kSpring, "f.x = -(c*v + k*x)/m", "f.x = -(k*x)/m");
  const auto r = test::RunCliCaptured({"check-plant", WritePlant("spring_wrong_f", wrong_f)});
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("| d/dt x^(1) = f + B u [control] | "));
  EXPECT_THAT(r.out, HasSubstr("FAIL"));
  EXPECT_THAT(r.out, HasSubstr("plant file FAILS the checks above"));
  const std::string wrong_reference =
      Replace(kSpring, "x.0 = 0\nx.1 = 0", "x.0 = 0.1*sin(t)\nx.1 = 0.1*cos(2*t)");
  const auto s = test::RunCliCaptured({"check-plant", WritePlant("spring_wrong_ref", wrong_reference)});
  EXPECT_EQ(s.code, 1) << s.out;
  EXPECT_THAT(s.out, HasSubstr("| step: d/dt x_d^(0) = [reference] x.1 | "));
}

// ---- tune and report on a plant file -------------------------------------------------------------

TEST(PlantFiles, TuneAndReportAcceptAPlantFile) {
  const std::string path = WritePlant("spring_tune", kSpring);
  const std::string out = test::FreshOutputDir("plant_files_tune");
  const auto r = test::RunCliCaptured(
      {"tune", test::ConfigPath("duffing.tune.ini"), "--set", "plant.file=" + path, "--out", out,
       "--quiet", "--set", "global.max_evaluations=10", "--set", "local.max_iterations=1",
       "--set", "held_out.members=3", "--set", "tune.searches=3", "--set", "tune.budget_growth=1"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string json = test::ReadFile(out + "/gains.json");
  EXPECT_THAT(json, HasSubstr("\"plant\": \"spring\""));
  // Recorded relative to the gains.json's folder: valid from any working folder, and in another
  // clone.
  EXPECT_THAT(json, HasSubstr("\"plant.file\": \"" +
                                  fs::absolute(path).lexically_normal().lexically_relative(
                                      fs::absolute(out).lexically_normal()).generic_string() +
                                  "\""));
  EXPECT_THAT(test::ReadFile(out + "/report.md"), HasSubstr("# smctune report — spring"));
}

TEST(PlantFiles, NameAndFileMustAgree) {
  const std::string config = test::ConfigPath("robot_2dof_intsmc_tracking.ini");
  const auto r = test::RunCliCaptured(
      {"simulate", config, "--set", "plant.file=" + Problem("duffing.plant.ini")});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("plant.name = robot_2dof violates: the plant file"));
  const auto missing =
      test::RunCliCaptured({"simulate", config, "--set", "plant.file=/nonexistent.plant.ini"});
  EXPECT_EQ(missing.code, 2);
  EXPECT_THAT(missing.err, HasSubstr("plant.file = /nonexistent.plant.ini: cannot read"));
}

}  // namespace
}  // namespace smctune

namespace smctune {
namespace {

// validate on a plant file: its presets on its scenarios against its [published] RMSEs; the
// seed plant's file reproduces the compiled validate table (same runs, 1e-6 tolerances: the
// RMSEs agree to ~1e-5 relative, the level the convergence study gives for rel_tol 1e-6).
TEST(PlantFiles, ValidateComparesPresetsWithThePublishedRmse) {
  const std::string out = test::FreshOutputDir("plant_files_validate");
  const auto r = test::RunCliCaptured(
      {"validate", "--plant-file", Problem("hydraulic_axis.plant.ini"), "--out", out});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("| intsmc | tracking | e_x_p (m) | 0.0236 | 0.01895 | 0.80 |"));
  EXPECT_THAT(r.out, HasSubstr("| ntsmc | regulation | e_x_p (m) | 0.11 | 0.1666 | 1.51 |"));
  EXPECT_THAT(r.out, HasSubstr("| intsmc | regulation | de_x_p (m/s) | — |"));
  EXPECT_TRUE(fs::exists(out + "/validate.csv"));
  const auto bad = test::RunCliCaptured({"validate", "--plant-file", "/nonexistent.plant.ini"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("--plant-file = /nonexistent.plant.ini: cannot read"));
}

}  // namespace
}  // namespace smctune
