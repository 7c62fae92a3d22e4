// The acceptance checks (docs/accuracy.md, Acceptance) that need a closed-loop simulation (the
// algebraic ones are in
// tests/problems and tests/controllers).
//
// Tolerances. The spec quotes its RMSEs to three decimals, so the quoted value stands for an
// interval of half a unit in the last digit (5e-4); our own numerical error at the default
// tolerances (tests/sim/tolerances.h, from convergence_test.cc) is added. A reproduction outside
// that interval would mean a model coded differently from the reference implementation's.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/sim/tolerances.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

constexpr double kQuotedHalfUnit = 5e-4;
double Tolerance(double quoted, const std::string& plant) {
  return kQuotedHalfUnit + test::DefaultToleranceBound(plant, "adams") * quoted;
}

TEST(Acceptance, RobotIntsmcRmseOverTheWholeHorizon) {
  const auto run = test::PaperRun("robot_2dof", "intsmc", "tracking");
  const auto r = test::SimulateRun(run);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(test::ErrorRmse(run, r, "e_q1", 0, 20), 0.211, Tolerance(0.211, "robot_2dof"));
  EXPECT_NEAR(test::ErrorRmse(run, r, "e_q2", 0, 20), 0.156, Tolerance(0.156, "robot_2dof"));
  // docs/accuracy.md also quotes 0.049 / 0.039 rad over 5-20 s.
  EXPECT_NEAR(test::ErrorRmse(run, r, "e_q1", 5, 20), 0.049, Tolerance(0.049, "robot_2dof"));
  EXPECT_NEAR(test::ErrorRmse(run, r, "e_q2", 5, 20), 0.039, Tolerance(0.039, "robot_2dof"));
}

TEST(Acceptance, RobotNtsmcRmse) {
  const auto run = test::PaperRun("robot_2dof", "ntsmc", "tracking");
  const auto r = test::SimulateRun(run);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(test::ErrorRmse(run, r, "e_q1", 0, 20), 0.223, Tolerance(0.223, "robot_2dof"));
  EXPECT_NEAR(test::ErrorRmse(run, r, "e_q2", 0, 20), 0.172, Tolerance(0.172, "robot_2dof"));
  EXPECT_NEAR(test::ErrorRmse(run, r, "e_q1", 5, 20), 0.064, Tolerance(0.064, "robot_2dof"));
}

// docs/accuracy.md: x_p RMSE about 0.018 m with continuous control; the 1 kHz hold raises it by
// about 4 %
// and the NTSMC's by about 14 % (sampling, not the solver, causes the shift).
TEST(Acceptance, HydraulicTrackingIntsmcAndTheEffectOfSampling) {
  const auto continuous = test::PaperRun("hydraulic_axis", "intsmc", "tracking",
                                         {"simulation.control_period_s=0"});
  const auto rc = test::SimulateRun(continuous);
  ASSERT_TRUE(rc.ok()) << rc.message;
  const double xp_continuous = test::ErrorRmse(continuous, rc, "e_x_p", 0, 10);
  EXPECT_NEAR(xp_continuous, 0.018, Tolerance(0.018, "hydraulic_axis"));

  const auto sampled = test::PaperRun("hydraulic_axis", "intsmc", "tracking");
  ASSERT_EQ(sampled.simulation.control_period_s, 1e-3);
  const auto rs = test::SimulateRun(sampled);
  ASSERT_TRUE(rs.ok());
  EXPECT_NEAR(test::ErrorRmse(sampled, rs, "e_x_p", 0, 10), 0.019, Tolerance(0.019, "hydraulic_axis"));
  // "about 4 %": the reference figures 0.018 -> 0.019 bound the ratio to [1.0, 1.1].
  const double ratio = test::ErrorRmse(sampled, rs, "e_x_p", 0, 10) / xp_continuous;
  EXPECT_GT(ratio, 1.0);
  EXPECT_LT(ratio, 1.1);
}

TEST(Acceptance, HydraulicRegulationNeedsTheGuard) {
  // Without the eps_s guard, Eq. 14 is singular at t = 0 because e''(0) = 0 exactly.
  for (const char* period : {"0", "0.001"}) {
    auto run = test::PaperRun("hydraulic_axis", "intsmc", "regulation",
                              {"controller.singularity_guard=0",
                               std::string("simulation.control_period_s=") + period});
    const auto r = test::SimulateRun(run);
    EXPECT_EQ(r.status, SimulationStatus::kSingularControl) << period;
    EXPECT_EQ(r.t_reached, 0.0);
    EXPECT_THAT(r.message, ::testing::HasSubstr("singular_control at t = 0 s"));
  }
  // With the guard it runs; |u| <= ~1.8 V and 2.1 MPa < p1, p2 < 11.9 MPa (docs/models.md,
  // hydraulic axis).
  const auto guarded = test::PaperRun("hydraulic_axis", "intsmc", "regulation");
  const auto r = test::SimulateRun(guarded);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_LT(r.trajectory.inputs.cwiseAbs().maxCoeff(), 1.85);
  const auto pressures = r.trajectory.states.middleCols(2, 2);
  EXPECT_GT(pressures.minCoeff(), 2.05e6);
  EXPECT_LT(pressures.maxCoeff(), 11.95e6);
  EXPECT_NEAR(test::ErrorRmse(guarded, r, "e_x_p", 0, 10), 0.158, Tolerance(0.158, "hydraulic_axis"));
}

}  // namespace
}  // namespace smctune
