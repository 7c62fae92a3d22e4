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

TEST(Effort, CommandExcessAndRangeScale) {
  Eigen::VectorXd t(5), u(5);
  t << 0, 1, 2, 3, 4;
  u << 0.5, 9.7, -0.2, 3, 12;  // the last point lies outside the window [0, 3]
  EXPECT_EQ(CommandExcess(t, u, 0, 9, {0, 3}), 9.7 - 9.0);
  EXPECT_EQ(CommandExcess(t, u, -1, 10, {0, 3}), 0.0);
  EXPECT_EQ(RangeScale(0, 9), 4.5);
  EXPECT_EQ(RangeScale(-24, 24), 24);
  EXPECT_EQ(RangeScale(0, HUGE_VAL), 1);     // no finite non-zero end: 1 input unit
  EXPECT_EQ(RangeScale(-HUGE_VAL, 5), 5);
  EXPECT_EQ(RangeScale(-HUGE_VAL, HUGE_VAL), 1);
}

// The command's extremes between the samples count for max |u| (clamped: the applied input) and
// the excess over the range, inside the window only; RMS, variation and saturation stay the
// samples'. Without anything between the samples (extremes equal to the samples) the result is
// ComputeEffort's with CommandExcess's.
TEST(Effort, TheCommandBetweenTheSamplesCountsForThePeakAndTheRange) {
  Eigen::VectorXd t(5), u(5), cmd(5), low(5), high(5);
  t << 0, 1, 2, 3, 4;
  cmd << 0.5, 9.7, -0.2, 3, 12;
  u << 0.5, 9, 0, 3, 9;               // clamp to [0, 9]
  low << 0.5, 9.7, -3, 3, 12;         // a dip to -3 after t = 2 s
  high << 0.5, 9.7, -0.2, 14, 30;     // a spike to 14 after t = 3 s; 30 after the window
  const InputEffort plain = ComputeInputEffort(t, u, cmd, cmd, 0, 9, {0, 3});
  const InputEffort grid = ComputeEffort(t, u, 0, 9, {0, 3});
  EXPECT_EQ(plain.max_abs, grid.max_abs);
  EXPECT_EQ(plain.command_excess, CommandExcess(t, cmd, 0, 9, {0, 3}));
  EXPECT_EQ(plain.command_min, -0.2);
  EXPECT_EQ(plain.command_max, 9.7);
  const InputEffort e = ComputeInputEffort(t, u, low, high, 0, 9, {0, 3});
  EXPECT_EQ(e.command_min, -3);
  EXPECT_EQ(e.command_max, 14);
  EXPECT_EQ(e.command_excess, 14 - 9);
  EXPECT_EQ(e.command_excess_fraction, 5 / 4.5);
  EXPECT_EQ(e.max_abs, 9);  // the applied input saturates at 9
  EXPECT_EQ(e.rms, grid.rms);
  EXPECT_EQ(e.total_variation_per_s, grid.total_variation_per_s);
  EXPECT_EQ(e.saturated_fraction, grid.saturated_fraction);
  const InputEffort wide = ComputeInputEffort(t, u, low, high, -20, 20, {0, 3});
  EXPECT_EQ(wide.max_abs, 14);  // not saturated: the spike is applied
  EXPECT_EQ(wide.command_excess, 0);
  EXPECT_EQ(ComputeInputEffort(t, u, low, high, -1, 9, {0, 3}).command_excess, 14 - 9);
  EXPECT_EQ(ComputeInputEffort(t, u, low, high, -1, 20, {0, 3}).command_excess, 3 - 1);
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

// ---- Error measures and requirements against closed forms ---------------------------------

// The trapezoid rule's error on a grid of step h over [a, b] is at most (b - a) h^2 max|f''| / 12;
// for |sin t| and t sin t on [0, pi] with h = 1e-3, max|f''| <= 2 + pi: below 1.4e-6.
constexpr double kTrapezoidBound = 1.4e-6;

TEST(MeasureError, IaeItaeAndMaxOfAHalfSineHaveTheirClosedForms) {
  const double h = 1e-3, pi = std::acos(-1.0);
  const int n = static_cast<int>(std::round(pi / h));
  Eigen::VectorXd t(n + 1), e(n + 1);
  for (int k = 0; k <= n; ++k) {
    t[k] = pi * k / n;
    e[k] = -std::sin(t[k]);  // the sign must not matter
  }
  const TimeWindow w{0, pi};
  EXPECT_NEAR(MeasureError(ErrorMeasure::kIae, t, e, w), 2.0, kTrapezoidBound);    // int sin = 2
  EXPECT_NEAR(MeasureError(ErrorMeasure::kItae, t, e, w), pi, kTrapezoidBound);    // int t sin = pi
  // max |sin| = 1 at pi/2; the nearest grid point is within h/2: 1 - cos(h/2) < h^2/8.
  EXPECT_NEAR(MeasureError(ErrorMeasure::kMaxAbs, t, e, w), 1.0, h * h / 8);
  EXPECT_EQ(MeasureError(ErrorMeasure::kRmse, t, e, w), Rmse(t, e, w));
}

// Step response of y'' + 2 zeta w y' + w^2 y = w^2 from rest: overshoot exp(-pi zeta / sqrt(1 -
// zeta^2)) at t = pi / w_d, |e(t)| = exp(-zeta w t) |cos(w_d t - phi)| / sqrt(1 - zeta^2).
struct StepResponse {
  double zeta = 0.3, w = 2.0;
  double wd() const { return w * std::sqrt(1 - zeta * zeta); }
  double y(double t) const {
    return 1 - std::exp(-zeta * w * t) *
                   (std::cos(wd() * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd() * t));
  }
};

TEST(ComputeResponse, OvershootSettlingMaxAndFinalErrorOfASecondOrderStep) {
  const StepResponse s;
  const double h = 1e-4, end = 10;
  const int n = static_cast<int>(std::round(end / h));
  Eigen::VectorXd t(n + 1), y(n + 1), r = Eigen::VectorXd::Ones(n + 1);
  for (int k = 0; k <= n; ++k) {
    t[k] = end * k / n;
    y[k] = s.y(t[k]);
  }
  const double band = 0.02, after = 3.0;
  const ResponseMetrics m = ComputeResponse(t, y, r, {0, end}, band, after);
  // Overshoot: the grid misses the peak by at most h/2, where y - 1 drops by <= |y''| h^2 / 8
  // with |y''| <= w^2 = 4.
  const double overshoot = std::exp(-std::acos(-1.0) * s.zeta / std::sqrt(1 - s.zeta * s.zeta));
  EXPECT_NEAR(m.overshoot, overshoot, 4 * h * h / 8);
  // Settling: the last time |e| = band, found by bisection on the closed form between the last
  // grid point outside the band and the next; the metric is that next grid point (within h).
  double last_out = 0;
  for (int k = 0; k <= n; ++k) {
    if (std::abs(1 - s.y(t[k])) > band) last_out = t[k];
  }
  double lo = last_out, hi = last_out + h;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (std::abs(1 - s.y(mid)) > band ? lo : hi) = mid;
  }
  EXPECT_GE(m.settling_time_s, lo - 1e-12);
  EXPECT_LE(m.settling_time_s, lo + h + 1e-12);
  // Envelope check of the closed form: |e| <= exp(-zeta w t) / sqrt(1 - zeta^2) <= band for
  // t >= ln(1 / (band sqrt(1 - zeta^2))) / (zeta w).
  EXPECT_LE(m.settling_time_s,
            std::log(1 / (band * std::sqrt(1 - s.zeta * s.zeta))) / (s.zeta * s.w) + h);
  // Max |e| after 3 s: a dense independent sample of the closed form (1e6 points).
  double max_after = 0;
  for (int k = 0; k <= 1000000; ++k) {
    const double tk = after + (end - after) * k / 1e6;
    max_after = std::max(max_after, std::abs(1 - s.y(tk)));
  }
  EXPECT_NEAR(m.max_error, max_after, 4 * h * h / 8 + 1e-12);
  EXPECT_NEAR(m.final_error, std::abs(1 - s.y(end)), 1e-15);
}

TEST(ComputeResponse, OvershootIsUndefinedWithoutAStepAndSettlingIsTheWindowIfNeverSettled) {
  Eigen::VectorXd t(3), y(3), r(3);
  t << 0, 1, 2;
  y << 0.5, 0.7, 0.1;
  r << 0.5, 0.5, 0.5;
  const ResponseMetrics m = ComputeResponse(t, y, r, {0, 2}, 0.1, 0);
  EXPECT_TRUE(std::isnan(m.overshoot));
  EXPECT_EQ(m.settling_time_s, 2.0);  // |e| = 0.4 at the last sample
  EXPECT_DOUBLE_EQ(m.max_error, 0.4);
  EXPECT_DOUBLE_EQ(m.final_error, 0.4);
}

}  // namespace
}  // namespace smctune
