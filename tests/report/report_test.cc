// `smctune report`: every listed file from a small committed fixture (a 12-evaluation robot tune,
// tests/data/report_fixture/gains.json), the figure data against the trajectories, the report
// without gnuplot, bad inputs, and the helpers (quantile, sensitivity interpretation).

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "smctune/config/run_config.h"
#include "smctune/config/tune_config.h"
#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/search_space.h"
#include "smctune/report/findings.h"
#include "smctune/report/json_io.h"
#include "smctune/report/markdown.h"
#include "smctune/report/report_data.h"
#include "smctune/sim/simulate.h"
#include "tests/cli_util.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

const std::string kFixture = std::string(SMCTUNE_SOURCE_DIR) + "/tests/data/report_fixture/gains.json";

// The figures of a robot report: five per scenario (one scenario) plus convergence and held-out.
const std::vector<std::string> kRobotFigures = {
    "tracking_outputs", "tracking_errors", "tracking_inputs", "tracking_sliding",
    "tracking_states",  "convergence",     "held_out"};

std::string ReportOfFixture(const std::string& name) {
  const std::string dir = test::FreshOutputDir(name);
  fs::create_directories(dir);
  fs::copy_file(kFixture, dir + "/gains.json");
  return dir;
}

// A CSV as columns by header name.
std::map<std::string, std::vector<double>> ReadCsv(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream header(line);
  for (std::string cell; std::getline(header, cell, ',');) names.push_back(cell);
  std::map<std::string, std::vector<double>> columns;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::size_t c = 0;
    for (std::string cell; std::getline(row, cell, ','); ++c) {
      columns[names.at(c)].push_back(std::strtod(cell.c_str(), nullptr));
    }
  }
  return columns;
}

unsigned BigEndian32(const std::string& bytes, std::size_t at) {
  unsigned v = 0;
  for (std::size_t k = 0; k < 4; ++k) v = (v << 8) | static_cast<unsigned char>(bytes[at + k]);
  return v;
}

class ReportOnFixture : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One folder per process: ctest runs each test of this suite as its own process, in
    // parallel, and each process writes the fixture's report once.
    dir_ = new std::string(ReportOfFixture("report_fixture_" + std::to_string(::getpid())));
    // With a trailing slash, as a shell completes it: the report names the folder without it.
    result_ = new test::CliResult(test::RunCliCaptured({"report", *dir_ + "/"}));
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete result_;
  }
  static std::string* dir_;
  static test::CliResult* result_;
};
std::string* ReportOnFixture::dir_ = nullptr;
test::CliResult* ReportOnFixture::result_ = nullptr;

TEST_F(ReportOnFixture, WritesEveryListedFileWithValidPngs) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  // Nothing on stderr but the progress of its steps (a line as each starts).
  std::istringstream err(result_->err);
  int steps = 0;
  for (std::string line; std::getline(err, line); ++steps) {
    EXPECT_THAT(line, ::testing::StartsWith("robot_2dof report (")) << line;
  }
  EXPECT_GE(steps, 4) << "nominal runs, accuracy guard, held-out members, figures";
  const std::string md = test::ReadFile(*dir_ + "/report.md");
  EXPECT_TRUE(fs::exists(*dir_ + "/held_out.csv"));
  for (const auto& name : kRobotFigures) {
    SCOPED_TRACE(name);
    const std::string base = *dir_ + "/figures/" + name;
    EXPECT_TRUE(fs::exists(base + ".csv"));
    EXPECT_TRUE(fs::exists(base + ".gp"));
    EXPECT_FALSE(fs::exists(base + ".png.part"));
    EXPECT_THAT(md, HasSubstr("![" + name + "](figures/" + name + ".png)"));
    // A PNG: signature, IHDR first with the scripted width, IEND last, and more than an empty
    // canvas (a blank 900 x 420 pngcairo image is ~4 kB; these hold curves, ticks and text).
    const std::string png = test::ReadFile(base + ".png");
    ASSERT_GT(png.size(), 20000u);
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    EXPECT_EQ(png.substr(12, 4), "IHDR");
    EXPECT_EQ(BigEndian32(png, 16), 900u);
    EXPECT_GE(BigEndian32(png, 20), 420u);
    EXPECT_EQ(png.substr(png.size() - 8, 4), "IEND");
  }
  EXPECT_THAT(result_->out, HasSubstr("7 rendered"));
}

// The results card first: a row per gain set (the set to use first, marked), the findings that
// decide between the sets (at most five, numbered), then the notes, tables and figures.
TEST_F(ReportOnFixture, ReportLeadsWithTheResultsCardThenNotesTablesAndFigures) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const std::string md = test::ReadFile(*dir_ + "/report.md");
  const std::vector<std::string> order = {
      "## Results",
      "| gain set | worst RMSE e_q1 | worst RMSE e_q2 | J | feasible members | held out: mean / "
      "p95 / worst | largest effort share |",
      "| **tuned_intsmc** (use) |", "| published_intsmc |", "1. **Use tuned_intsmc**: c1 = ",
      "## Notes",
      "## Gain sets",        "## Nominal tracking",  "RMSE of each error state",
      "## Tuning scenario",  "## Held-out evaluation", "## Sensitivity at the optimum",
      "### tuned_intsmc",    "### tuned_ntsmc",      "## Convergence",
      "## Figures"};
  std::size_t at = 0;
  for (const auto& heading : order) {
    const auto found = md.find(heading, at);
    ASSERT_NE(found, std::string::npos) << heading;
    at = found;
  }
  EXPECT_THAT(md, HasSubstr("| e_q1 (rad) | de_q1 (rad/s) | e_q2 (rad) | de_q2 (rad/s) |"));
  EXPECT_THAT(md, HasSubstr("condition number"));
  EXPECT_THAT(md, Not(HasSubstr("nan")));
  EXPECT_THAT(md, HasSubstr("this report by `smctune report " + *dir_ + "`"));
  EXPECT_THAT(md, HasSubstr("`smctune simulate --gains " + *dir_ + "/gains.json`"));
}

// The accuracy guard of the report's own numbers: the fixture (BDF) has every gain set's nominal
// tables and held-out RMSEs simulated again at 100x tighter tolerances, with Adams beside BDF.
TEST_F(ReportOnFixture, AccuracyGuardCoversTheNominalTablesAndTheHeldOutSet) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const std::string md = test::ReadFile(*dir_ + "/report.md");
  EXPECT_THAT(md, HasSubstr("comparisons of reported numbers (every gain set's nominal tables, "
                            "held-out RMSEs and RMSEs on the adversarial cases) with the same runs "
                            "simulated again (bdf, rel_tol "
                            "1e-08, abs_tol 1e-10; adams, rel_tol 1e-08, abs_tol 1e-10: each "
                            "number at each)"));
  EXPECT_THAT(md, HasSubstr("within the bound 0.001"));
}

// Every gain set is scored on each worst case of the adversarial check, so the sets compare there:
// a row per finding, the set it was found for scoring what the search found (the same run), the
// lowest score in bold; the points and the members' labels (made before labels had units, in
// the fixture) carry their units.
TEST_F(ReportOnFixture, EveryGainSetIsScoredOnEachAdversarialCase) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const std::string md = test::ReadFile(*dir_ + "/report.md");
  const TuningResult fixture = ParseTuningResult(test::ReadFile(kFixture), kFixture);
  const auto& findings = fixture.adversarial.back().findings;
  ASSERT_FALSE(findings.empty());
  const auto table = md.find("### Every gain set on each worst case");
  ASSERT_NE(table, std::string::npos);
  std::istringstream lines(md.substr(table));
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("| ", 0) != 0 || line.rfind("| case |", 0) == 0) {
      if (!rows.empty()) break;
      continue;
    }
    std::vector<std::string> cells;
    std::istringstream row(line.substr(2));
    for (std::string cell; std::getline(row, cell, '|');) cells.push_back(cell.substr(0, cell.size() - 1));
    rows.push_back(cells);
  }
  ASSERT_EQ(rows.size(), findings.size());
  for (std::size_t k = 0; k < findings.size(); ++k) {
    SCOPED_TRACE(findings[k].gain_set);
    const auto& cells = rows[k];
    ASSERT_EQ(cells.size(), 2 + fixture.gain_sets.size());
    EXPECT_THAT(cells[0], ::testing::StartsWith("tracking, adversarial: disturbance_amplitude = "));
    EXPECT_THAT(cells[0], HasSubstr(" rad/s^2, "));
    EXPECT_THAT(cells[0], ::testing::ContainsRegex("q1_0 = [-0-9.e]+ rad"));
    EXPECT_EQ(cells[1].substr(1), findings[k].gain_set);
    int lowest = 0;
    for (std::size_t g = 0; g < fixture.gain_sets.size(); ++g) {
      lowest += cells[2 + g].find("**") != std::string::npos;
      if (fixture.gain_sets[g].name != findings[k].gain_set) continue;
      EXPECT_THAT(cells[2 + g], HasSubstr(FormatSignificant(findings[k].score, 4)));
    }
    EXPECT_GE(lowest, 1);
  }
  EXPECT_THAT(md, HasSubstr("| #1 tracking, disturbance_amplitude = 10 rad/s^2, m2_scale = 1 |"));
  EXPECT_THAT(md, Not(HasSubstr("disturbance_amplitude = 10, ")));
}

// An adversarial case bears on the choice where another set scores lower there than the set to
// use: the committed robot tuning's INTSMC (J 0.946), imported beside the fixture's 12-evaluation
// one (J 0.991), does so on every case, and the results card says so; the fixture alone has the
// set to use lowest everywhere, a note.
TEST(Report, AnAdversarialCaseWhereAnotherSetScoresLowerIsACardFinding) {
  const std::string dir = ReportOfFixture("report_adversarial_" + std::to_string(::getpid()));
  auto r = test::RunCliCaptured({"report", dir, "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  std::string md = test::ReadFile(dir + "/report.md");
  EXPECT_THAT(md, HasSubstr("- Adversarial cases: tuned_intsmc scores lowest (to 0.1 %) on all 4 "
                            "worst cases"));
  EXPECT_THAT(md, Not(HasSubstr("Another set scores lower")));
  r = test::RunCliCaptured({"report", dir, "--quiet", "--gains",
                            std::string(SMCTUNE_SOURCE_DIR) + "/results/robot_2dof/gains.json:tuned_intsmc"});
  ASSERT_EQ(r.code, 0) << r.err;
  md = test::ReadFile(dir + "/report.md");
  const auto card = md.substr(0, md.find("## Notes"));
  EXPECT_THAT(card, ::testing::ContainsRegex(
                        "[0-9]\\. \\*\\*Another set scores lower than tuned_intsmc by more than "
                        "0\\.1 % on 4 of 4 adversarial cases\\*\\* \\(1 distinct point\\): "
                        "imported_tuned_intsmc scores .* \\(the worst case of published_intsmc, "
                        "published_ntsmc, tuned_intsmc, tuned_ntsmc\\)\\."));
  EXPECT_THAT(md, Not(HasSubstr("tuned_intsmc scores lowest")));
}

TEST(AccuracyFindings, AFlaggedGroupIsABoldLineNamingTheSetTheNumbersAndTheNote) {
  AccuracyCheck ok, flagged;
  ok.bound = flagged.bound = 1e-3;
  CompareNumber(1.0, 1.0, "RMSE of x on nominal", "ref", &ok);
  CompareNumber(1.05, 1.0, "RMSE of x on heavy", "ref", &flagged);
  FinishAccuracyCheck(&ok);
  FinishAccuracyCheck(&flagged);
  const auto lines = AccuracyFindings(
      {{"tuned_intsmc", "RMSEs on the tuning set", ok}, {"tuned_intsmc", "held-out RMSEs", flagged}},
      {"ref"});
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_THAT(lines[0], HasSubstr("**Accuracy guard: tuned_intsmc's held-out RMSEs are not "
                                  "confirmed**: RMSE of x on heavy differs by 0.05"));
  const auto quiet = AccuracyFindings({{"tuned_intsmc", "RMSEs on the tuning set", ok}}, {"ref"});
  ASSERT_EQ(quiet.size(), 1u);
  EXPECT_THAT(quiet[0], HasSubstr("Accuracy guard: 1 comparison of reported numbers (every gain "
                                  "set's RMSEs on the tuning set) with the same runs simulated "
                                  "again (ref)"));
}

// The data beside a figure is the trajectory it plots: the same samples to the CSV's 8
// significant digits (relative rounding <= 5e-8).
TEST_F(ReportOnFixture, FigureCsvMatchesTheTrajectories) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const TuningResult tuned = ParseTuningResult(test::ReadFile(kFixture), kFixture);
  const TuneConfig config = LoadStoredTuneConfig(tuned, kFixture);
  const auto members = BuildTuningSet(config.problem);
  const TuningScenario& nominal = members.front();
  ASSERT_TRUE(nominal.nominal);
  const auto inputs = ReadCsv(*dir_ + "/figures/tracking_inputs.csv");
  const auto outputs = ReadCsv(*dir_ + "/figures/tracking_outputs.csv");
  const auto& time = inputs.at("t_s");
  ASSERT_GT(time.size(), 1000u);
  const double dt = config.problem.simulation.output_interval_s;
  auto close = [](double csv, double exact) {
    return std::abs(csv - exact) <= 5e-8 * std::abs(exact) + 1e-300;
  };
  for (const auto& g : tuned.gain_sets) {
    SCOPED_TRACE(g.name);
    const auto controller = MakeTuningController(config.problem, g.controller);
    const SimulationResult r = Simulate(*nominal.plants.truth, *nominal.plants.nominal,
                                        *controller, g.gains, nominal.scenario, config.problem.simulation);
    ASSERT_TRUE(r.ok());
    const auto& tau2 = inputs.at(g.name + "_tau2_N_m");
    const auto& q1 = outputs.at(g.name + "_q1_rad");
    const auto& q1_ref = outputs.at("reference_q1_rad");
    int mismatches = 0;
    for (std::size_t row = 0; row < time.size(); ++row) {
      const auto k = static_cast<Eigen::Index>(std::llround(time[row] / dt));
      ASSERT_LT(k, r.trajectory.num_samples());
      mismatches += !close(time[row], r.trajectory.time[k]);
      mismatches += !close(tau2[row], r.trajectory.inputs(k, 1));
      mismatches += !close(q1_ref[row], r.trajectory.reference(k, 0));
      mismatches += !close(q1[row], r.trajectory.reference(k, 0) + r.trajectory.errors(k, 0));
    }
    EXPECT_EQ(mismatches, 0);
  }
  // The last sample is the horizon (decimation keeps the grid's ends when the stride divides it).
  EXPECT_DOUBLE_EQ(time.back(), nominal.scenario.horizon_s);
}

TEST_F(ReportOnFixture, HeldOutCsvHasEveryCaseAndGainSet) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const auto csv = ReadCsv(*dir_ + "/held_out.csv");
  const TuningResult tuned = ParseTuningResult(test::ReadFile(kFixture), kFixture);
  const TuneConfig config = LoadStoredTuneConfig(tuned, kFixture);
  for (const auto& g : tuned.gain_sets) {
    const auto& scores = csv.at(g.name + "_score");
    ASSERT_EQ(scores.size(), static_cast<std::size_t>(config.problem.held_out.members));
    for (double s : scores) EXPECT_TRUE(std::isfinite(s) && s > 0) << g.name;
  }
}

TEST(Report, WithoutGnuplotWritesTheTablesAndNamesTheSkippedFigures) {
  const std::string dir = ReportOfFixture("report_no_gnuplot");
  ::setenv("SMCTUNE_GNUPLOT", "/nonexistent/gnuplot", 1);
  const auto r = test::RunCliCaptured({"report", dir});
  ::unsetenv("SMCTUNE_GNUPLOT");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string md = test::ReadFile(dir + "/report.md");
  EXPECT_THAT(md, HasSubstr("## Held-out evaluation"));
  EXPECT_THAT(md, HasSubstr("**7 figures were skipped (tracking_outputs, "));
  EXPECT_THAT(md, HasSubstr("apt-get install gnuplot-nox"));
  EXPECT_THAT(r.err, HasSubstr("7 figures skipped: gnuplot not found"));
  for (const auto& name : kRobotFigures) {
    EXPECT_FALSE(fs::exists(dir + "/figures/" + name + ".png")) << name;
    EXPECT_TRUE(fs::exists(dir + "/figures/" + name + ".csv")) << name;
  }
}

TEST(Report, BadInputsExitTwoAndWriteNothing) {
  {
    const std::string dir = test::FreshOutputDir("report_missing");
    const auto r = test::RunCliCaptured({"report", dir});
    EXPECT_EQ(r.code, 2);
    EXPECT_THAT(r.err, HasSubstr("cannot read " + dir + "/gains.json"));
    EXPECT_FALSE(fs::exists(dir));
  }
  {
    const auto r = test::RunCliCaptured({"report"});
    EXPECT_EQ(r.code, 2);
    EXPECT_THAT(r.err, HasSubstr("DIR is missing"));
  }
  {
    const std::string dir = test::FreshOutputDir("report_malformed");
    fs::create_directories(dir);
    std::ofstream(dir + "/gains.json") << "{\"plant\": \"robot_2dof\"";
    const auto r = test::RunCliCaptured({"report", dir});
    EXPECT_EQ(r.code, 2);
    EXPECT_THAT(r.err, HasSubstr(dir + "/gains.json: not a gains.json written by smctune tune"));
    EXPECT_FALSE(fs::exists(dir + "/report.md"));
  }
  {
    // A stored effective config that no longer validates names the file, key, value and rule.
    const std::string dir = test::FreshOutputDir("report_bad_config");
    fs::create_directories(dir);
    std::string text = test::ReadFile(kFixture);
    const std::string key = "\"tune.threads\": 2.0";
    ASSERT_NE(text.find(key), std::string::npos);
    text.replace(text.find(key), key.size(), "\"tune.threads\": 0");
    std::ofstream(dir + "/gains.json") << text;
    const auto r = test::RunCliCaptured({"report", dir});
    EXPECT_EQ(r.code, 2);
    EXPECT_THAT(r.err, HasSubstr(dir + "/gains.json: the effective config it stores is not valid"));
    EXPECT_THAT(r.err, HasSubstr("tune.threads = 0 violates: a whole number in [1,"));
    EXPECT_FALSE(fs::exists(dir + "/report.md"));
    EXPECT_FALSE(fs::exists(dir + "/figures"));
  }
}

// ---- Helpers ---------------------------------------------------------------------------------

// A set whose run fails on a member has nothing measured there: the positive "every gain set is
// within every limit" sentence is not printed, and a bold line names the failures. A member
// with both inputs saturated counts once.
TEST(LimitFindings, AFailedRunIsNamedAndAMemberSaturatingTwoInputsCountsOnce) {
  TuningResult r;
  r.input_names = {"tau1", "tau2"};
  r.input_units = {"N m", "N m"};
  r.output_names = {"q1", "q2"};
  r.output_units = {"rad", "rad"};
  r.members.resize(2);
  r.members[0].label = "a";
  r.members[1].label = "b";
  GainSetResult g;
  g.name = "published_ntsmc";
  g.evaluation.effort.assign(2, std::vector<InputEffort>(2));
  r.gain_sets.push_back(g);
  std::vector<std::string> lines = LimitFindings(r);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_THAT(lines[0], HasSubstr("Every gain set is within every effort limit"));
  auto& e = r.gain_sets[0].evaluation;
  e.failures = {"b: diverged"};
  e.effort[1].clear();  // a failed run has no effort
  lines = LimitFindings(r);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0], "**published_ntsmc's run fails on 1 of 2 members**, where no limit or "
                      "requirement can be checked: b: diverged.");
  e.failures.clear();
  e.effort[1].resize(2);
  e.effort[0][0].saturated_fraction = 0.1;
  e.effort[0][1].saturated_fraction = 0.2;
  lines = LimitFindings(r);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_THAT(lines[0], HasSubstr("**published_ntsmc saturates the input on 1 member**: tau1 on "
                                  "a: 10.00 % of the time; tau2 on a: 20.00 % of the time."));
}

// Scores are confirmed to the accuracy bound: a tuned set within it of a published one is not
// flagged as worse; one above it is, on the tuning set and on the held-out cases.
TEST(WorseThanPublished, ADifferenceWithinTheAccuracyBoundIsNoFlag) {
  GainSetResult published, tuned;
  published.name = "published_intsmc";
  tuned.name = "tuned_intsmc";
  tuned.tuned = true;
  published.evaluation.scenario_score = {1.0, 1.0};
  tuned.evaluation.scenario_score = {1.0005, 0.9};  // 0.05 % above on member 1
  std::vector<ReportGainSet> sets(2);
  sets[0].result = &published;
  sets[1].result = &tuned;
  HeldOutResult h;
  h.members.resize(2);
  h.members[0].label = "#1";
  h.members[1].label = "#2";
  h.evaluations.resize(2);
  h.evaluations[0].scenario_score = {1.0, 2.0};
  h.evaluations[1].scenario_score = {1.0009, 2.1};  // 0.09 % and 5 % above
  const std::vector<std::string> flags = WorseThanPublished(h, sets, 1e-3);
  ASSERT_EQ(flags.size(), 1u);
  EXPECT_EQ(flags[0], "**tuned_intsmc is worse than published_intsmc by more than 0.1 % on 1 of 2 "
                      "held-out cases** (largest ratio 1.05 on #2, see held_out.csv).");
  EXPECT_EQ(WorseThanPublished(h, sets, 0).size(), 2u);  // the tuning member too
}

// A set whose run fails on a member has no J (its aggregate is left at 0 and its cost is the
// failure penalty): the summary says where it fails instead of printing J = 0 ("lower is
// better" would rank it first).
TEST(ObjectiveSummary, IsJOrWhereTheRunsFail) {
  GainEvaluation e;
  e.ok = true;
  e.aggregate = 0.25;
  EXPECT_EQ(ObjectiveSummary(e, 9), "0.5");
  e.ok = false;
  e.aggregate = 0;
  e.failures = {"tracking, m = 1.1: too_much_work", "tracking, m = 0.9: diverged"};
  EXPECT_EQ(ObjectiveSummary(e, 9), "fails on 2 of 9 members");
}

TEST(Quantile, IsTypeSevenLinearInterpolation) {
  // numpy.quantile([4, 1, 3, 2], q) = 1 + 3 q.
  for (double q : {0.0, 0.25, 0.5, 0.95, 1.0}) {
    EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, q), 1 + 3 * q);
  }
  EXPECT_DOUBLE_EQ(Quantile({2, std::nan(""), 1}, 0.5), 1.5);  // non-finite values are dropped
  EXPECT_TRUE(std::isnan(Quantile({}, 0.5)));
}

GainSetResult Synthetic() {
  GainSetResult g;
  g.name = "tuned_intsmc";
  g.gain_names = {"c1", "lambda", "K"};
  g.gains = Eigen::Vector3d(0.5, 10, 1000);
  g.evaluation.scenario_score = {1.0};
  auto& s = g.sensitivity;
  s.cost = 0.2;
  s.log_sensitivity = Eigen::Vector3d(0.001, 0.3, -0.2);
  s.singular_values = Eigen::Vector3d(10, 1, 0.002);
  s.condition_number = 5000;
  s.directions = Eigen::Matrix3d::Identity();
  // The weakest direction mixes ln lambda and ln K with opposite signs.
  s.directions.col(2) = Eigen::Vector3d(0.05, 0.72, -0.6922);
  s.poorly_determined = {2};
  return g;
}

TEST(SensitivityInterpretation, NamesTheTopGainCollinearGainsAndBounds) {
  const std::vector<SearchDimension> space = {
      {"c1", 0.01, 100, true}, {"lambda", 0.1, 100, true}, {"K", 0.1, 1000, true}};
  const std::string text = SensitivityInterpretation(Synthetic(), space, true);
  EXPECT_THAT(text, HasSubstr("most sensitive to lambda (d ln J / d ln g = 0.3"));
  // K at its upper bound with a negative slope: the cost would fall further, the bound holds it.
  EXPECT_THAT(text, HasSubstr("Held by a search bound: K (upper bound 1000, slope -0.2)"));
  EXPECT_THAT(text, HasSubstr("lambda and K are nearly collinear: along 0.72 ln lambda - 0.69 ln K"));
  // Step for a 1 % cost rise: sqrt(2 * 0.01 * 0.2) / 0.002 = 31.6 in ln g -> factor e^31.6.
  EXPECT_THAT(text, HasSubstr("factor of 5.41e+13"));
  EXPECT_THAT(text, HasSubstr("condition number 5e+03"));
}

TEST(SensitivityInterpretation, StationaryAndWellDetermined) {
  GainSetResult g = Synthetic();
  g.gains = Eigen::Vector3d(0.5, 10, 100);
  g.sensitivity.log_sensitivity = Eigen::Vector3d(0.001, 0.02, -0.01);
  g.sensitivity.poorly_determined.clear();
  const std::vector<SearchDimension> space = {
      {"c1", 0.01, 100, true}, {"lambda", 0.1, 100, true}, {"K", 0.1, 1000, true}};
  const std::string text = SensitivityInterpretation(g, space, false);
  EXPECT_THAT(text, HasSubstr("stationary in every gain"));
  EXPECT_THAT(text, HasSubstr("Every direction in gain space is well determined"));
  EXPECT_THAT(text, Not(HasSubstr("search bound")));
}

}  // namespace
}  // namespace smctune
