#include "smctune/report/validate.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace smctune {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

TEST(Validate, PaperCasesCoverTablesThreeAndSix) {
  const auto robot = PaperValidationCases("robot_2dof");
  ASSERT_EQ(robot.size(), 2u);
  EXPECT_EQ(robot[0].windows.size(), 3u);  // 0-20, 5-20, 10-15 s
  EXPECT_EQ(robot[1].paper[1].second, 0.0260);
  const auto hydraulic = PaperValidationCases("hydraulic_axis");
  ASSERT_EQ(hydraulic.size(), 4u);
  EXPECT_EQ(hydraulic[0].paper.size(), 3u);  // x_p and its two derivatives
  EXPECT_EQ(hydraulic[2].horizon_s, 40);      // regulation over 0-10 and 0-40 s
  EXPECT_TRUE(PaperValidationCases("unknown").empty());
}

TEST(Validate, CsvHasTheDocumentedColumns) {
  ValidationRow row{"robot_2dof", "intsmc", "tracking", {0, 20}, "e_q1", "rad", 0.0004, 0.2112, ""};
  const std::string csv = ValidateCsv({row});
  EXPECT_THAT(csv, StartsWith("plant,controller,scenario,window_start_s,window_end_s,signal,"
                              "rmse_paper,rmse_reproduced\n"));
  EXPECT_THAT(csv, HasSubstr("robot_2dof,intsmc,tracking,0,20,e_q1,0.0004,0.2112\n"));
}

TEST(Validate, EveryDifferenceIsExplained) {
  ValidationRow robot{"robot_2dof", "intsmc", "tracking", {5, 20}, "e_q1", "rad", 0.0004, 0.05, ""};
  EXPECT_THAT(ExplainDifference(robot, {}), HasSubstr("E17"));
  EXPECT_THAT(ExplainDifference(robot, {}), HasSubstr("0.091"));
  ValidationRow ntsmc{"hydraulic_axis", "ntsmc", "tracking", {0, 10}, "e_x_p", "m", 0.13, 0.03, ""};
  EXPECT_THAT(ExplainDifference(ntsmc, {}), HasSubstr("k0"));
  ValidationRow regulation{"hydraulic_axis", "intsmc", "regulation", {0, 10}, "e_x_p", "m", 0.08,
                           0.158, ""};
  EXPECT_THAT(ExplainDifference(regulation, {}), HasSubstr("horizon"));
}

// The sweep part of a note is measured: how far the sweeps of the same case, window and signal
// move the RMSE, the setting closest to the paper, and "unexplained" only where none reaches
// within 25 % of it.
TEST(Validate, SweepsSayWhatTheyExplain) {
  const ValidationRow row{"hydraulic_axis", "intsmc", "tracking", {0, 10}, "dde_x_p", "m/s^2",
                          0.05, 0.10, ""};
  const auto sweep = [](std::string setting, TimeWindow window, double dde) {
    return SweepRow{{"hydraulic_axis", "intsmc", "tracking", std::move(setting), {}, window,
                     {"e_x_p", "dde_x_p"}},
                    {0.02, dde},
                    "ok"};
  };
  // Away from the paper only: "none toward the paper", unexplained.
  std::string note = ExplainDifference(row, {sweep("Cs x 2", {0, 10}, 0.10),
                                             sweep("500 Hz hold", {0, 10}, 0.106)});
  EXPECT_THAT(note, HasSubstr("the 2 assumption sweeps of this case move it by at most 6.0 %, "
                              "none toward the paper"));
  EXPECT_THAT(note, HasSubstr("the rest of the gap is unexplained"));
  // A little toward: named, still unexplained. Another window does not count.
  note = ExplainDifference(row, {sweep("eps_sigma = 0.1", {0, 10}, 0.097),
                                 sweep("other window", {5, 10}, 0.05)});
  EXPECT_THAT(note, HasSubstr("1 assumption sweeps"));
  EXPECT_THAT(note, HasSubstr("closest to the paper: eps_sigma = 0.1 (ratio 1.94)"));
  EXPECT_THAT(note, HasSubstr("unexplained"));
  // One sweep reaches the paper: no "unexplained".
  note = ExplainDifference(row, {sweep("k0 = 0.5 1/s", {0, 10}, 0.055)});
  EXPECT_THAT(note, HasSubstr("closest to the paper: k0 = 0.5 1/s (ratio 1.10)"));
  EXPECT_THAT(note, Not(HasSubstr("unexplained")));
  // A failed sweep is not evidence.
  SweepRow failed = sweep("diverged", {0, 10}, 0.05);
  failed.status = "diverged";
  EXPECT_THAT(ExplainDifference(row, {failed}), Not(HasSubstr("assumption sweeps")));
}

TEST(Validate, MarkdownHasBothTables) {
  ValidationRow row{"robot_2dof", "intsmc", "tracking", {5, 20}, "e_q1", "rad", 0.0004, 0.0485, "n"};
  row.tight_change = 2e-5;
  SweepRow sweep{{"robot_2dof", "ntsmc", "tracking", "eps_sigma = 0.1", {}, {5, 20}, {"e_q1"}},
                 {0.01},
                 "ok"};
  SweepRow same_case{{"robot_2dof", "intsmc", "tracking", "eps_sigma = 0.1", {}, {5, 20}, {"e_q1"}},
                     {0.0481},
                     "ok",
                     3e-4};
  const std::string md = ValidateMarkdown({row}, {sweep, same_case});
  EXPECT_THAT(md, HasSubstr("| robot_2dof | intsmc | tracking | 5-20 s | e_q1 (rad) | 0.0004 | "
                            "0.0485 | 121.25 | 2e-05 | n |"));
  EXPECT_THAT(md, HasSubstr("| eps_sigma = 0.1 | 5-20 s | e_q1 0.0100 | 0 | ok |"));
  EXPECT_THAT(md, HasSubstr("e_q1 0.0481 (-0.8 %) | 0.0003 | ok |"));
  // The largest change at tighter tolerances over both tables is stated.
  EXPECT_THAT(md, HasSubstr("the largest relative change of any of them is 0.0003"));
}

}  // namespace
}  // namespace smctune
