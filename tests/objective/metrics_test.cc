#include "smctune/objective/metrics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace smctune {
namespace {

Eigen::VectorXd Grid(int n, double dt) {
  Eigen::VectorXd t(n);
  for (int k = 0; k < n; ++k) t[k] = k * dt;
  return t;
}

TEST(Rmse, SineOverWholePeriodsIsOneOverRootTwo) {
  // A uniform grid of N points per period: mean of sin^2 = 1/2 exactly (up to round-off) when
  // the window holds whole periods and one end point is left out.
  const Eigen::VectorXd t = Grid(2001, 1e-3);
  const Eigen::VectorXd s = (2 * M_PI * t.array()).sin();
  EXPECT_NEAR(Rmse(t, s, {0, 1.999}), 1 / std::sqrt(2.0), 1e-12);
}

TEST(Rmse, WindowIsClosedAtBothEnds) {
  const Eigen::VectorXd t = Grid(11, 0.1);
  Eigen::VectorXd e = Eigen::VectorXd::Zero(11);
  e[2] = 3;  // t = 0.2
  e[5] = 4;  // t = 0.5
  // [0.2, 0.5] holds 4 points: sqrt((9 + 16) / 4) = 2.5.
  EXPECT_DOUBLE_EQ(Rmse(t, e, {0.2, 0.5}), 2.5);
  EXPECT_TRUE(std::isnan(Rmse(t, e, {2.0, 3.0})));
}

TEST(Effort, PeakRmsVariationAndSaturation) {
  const Eigen::VectorXd t = Grid(5, 0.25);  // 0 .. 1 s
  Eigen::VectorXd u(5);
  u << 0, 10, -10, 10, 2;
  const InputEffort e = ComputeEffort(t, u, -10, 10, {0, 1});
  EXPECT_EQ(e.max_abs, 10);
  EXPECT_DOUBLE_EQ(e.rms, std::sqrt((0 + 100 + 100 + 100 + 4) / 5.0));
  EXPECT_DOUBLE_EQ(e.total_variation_per_s, (10 + 20 + 20 + 8) / 1.0);
  EXPECT_DOUBLE_EQ(e.saturated_fraction, 3.0 / 5.0);
}

TEST(Window, ValidationNamesKeys) {
  EXPECT_TRUE(FindViolations(TimeWindow{0, 10}, 10, "metrics").empty());
  EXPECT_THAT(FindViolations(TimeWindow{5, 4}, 10, "metrics").messages(),
              ::testing::ElementsAre(::testing::HasSubstr("metrics.window_end_s = 4 violates")));
  EXPECT_FALSE(FindViolations(TimeWindow{0, 11}, 10, "metrics").empty());
}

TEST(ErrorSignal, NamesAndUnits) {
  const SignalInfo y{"x_p", "m"};
  EXPECT_EQ(ErrorSignal(y, 0).name, "e_x_p");
  EXPECT_EQ(ErrorSignal(y, 1).unit, "m/s");
  EXPECT_EQ(ErrorSignal(y, 2).name, "dde_x_p");
  EXPECT_EQ(ErrorSignal(y, 2).unit, "m/s^2");
}

}  // namespace
}  // namespace smctune
