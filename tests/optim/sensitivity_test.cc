#include "smctune/optim/sensitivity.h"

#include <gtest/gtest.h>

#include <cmath>

namespace smctune {
namespace {

// r_k = g0 a_k + g1^2 b_k - c_k with x0 = ln g0 (log coordinate) and x1 = g1 (linear).
class Analytic : public LeastSquaresObjective {
 public:
  int num_parameters() const override { return 2; }
  int num_residuals() const override { return 3; }
  Eigen::VectorXd lower_bounds() const override { return Eigen::Vector2d(-5, 0.01); }
  Eigen::VectorXd upper_bounds() const override { return Eigen::Vector2d(5, 10); }
  bool Residuals(const Eigen::VectorXd& x, Eigen::VectorXd* r) override {
    const double g0 = std::exp(x[0]), g1 = x[1];
    *r = g0 * a + g1 * g1 * b - c;
    return true;
  }
  double Cost(const Eigen::VectorXd& x) override {
    Eigen::VectorXd r;
    Residuals(x, &r);
    return 0.5 * r.squaredNorm();
  }
  Eigen::Vector3d a{1.0, -2.0, 0.5}, b{0.3, 0.1, -1.0}, c{1.0, 1.0, 1.0};
};

// Central differences with h = 1e-6 max(|x|, 1): truncation ~h^2 |r'''| < 1e-11, round-off
// ~eps |r| / h ~ 1e-10; tolerance 1e-7 relative to the analytic values.
TEST(Sensitivity, MatchesTheAnalyticJacobianAndLogSensitivities) {
  Analytic f;
  const double g0 = 1.7, g1 = 0.8;
  const Eigen::Vector2d x(std::log(g0), g1), gains(g0, g1);
  SensitivityResult s;
  ASSERT_TRUE(AnalyseSensitivity(f, x, gains, {1.0, gains[1]}, 1e-6, 1e-3, &s));
  const Eigen::Vector3d r = g0 * f.a + g1 * g1 * f.b - f.c;
  const double cost = 0.5 * r.squaredNorm();
  const Eigen::Vector3d dr_dx0 = g0 * f.a, dr_dg1 = 2 * g1 * f.b;
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(s.jacobian(k, 0), dr_dx0[k], 1e-7 * dr_dx0.norm());
    EXPECT_NEAR(s.jacobian(k, 1), dr_dg1[k], 1e-7 * dr_dg1.norm());
  }
  const double expected0 = r.dot(dr_dx0) / cost;       // d ln J / d ln g0
  const double expected1 = g1 * r.dot(dr_dg1) / cost;  // d ln J / d ln g1
  EXPECT_NEAR(s.log_sensitivity[0], expected0, 1e-7 * std::abs(expected0));
  EXPECT_NEAR(s.log_sensitivity[1], expected1, 1e-7 * std::abs(expected1));
  EXPECT_NEAR(s.cost, cost, 1e-15);
  EXPECT_TRUE(s.poorly_determined.empty());
  EXPECT_GE(s.singular_values[0], s.singular_values[1]);
}

// r = [g0 + g1 - 1, 2 (g0 + g1) - 3]: only g0 + g1 is determined. In ln g the scaled Jacobian is
// [1, 2]^T [g0, g1], of rank one; its null direction is (g1, -g0) / |.|.
class Collinear : public LeastSquaresObjective {
 public:
  int num_parameters() const override { return 2; }
  int num_residuals() const override { return 2; }
  Eigen::VectorXd lower_bounds() const override { return Eigen::Vector2d(0, 0); }
  Eigen::VectorXd upper_bounds() const override { return Eigen::Vector2d(5, 5); }
  bool Residuals(const Eigen::VectorXd& x, Eigen::VectorXd* r) override {
    *r = Eigen::Vector2d(x[0] + x[1] - 1, 2 * (x[0] + x[1]) - 3);
    return true;
  }
  double Cost(const Eigen::VectorXd& x) override {
    Eigen::VectorXd r;
    Residuals(x, &r);
    return 0.5 * r.squaredNorm();
  }
};

TEST(Sensitivity, FindsThePoorlyDeterminedDirection) {
  Collinear f;
  const Eigen::Vector2d x(0.5, 2.0);
  SensitivityResult s;
  ASSERT_TRUE(AnalyseSensitivity(f, x, x, {x[0], x[1]}, 1e-6, 1e-3, &s));
  ASSERT_EQ(s.poorly_determined.size(), 1u);
  EXPECT_EQ(s.poorly_determined[0], 1);
  EXPECT_GT(s.condition_number, 1e8);
  const Eigen::Vector2d null_direction = Eigen::Vector2d(2.0, -0.5).normalized();
  EXPECT_NEAR(std::abs(s.directions.col(1).dot(null_direction)), 1.0, 1e-9);
  // The determined direction carries sqrt(5) |(g0, g1)|.
  EXPECT_NEAR(s.singular_values[0], std::sqrt(5.0) * x.norm(), 1e-6);
}

}  // namespace
}  // namespace smctune
