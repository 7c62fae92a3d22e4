// The command line: successful runs, and every class of bad input (exit code 2, a message naming
// the key, the value and the rule, nothing written).

#include "smctune/cli/cli.h"
#include "smctune/config/run_config.h"
#include "smctune/config/tune_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "smctune/core/config_error.h"
#include "tests/cli_util.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string WriteConfig(const std::string& name, const std::string& text) {
  const std::string dir = test::FreshOutputDir("cli_configs/" + name);
  fs::create_directories(dir);
  const std::string path = dir + "/config.ini";
  std::ofstream(path) << text;
  return path;
}

const char* const kRobot = "[plant]\nname = robot_2dof\n[controller]\nname = intsmc\n";
const char* const kHydraulic = "[plant]\nname = hydraulic_axis\n[controller]\nname = intsmc\n";

TEST(Cli, SimulateWritesTrajectoryAndSummary) {
  const std::string out = test::FreshOutputDir("cli_simulate_ok");
  const auto r = test::RunCliCaptured({"simulate", test::ConfigPath("robot_2dof_ntsmc_tracking.ini"),
                                       "--out", out, "--set", "scenario.horizon_s=2",
                                       "--set", "metrics.window_end_s=2"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("robot_2dof / ntsmc / tracking: ok"));
  EXPECT_THAT(ReadAll(out + "/trajectory.csv"), HasSubstr("t_s,q1_rad"));
  const std::string summary = ReadAll(out + "/summary.json");
  EXPECT_THAT(summary, HasSubstr("\"status\": \"ok\""));
  EXPECT_THAT(summary, HasSubstr("\"scenario.horizon_s\": 2"));
  EXPECT_THAT(summary, HasSubstr("\"e_q1\""));
  EXPECT_THAT(summary, HasSubstr("\"wall_time_s\""));
}

// simulate --check confirms a run at its default settings, and flags BDF under the hydraulic
// axis's 1 kHz hold at the default tolerances, which it checks without being asked: there the
// position error's RMSE is 0.66 % off the tight Adams reference (bound 0.1 %).
TEST(Cli, SimulateCheckConfirmsTheDefaultAndFlagsBdfUnderAHold) {
  const std::string out = test::FreshOutputDir("cli_simulate_check");
  const std::string config = test::ConfigPath("hydraulic_axis_intsmc_tracking.ini");
  const auto ok = test::RunCliCaptured({"simulate", config, "--check", "--out", out});
  ASSERT_EQ(ok.code, 0) << ok.err;
  EXPECT_THAT(ok.out, HasSubstr("accuracy check: largest relative difference"));
  EXPECT_THAT(ok.out, HasSubstr("): confirmed"));
  EXPECT_THAT(ReadAll(out + "/summary.json"), HasSubstr("\"flagged\": false"));
  const auto bdf = test::RunCliCaptured(
      {"simulate", config, "--out", out, "--set", "simulation.method=bdf", "--set",
       "controller.preset=none", "--set", "controller.c1=1", "--set", "controller.c2=3", "--set",
       "controller.c3=2", "--set", "controller.alpha1=1.05", "--set", "controller.lambda=4",
       "--set", "controller.K=8"});
  ASSERT_EQ(bdf.code, 0) << bdf.err;
  EXPECT_THAT(bdf.out, HasSubstr("(RMSE of e_x_p, against adams"));
  EXPECT_THAT(bdf.out, HasSubstr("NOT confirmed"));
  EXPECT_THAT(bdf.err, HasSubstr("warning: the accuracy check does not confirm this run"));
  EXPECT_THAT(ReadAll(out + "/summary.json"), HasSubstr("\"flagged\": true"));
}

// The command line wins over the file (pinned: Boost.PO keeps the first stored value, so the
// loader must apply --set after the file).
TEST(Cli, SetOverridesTheConfigFile) {
  const RunConfig file_only =
      LoadRunConfig(test::ConfigPath("hydraulic_axis_intsmc_tracking.ini"), {});
  EXPECT_EQ(file_only.simulation.rel_tol, 1e-6);
  const RunConfig overridden = LoadRunConfig(test::ConfigPath("hydraulic_axis_intsmc_tracking.ini"),
                                             {"simulation.rel_tol=1e-8", "controller.lambda=4"});
  EXPECT_EQ(overridden.simulation.rel_tol, 1e-8);
  EXPECT_EQ(overridden.gains[4], 4.0);
}

TEST(Cli, EveryShippedConfigLoadsAndEqualsTheDefaults) {
  for (const auto& entry : fs::directory_iterator(std::string(SMCTUNE_SOURCE_DIR) + "/configs")) {
    if (entry.path().extension() != ".ini") continue;
    if (entry.path().string().find(".tune.ini") != std::string::npos) {
      EXPECT_NO_THROW(LoadTuneConfig(entry.path().string(), {})) << entry.path();
      continue;
    }
    const RunConfig run = LoadRunConfig(entry.path().string(), {});
    // The shipped configs spell out the defaults: the same run from the names alone.
    const RunConfig bare = test::PaperRun(run.plant->name, run.controller_name, run.scenario_name);
    ASSERT_EQ(run.effective.size(), bare.effective.size()) << entry.path();
    for (std::size_t i = 0; i < run.effective.size(); ++i) {
      EXPECT_EQ(run.effective[i].key, bare.effective[i].key);
      if (run.effective[i].numeric) {
        EXPECT_DOUBLE_EQ(std::stod(run.effective[i].value), std::stod(bare.effective[i].value))
            << entry.path() << " " << run.effective[i].key;
      } else {
        EXPECT_EQ(run.effective[i].value, bare.effective[i].value) << run.effective[i].key;
      }
    }
  }
}

struct BadInput {
  std::string name;
  std::string config;                // INI text ("" = pass a missing file)
  std::vector<std::string> extra;    // more arguments
  std::vector<std::string> expected;  // substrings of the error output
};

void PrintTo(const BadInput& c, std::ostream* os) { *os << c.name; }

class BadInputs : public ::testing::TestWithParam<BadInput> {};

TEST_P(BadInputs, ExitTwoWithAClearMessageAndNothingWritten) {
  const BadInput& c = GetParam();
  const std::string path = c.config.empty() ? test::FreshOutputDir("no_such") + "/missing.ini"
                                            : WriteConfig(c.name, c.config);
  const std::string out = test::FreshOutputDir("cli_bad/" + c.name);
  std::vector<std::string> args = {"simulate", path, "--out", out};
  args.insert(args.end(), c.extra.begin(), c.extra.end());
  const auto r = test::RunCliCaptured(args);
  EXPECT_EQ(r.code, 2) << r.err;
  for (const auto& s : c.expected) EXPECT_THAT(r.err, HasSubstr(s));
  EXPECT_FALSE(fs::exists(out)) << "something was written";
}

INSTANTIATE_TEST_SUITE_P(
    Cli, BadInputs,
    ::testing::Values(
        BadInput{"missing_file", "", {}, {"cannot read config file", "missing.ini"}},
        BadInput{"unknown_key", std::string(kRobot) + "[plant]\nmass = 3\n", {},
                 {"unknown key plant.mass", "valid keys in [plant] are: plant.name, plant.file, plant.m1"}},
        BadInput{"unknown_section", std::string(kRobot) + "[solver]\ntol = 3\n", {},
                 {"unknown key solver.tol", "valid sections are"}},
        BadInput{"malformed_number", std::string(kRobot) + "[simulation]\nrel_tol = 1e-6x\n", {},
                 {"simulation.rel_tol = 1e-6x violates: must be a number"}},
        BadInput{"negative_tolerance", std::string(kRobot) + "[simulation]\nabs_tol = -1e-8\n", {},
                 {"simulation.abs_tol = -1e-08 violates: 0 < simulation.abs_tol <= 1e-3"}},
        BadInput{"loose_abs_tolerance", std::string(kRobot) + "[simulation]\nabs_tol = 1e12\n", {},
                 {"simulation.abs_tol = 1000000000000 violates: 0 < simulation.abs_tol <= 1e-3 (it is "
                  "relative to each state's scale"}},
        BadInput{"loose_rel_tolerance", std::string(kRobot) + "[simulation]\nrel_tol = 0.01\n", {},
                 {"simulation.rel_tol = 0.01 violates: 0 < simulation.rel_tol <= 1e-3"}},
        BadInput{"alpha_outside_e9", std::string(kHydraulic) + "[controller]\nalpha1 = 1.2\n", {},
                 {"controller.alpha1 = 1.2 violates: 1 < controller.alpha1 < 1.1428571428571428",
                  "E9"}},
        BadInput{"negative_gain", std::string(kRobot) + "[controller]\nlambda = -3\n", {},
                 {"controller.lambda = -3 violates: 0 < controller.lambda"}},
        BadInput{"unknown_plant", "[plant]\nname = robot_3dof\n[controller]\nname = intsmc\n", {},
                 {"plant.name = robot_3dof violates: valid choices are: hydraulic_axis, robot_2dof"}},
        BadInput{"unknown_controller", "[plant]\nname = robot_2dof\n[controller]\nname = lqr\n", {},
                 {"controller.name = lqr violates: valid choices are: intsmc, intsmc_ns, ntsmc, pid"}},
        BadInput{"missing_controller", "[plant]\nname = robot_2dof\n", {},
                 {"controller.name is missing; valid choices are: intsmc, intsmc_ns, ntsmc"}},
        BadInput{"unknown_scenario", std::string(kHydraulic) + "[scenario]\nname = step\n", {},
                 {"scenario.name = step violates: valid choices for hydraulic_axis are: tracking, "
                  "regulation"}},
        BadInput{"bad_choice", std::string(kRobot) + "[plant]\nmodel_variant = printed\n", {},
                 {"plant.model_variant = printed violates: valid choices are: corrected, "
                  "as_published"}},
        BadInput{"all_violations_at_once",
                 std::string(kRobot) + "[plant]\nm1 = -1\n[simulation]\nrel_tol = 2\n", {},
                 {"plant.m1 = -1 violates: 0 < plant.m1", "simulation.rel_tol = 2 violates"}},
        BadInput{"window_beyond_horizon", std::string(kRobot) + "[metrics]\nwindow_end_s = 30\n", {},
                 {"metrics.window_end_s = 30 violates", "horizon_s = 20"}},
        BadInput{"duplicate_key", std::string(kRobot) + "[simulation]\nrel_tol = 1e-6\nrel_tol = 1e-7\n",
                 {}, {"simulation.rel_tol is given more than once"}},
        BadInput{"initial_position_off_stroke", std::string(kHydraulic) + "[scenario]\nx0_position = 1.5\n",
                 {}, {"scenario.x0_position = 1.5 violates: 0 <= scenario.x0_position <= 1"}},
        BadInput{"initial_pressure_below_tank",
                 std::string(kHydraulic) + "[scenario]\nx0_pressure_offset = -3e6\n", {},
                 {"scenario.x0_pressure_offset = -3000000 violates: must keep p1(0) = ",
                  "strictly between the tank pressure 900000 Pa and the supply pressure"}},
        BadInput{"multi_key_rule_names_the_set", kHydraulic, {"--set", "scenario.x0_position=1.5"},
                 {"--set: scenario.x0_position = 1.5 violates: 0 <= scenario.x0_position <= 1"}},
        BadInput{"pressure_order_by_set", kHydraulic, {"--set", "plant.tank_pressure=2e7"},
                 {"--set: plant.tank_pressure = 20000000 violates: plant.tank_pressure < "
                  "plant.supply_pressure"}},
        BadInput{"pressure_order", std::string(kHydraulic) + "[plant]\ntank_pressure = 2e7\n", {},
                 {"plant.tank_pressure = 20000000 violates: plant.tank_pressure < plant.supply_pressure"}},
        BadInput{"set_without_equals", kRobot, {"--set", "simulation.rel_tol"},
                 {"--set simulation.rel_tol: expected KEY=VALUE"}},
        BadInput{"set_unknown_key", kRobot, {"--set", "simulation.tolerance=1"},
                 {"--set: unknown key simulation.tolerance", "simulation.rel_tol"}},
        BadInput{"set_bad_value", kRobot, {"--set", "simulation.max_num_steps=2.5"},
                 {"--set: simulation.max_num_steps = 2.5 violates: a whole number in [1, "}},
        BadInput{"negative_stiff_switch", kRobot, {"--set", "simulation.stiff_switch_steps=-1"},
                 {"--set: simulation.stiff_switch_steps = -1 violates: a whole number in [0, "}},
        BadInput{"nan_whole_number", std::string(kRobot) + "[simulation]\nmax_num_steps = nan\n", {},
                 {"simulation.max_num_steps = nan violates: a whole number in [1, "}},
        BadInput{"horizon_beyond_memory", std::string(kRobot) + "[scenario]\nhorizon_s = 1e9\n", {},
                 {"scenario.horizon_s = 1000000000 with simulation.output_interval_s = 0.001 "
                  "violates: the trajectory would need", "GiB, more than the limit of"}},
        BadInput{"output_interval_beyond_memory", kRobot,
                 {"--set", "simulation.output_interval_s=1e-12"},
                 {"--set: scenario.horizon_s = 20 with simulation.output_interval_s = 1e-12 violates"}},
        BadInput{"zero_output_interval", std::string(kRobot) + "[simulation]\noutput_interval_s = 0\n",
                 {}, {"simulation.output_interval_s = 0 violates"}},
        BadInput{"unknown_option", kRobot, {"--fast"}, {"smctune simulate:", "fast"}},
        BadInput{"plant_code_choice",
                 "[plant]\nfile = " + std::string(SMCTUNE_SOURCE_DIR) +
                     "/problems/robot_2dof.plant.ini\ncode = jit\n[controller]\nname = intsmc\n",
                 {}, {"plant.code = jit violates: valid choices are: interpreted, native"}},
        BadInput{"plant_code_for_a_compiled_plant", kRobot, {"--set", "plant.code=native"},
                 {"--set: plant.code = native violates: it applies to plant files only"}}),
    [](const auto& param_info) { return param_info.param.name; });

// The output folder is checked before any work (it was checked after 19 s of tuning): empty,
// an existing file, below a file, or below a read-only folder; nothing is created.
TEST(Cli, TheOutputFolderIsCheckedBeforeAnyWork) {
  const std::string config = WriteConfig("out_checks", kRobot);
  const std::string file = test::FreshOutputDir("out_checks_file");
  fs::create_directories(file);
  std::ofstream(file + "/a_file") << "x";
  struct Case {
    std::vector<std::string> args;
    std::string expected;
  };
  for (const Case& c : std::vector<Case>{
           {{"simulate", config, "--out", ""}, "--out = \"\" violates: an output folder is required"},
           {{"simulate", config, "--out", file + "/a_file"}, "it exists and is not a folder"},
           {{"simulate", config, "--out", file + "/a_file/sub"}, "is not a folder, so the folder cannot be created"},
           {{"tune", test::ConfigPath("robot_2dof.tune.ini"), "--out", file + "/a_file"},
            "--out = " + file + "/a_file violates: it exists and is not a folder"},
           {{"validate", "--out", ""}, "--out = \"\" violates"}}) {
    const auto r = test::RunCliCaptured(c.args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_THAT(r.err, HasSubstr(c.expected));
  }
  EXPECT_EQ(fs::directory_iterator(file)->path().filename(), "a_file");  // nothing else written
}

// `smctune help COMMAND` shows that command's usage; defaults print as written (1e-06).
TEST(Cli, HelpForACommandShowsItsUsage) {
  const auto tune = test::RunCliCaptured({"help", "tune"});
  EXPECT_EQ(tune.code, 0);
  EXPECT_THAT(tune.out, HasSubstr("smctune tune [CONFIG]..."));
  EXPECT_EQ(test::RunCliCaptured({"help", "bogus"}).code, 2);
  EXPECT_THAT(test::RunCliCaptured({"check-plant", "--help"}).out, HasSubstr("(=1e-06)"));
}

// A config saved with a UTF-8 byte-order mark reads like one without.
TEST(Cli, AByteOrderMarkIsIgnored) {
  const std::string config = WriteConfig("bom", std::string("\xEF\xBB\xBF") + kRobot +
                                                    "[scenario]\nhorizon_s = 0.2\n");
  const auto r = test::RunCliCaptured({"simulate", config, "--out", test::FreshOutputDir("bom_out")});
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST(Cli, AMalformedNumberIsReportedOnce) {
  const std::string path = WriteConfig("malformed_once", std::string(kRobot) + "[simulation]\nrel_tol = abc\n");
  const auto r = test::RunCliCaptured({"simulate", path, "--out", test::FreshOutputDir("malformed_once_out")});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("simulation.rel_tol = abc violates: must be a number"));
  EXPECT_THAT(r.err, ::testing::Not(HasSubstr("rel_tol = nan")));
}

TEST(Cli, AFolderIsNotAConfigFile) {
  const std::string dir = test::FreshOutputDir("cli_folder_config");
  fs::create_directories(dir);
  const auto r = test::RunCliCaptured({"simulate", dir, "--out", dir + "/out"});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("cannot read config file '" + dir + "': it is a folder"));
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

// A device or a pipe as an input file used to hang (reading never ends); an oversized file is
// refused before it is read. Configs, plant files (directly and as plant.file) and gains.json.
TEST(Cli, DevicesPipesAndHugeFilesAreNotInputFiles) {
  const std::string dir = test::FreshOutputDir("cli_special_inputs");
  fs::create_directories(dir + "/report");
  const std::string fifo = dir + "/pipe.ini";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  ASSERT_EQ(mkfifo((dir + "/report/gains.json").c_str(), 0600), 0);
  std::ofstream(dir + "/zero.ini") << "[plant]\nfile = /dev/zero\n[controller]\nname = intsmc\n";
  std::ofstream(dir + "/huge.ini") << std::string((std::size_t{16} << 20) + 1, '#');
  const std::string special = "': it is not a regular file (a device, pipe or socket)";
  const struct {
    std::vector<std::string> args;
    std::string expected;
  } cases[] = {
      {{"simulate", "/dev/zero", "--out", dir + "/out"}, "cannot read config file '/dev/zero" + special},
      {{"simulate", fifo, "--out", dir + "/out"}, "cannot read config file '" + fifo + special},
      {{"simulate", dir + "/zero.ini", "--out", dir + "/out"},
       "plant.file = /dev/zero: cannot read config file '/dev/zero" + special},
      {{"check-plant", "/dev/urandom"}, "cannot read config file '/dev/urandom" + special},
      {{"report", dir + "/report"}, "cannot read gains.json '" + dir + "/report/gains.json" + special},
      {{"simulate", dir + "/huge.ini", "--out", dir + "/out"},
       "it has 16777217 bytes, more than the 16 MiB an input file may have"},
  };
  for (const auto& c : cases) {
    const auto r = test::RunCliCaptured(c.args);
    EXPECT_EQ(r.code, 2) << c.args[1] << r.err;
    EXPECT_THAT(r.err, HasSubstr(c.expected));
  }
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

TEST(Cli, UsageErrors) {
  EXPECT_EQ(test::RunCliCaptured({}).code, 2);
  const auto unknown = test::RunCliCaptured({"optimise"});
  EXPECT_EQ(unknown.code, 2);
  EXPECT_THAT(unknown.err, HasSubstr("unknown command 'optimise'; valid commands are: simulate"));
  EXPECT_THAT(test::RunCliCaptured({"simulate"}).err, HasSubstr("CONFIG is missing"));
  const auto plant = test::RunCliCaptured({"validate", "--plant", "crane", "--out",
                                           test::FreshOutputDir("cli_validate_bad")});
  EXPECT_EQ(plant.code, 2);
  EXPECT_THAT(plant.err, HasSubstr("--plant = crane violates: valid choices are: hydraulic_axis"));
}

TEST(Cli, HelpAndListSucceed) {
  EXPECT_EQ(test::RunCliCaptured({"--help"}).code, 0);
  EXPECT_THAT(test::RunCliCaptured({"simulate", "--help"}).out, HasSubstr("--set"));
  EXPECT_THAT(test::RunCliCaptured({"validate", "--help"}).out, HasSubstr("--plant"));
  const auto list = test::RunCliCaptured({"list"});
  EXPECT_EQ(list.code, 0);
  EXPECT_THAT(list.out, AllOf(HasSubstr("hydraulic_axis"), HasSubstr("alpha1"), HasSubstr("k0")));
}

// `list keys`: every key with its value, unit, meaning and enforced rules, for any config and
// group; the committed docs/config-reference.md is what --markdown generates now.
TEST(Cli, ListKeysShowsEveryKeyAndTheCommittedReferenceIsCurrent) {
  const auto global = test::RunCliCaptured({"list", "keys", "global"});
  ASSERT_EQ(global.code, 0) << global.err;
  EXPECT_THAT(global.out, HasSubstr("global.max_evaluations = 400\n"
                                    "    the first search's global budget (exploration included)\n"
                                    "    rule: a whole number in [1, 100000000]\n"));
  EXPECT_THAT(global.out, Not(HasSubstr("local.")));
  // A config's own values and plant-dependent keys, and a simulate config's.
  const auto hydraulic = test::RunCliCaptured(
      {"list", "keys", "bounds.ntsmc", "--config", test::ConfigPath("hydraulic_axis.tune.ini"),
       "--set", "bounds.ntsmc.K=1 2"});
  ASSERT_EQ(hydraulic.code, 0) << hydraulic.err;
  EXPECT_THAT(hydraulic.out, AllOf(HasSubstr("bounds.ntsmc.k0 = "), HasSubstr("bounds.ntsmc.K = 1 2")));
  // A plant named by --set alone (no config file) replaces the default robot.
  const auto duffing = test::RunCliCaptured(
      {"list", "keys", "plant", "--set",
       "plant.file=" + std::string(SMCTUNE_SOURCE_DIR) + "/problems/duffing.plant.ini"});
  ASSERT_EQ(duffing.code, 0) << duffing.err;
  EXPECT_THAT(duffing.out, AllOf(HasSubstr("plant.name = duffing"), HasSubstr("plant.k3 = ")));
  const auto simulate = test::RunCliCaptured({"list", "keys", "simulation", "--simulate"});
  EXPECT_THAT(simulate.out, HasSubstr("simulation.rel_tol = 1e-06\n"
                                      "    relative tolerance of the integrator\n"
                                      "    rule: 0 < simulation.rel_tol <= 1e-3"));
  for (const std::vector<std::string>& bad :
       {std::vector<std::string>{"list", "keys", "nosuchgroup"},
        std::vector<std::string>{"list", "gains"},
        std::vector<std::string>{"list", "--simulate"},
        std::vector<std::string>{"list", "keys", "global", "--markdown"}}) {
    const auto r = test::RunCliCaptured(bad);
    EXPECT_EQ(r.code, 2) << bad.back();
    EXPECT_THAT(r.err, HasSubstr("violates: ")) << bad.back();
  }
  const auto reference = test::RunCliCaptured({"list", "keys", "--markdown"});
  ASSERT_EQ(reference.code, 0) << reference.err;
  EXPECT_TRUE(reference.out == ReadAll(std::string(SMCTUNE_SOURCE_DIR) + "/docs/config-reference.md"))
      << "docs/config-reference.md is out of date: regenerate it with "
         "`build/smctune list keys --markdown > docs/config-reference.md`";
}

// The committed results/validate/ is what `smctune validate` writes now, byte for byte: a change
// that moves a reproduced RMSE fails here until the tables are regenerated
// (`build/smctune validate --out results/validate`).
TEST(Cli, TheCommittedValidateTablesAreCurrent) {
  const std::string out = test::FreshOutputDir("cli_validate_current");
  const auto r = test::RunCliCaptured({"validate", "--out", out});
  ASSERT_EQ(r.code, 0) << r.err;
  // Not a silent run: a progress line on stderr.
  EXPECT_THAT(r.err, HasSubstr("validate (runs, each also at 100x tighter tolerances): 0/"));
  for (const char* file : {"validate.csv", "validate.md"}) {
    EXPECT_TRUE(ReadAll(out + "/" + file) ==
                ReadAll(std::string(SMCTUNE_SOURCE_DIR) + "/results/validate/" + file))
        << "results/validate/" << file << " is stale: regenerate it with "
           "`build/smctune validate --out results/validate`";
  }
}

TEST(Cli, AFailedSimulationExitsOneButReportsItsStatus) {
  const std::string out = test::FreshOutputDir("cli_simulate_singular");
  const auto r = test::RunCliCaptured(
      {"simulate", test::ConfigPath("hydraulic_axis_intsmc_regulation.ini"), "--out", out,
       "--set", "controller.singularity_guard=0"});
  EXPECT_EQ(r.code, 1);
  EXPECT_THAT(r.err, HasSubstr("singular_control at t = 0 s"));
  EXPECT_THAT(ReadAll(out + "/summary.json"), HasSubstr("\"status\": \"singular_control\""));
}

}  // namespace
}  // namespace smctune
