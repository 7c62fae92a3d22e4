#include "smctune/sim/closed_loop.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/test_util.h"

namespace smctune {
namespace {

ClosedLoop Make(const RunConfig& run) {
  return ClosedLoop(*run.plants.truth, *run.plants.nominal, *run.controller, run.gains,
                    *run.scenario.reference);
}

TEST(ClosedLoop, ContinuousControlEqualsHoldingTheSameInput) {
  const auto run = test::PaperRun("robot_2dof", "intsmc", "tracking");
  ClosedLoop loop = Make(run);
  Eigen::VectorXd y = loop.InitialState(run.scenario.x0);
  y[4] = 0.1;  // some integral state
  Eigen::VectorXd u(2), a(6), b(6);
  ASSERT_EQ(loop.CalcControl(0.3, y.data(), u.data()), ControlStatus::kOk);
  loop.CalcDerivatives(0.3, y.data(), nullptr, a.data());
  loop.CalcDerivatives(0.3, y.data(), u.data(), b.data());
  EXPECT_EQ(a, b);
  // z' of the INTSMC is its integrand, not a function of u.
  EXPECT_NE(a[4], 0.0);
}

TEST(ClosedLoop, ErrorsAreMeasuredMinusReference) {
  const auto run = test::PaperRun("hydraulic_axis", "intsmc", "tracking");
  ClosedLoop loop = Make(run);
  const Eigen::VectorXd y = loop.InitialState(run.scenario.x0);
  Eigen::VectorXd u(1);
  loop.CalcControl(0.0, y.data(), u.data());
  // e(0) = 0.4 - 0.3, e'(0) = 0.005 - 0.3, e''(0) = 0 - 0.
  EXPECT_NEAR(loop.errors()[0], 0.1, 1e-15);
  EXPECT_NEAR(loop.errors()[1], 0.005 - 0.3, 1e-15);
  EXPECT_EQ(loop.errors()[2], 0.0);
}

TEST(ClosedLoop, InputIsSaturated) {
  const auto run = test::PaperRun("hydraulic_axis", "intsmc", "tracking", {"controller.K=1e6"});
  ClosedLoop loop = Make(run);
  const Eigen::VectorXd y = loop.InitialState(run.scenario.x0);
  Eigen::VectorXd u(1);
  ASSERT_EQ(loop.CalcControl(0.0, y.data(), u.data()), ControlStatus::kOk);
  EXPECT_EQ(std::abs(u[0]), 10.0);
}

TEST(ClosedLoop, UnguardedEquation14IsSingularAtTheRegulationStart) {
  const auto run = test::PaperRun("hydraulic_axis", "intsmc", "regulation",
                                  {"controller.singularity_guard=0"});
  ClosedLoop loop = Make(run);
  const Eigen::VectorXd y = loop.InitialState(run.scenario.x0);
  Eigen::VectorXd u(1), ydot(5);
  EXPECT_EQ(loop.CalcControl(0.0, y.data(), u.data()), ControlStatus::kSingularLaw);
  EXPECT_EQ(loop.CalcDerivatives(0.0, y.data(), nullptr, ydot.data()), ControlStatus::kSingularLaw);
}

}  // namespace
}  // namespace smctune
