#include "smctune/report/trajectory_csv.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sstream>

#include "tests/test_util.h"

namespace smctune {
namespace {

using ::testing::ElementsAre;

TEST(UnitSuffix, AsciiUnitsBecomeIdentifiers) {
  EXPECT_EQ(UnitSuffix("rad/s^2"), "rad_per_s2");
  EXPECT_EQ(UnitSuffix("N*m"), "N_m");
  EXPECT_EQ(UnitSuffix("1"), "");
  EXPECT_EQ(ColumnName({"p1", "Pa"}), "p1_Pa");
}

TEST(TrajectoryCsv, HydraulicColumnsCarrySiUnits) {
  const auto run = test::PaperRun("hydraulic_axis", "intsmc", "tracking");
  EXPECT_THAT(TrajectoryColumns(*run.plants.truth, *run.controller),
              ElementsAre("t_s", "x_p_m", "v_m_per_s", "p1_Pa", "p2_Pa", "z1_x_p_m", "x_p_ref_m",
                          "e_x_p_m", "de_x_p_m_per_s", "dde_x_p_m_per_s2", "u_V",
                          "u_cmd_V", "sliding_x_p_m_per_s"));
}

TEST(TrajectoryCsv, RowsRoundTripTheTrajectory) {
  const auto run = test::PaperRun("robot_2dof", "ntsmc", "tracking", {"scenario.horizon_s=0.5"});
  const auto result = test::SimulateRun(run);
  ASSERT_TRUE(result.ok());
  const std::string csv = TrajectoryCsv(result.trajectory, *run.plants.truth, *run.controller);
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line,
            "t_s,q1_rad,q2_rad,dq1_rad_per_s,dq2_rad_per_s,q1_ref_rad,q2_ref_rad,e_q1_rad,"
            "de_q1_rad_per_s,e_q2_rad,de_q2_rad_per_s,tau1_N_m,tau2_N_m,tau1_cmd_N_m,tau2_cmd_N_m,"
            "sliding_q1_rad,sliding_q2_rad");
  long rows = 0;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string field;
    std::vector<double> values;
    while (std::getline(fields, field, ',')) values.push_back(std::stod(field));
    ASSERT_EQ(values.size(), 17u);
    // %.10g keeps 10 significant digits: relative round-trip error <= 5e-10.
    EXPECT_NEAR(values[0], result.trajectory.time[rows], 5e-10);
    EXPECT_NEAR(values[7], result.trajectory.errors(rows, 0),
                5e-10 * std::abs(result.trajectory.errors(rows, 0)) + 1e-300);
    EXPECT_NEAR(values[11], result.trajectory.inputs(rows, 0),
                5e-10 * std::abs(result.trajectory.inputs(rows, 0)) + 1e-300);
    EXPECT_NEAR(values[13], result.trajectory.commands(rows, 0),
                5e-10 * std::abs(result.trajectory.commands(rows, 0)) + 1e-300);
    ++rows;
  }
  EXPECT_EQ(rows, 501);
}

}  // namespace
}  // namespace smctune
