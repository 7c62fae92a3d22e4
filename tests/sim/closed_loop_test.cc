#include "smctune/sim/closed_loop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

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

// The loop keeps its last evaluation for a call at the same (t, y), bit for bit; any other t or y
// (a sign of zero too) is evaluated anew. Each result must be a fresh loop's.
TEST(ClosedLoop, ARepeatedPointKeepsItsEvaluationAndAnyOtherPointIsFresh) {
  for (const char* scenario : {"tracking", "regulation"}) {
    const auto run = test::PaperRun("hydraulic_axis", "intsmc", scenario);
    ClosedLoop loop = Make(run);
    const Eigen::VectorXd y0 = loop.InitialState(run.scenario.x0);
    Eigen::VectorXd y1 = y0, y2 = y0, y3 = y0;
    y1[1] = 0.02;  // velocity
    y2[4] = 1e-3;  // the integral: z' does not depend on it, the check must not assume so
    y3[3] = -0.0;  // x0's pressure offset is +0
    const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 0.5);
    struct Point {
      double t;
      const Eigen::VectorXd* y;
      bool law;  // EvaluateLaw (diagnostics and z') or the held input's right-hand side
    };
    const Point points[] = {{0.25, &y0, true},  {0.25, &y0, false}, {0.25, &y1, false},
                            {0.25, &y1, true},  {0.25, &y2, false}, {0.5, &y2, false},
                            {0.5, &y2, true},   {0.5, &y3, false},  {0.5, &y3, false},
                            {0.25, &y0, false}, {0.25, &y0, true}};
    for (const Point& p : points) {
      ClosedLoop fresh = Make(run);
      Eigen::VectorXd got(5), want(5);
      if (p.law) {
        ASSERT_EQ(loop.EvaluateLaw(p.t, p.y->data()), fresh.EvaluateLaw(p.t, p.y->data()));
        EXPECT_EQ(loop.nu(), fresh.nu());
        EXPECT_EQ(loop.sliding(), fresh.sliding());
      }
      loop.CalcDerivatives(p.t, p.y->data(), u.data(), got.data());
      fresh.CalcDerivatives(p.t, p.y->data(), u.data(), want.data());
      EXPECT_EQ(std::memcmp(got.data(), want.data(), sizeof(double) * 5), 0)
          << scenario << " t=" << p.t << "\n" << got.transpose() << "\n" << want.transpose();
      EXPECT_EQ(loop.errors(), fresh.errors());
      EXPECT_EQ(loop.reference(), fresh.reference());
    }
  }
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
