#include "smctune/report/validate.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace smctune {
namespace {

using ::testing::HasSubstr;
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
  EXPECT_THAT(ExplainDifference(robot), HasSubstr("E17"));
  EXPECT_THAT(ExplainDifference(robot), HasSubstr("0.091"));
  ValidationRow ntsmc{"hydraulic_axis", "ntsmc", "tracking", {0, 10}, "e_x_p", "m", 0.13, 0.03, ""};
  EXPECT_THAT(ExplainDifference(ntsmc), HasSubstr("k0"));
  ValidationRow regulation{"hydraulic_axis", "intsmc", "regulation", {0, 10}, "e_x_p", "m", 0.08,
                           0.158, ""};
  EXPECT_THAT(ExplainDifference(regulation), HasSubstr("horizon"));
}

TEST(Validate, MarkdownHasBothTables) {
  ValidationRow row{"robot_2dof", "intsmc", "tracking", {0, 20}, "e_q1", "rad", 0.0004, 0.2112, "n"};
  SweepRow sweep{{"robot_2dof", "ntsmc", "tracking", "eps_sigma = 0.1", {}, {5, 20}, "e_q1"}, 0.01, "ok"};
  const std::string md = ValidateMarkdown({row}, {sweep});
  EXPECT_THAT(md, HasSubstr("| robot_2dof | intsmc | tracking | 0-20 s | e_q1 (rad) | 0.0004 | "
                            "0.2112 | 528.00 | n |"));
  EXPECT_THAT(md, HasSubstr("eps_sigma = 0.1"));
}

}  // namespace
}  // namespace smctune
