#include "smctune/problems/robot_2dof.h"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cmath>
#include <random>

#include "smctune/problems/plant_table.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

constexpr double kPi = 3.14159265358979323846;

Robot2Dof::Params Variant(Robot2Dof::ModelVariant v, double g = 9.81) {
  Robot2Dof::Params p;
  p.model_variant = v;
  p.g = g;
  return p;
}

TEST(Robot2Dof, InertiaDeterminantFormula) {
  const Robot2Dof robot(Robot2Dof::Params{});
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (int i = 0; i < 100; ++i) {
    Eigen::Vector4d x(angle(rng), angle(rng), 0, 0);
    Eigen::Matrix2d d;
    robot.CalcInertia(x, &d);
    const double s2 = std::sin(x[1]);
    EXPECT_NEAR(d.determinant(), 0.8 * 1.0 * 0.64 * (0.5 + 0.8 * s2 * s2), 1e-13);
    EXPECT_GT(d.determinant(), 0);
  }
}

// Power balance with tau = 0 and g = 0: dE/dt = q'^T (D'/2 - C) q' must vanish (D' - 2C is
// skew-symmetric). The corrected Coriolis terms (E4) satisfy it, the printed ones do not.
// D' by a central difference along q' (h = 1e-6; D is a trigonometric polynomial, truncation
// ~h^2 < 1e-11, round-off ~eps/h ~ 2e-10): tolerance 1e-8.
double PowerImbalance(const Robot2Dof& robot, const Eigen::Vector4d& x) {
  constexpr double h = 1e-6;
  Eigen::Matrix2d d_plus, d_minus;
  Eigen::Vector4d xp = x, xm = x;
  xp.head<2>() += h * x.tail<2>();
  xm.head<2>() -= h * x.tail<2>();
  robot.CalcInertia(xp, &d_plus);
  robot.CalcInertia(xm, &d_minus);
  const Eigen::Matrix2d d_dot = (d_plus - d_minus) / (2 * h);
  const Eigen::Vector2d qd = x.tail<2>();
  return qd.dot(0.5 * d_dot * qd - robot.CalcBias(x));
}

TEST(Robot2Dof, CorrectedCoriolisConservesEnergyAsPublishedDoesNot) {
  const Robot2Dof corrected(Variant(Robot2Dof::ModelVariant::kCorrected, 0.0));
  const Robot2Dof published(Variant(Robot2Dof::ModelVariant::kAsPublished, 0.0));
  const Eigen::Vector4d x(0.3, 1.1, 0.7, -1.3);
  EXPECT_NEAR(PowerImbalance(corrected, x), 0.0, 1e-8);
  EXPECT_GT(std::abs(PowerImbalance(published, x)), 0.1);
}

// G = dV/dq with V = g [(m1+m2) L1 sin q1 + m2 L2 sin(q1+q2)]: the corrected G1 (E3) is the
// gradient, the printed one (cos q2) is not. Central differences, h = 1e-6: tolerance 1e-7.
TEST(Robot2Dof, CorrectedGravityIsAPotentialGradient) {
  const double q1 = 0.4, q2 = -0.9, h = 1e-6;
  auto potential = [](double a, double b) {
    return 9.81 * ((0.5 + 0.8) * 1.0 * std::sin(a) + 0.8 * 0.8 * std::sin(a + b));
  };
  const double dv_dq1 = (potential(q1 + h, q2) - potential(q1 - h, q2)) / (2 * h);
  const double dv_dq2 = (potential(q1, q2 + h) - potential(q1, q2 - h)) / (2 * h);
  const Eigen::Vector4d x(q1, q2, 0, 0);
  const Eigen::Vector2d g_corrected = Robot2Dof(Variant(Robot2Dof::ModelVariant::kCorrected)).CalcBias(x);
  const Eigen::Vector2d g_published = Robot2Dof(Variant(Robot2Dof::ModelVariant::kAsPublished)).CalcBias(x);
  EXPECT_NEAR(g_corrected[0], dv_dq1, 1e-7);
  EXPECT_NEAR(g_corrected[1], dv_dq2, 1e-7);
  EXPECT_GT(std::abs(g_published[0] - dv_dq1), 1.0);
}

TEST(Robot2Dof, ReferenceIsEquation18) {
  const auto run = test::PaperRun("robot_2dof", "intsmc", "tracking");
  double out[6];
  for (double t : {0.0, 1.3, 7.7, 19.0}) {
    run.scenario.reference->Evaluate(t, 2, out);
    EXPECT_NEAR(out[0], -kPi / 2 + 0.92 * (1 - std::cos(1.26 - t / 2)), 1e-14);
    EXPECT_NEAR(out[1], -0.46 * std::sin(1.26 - t / 2), 1e-14);
    EXPECT_NEAR(out[2], 0.23 * std::cos(1.26 - t / 2), 1e-14);
    EXPECT_NEAR(out[3], -kPi / 5 + 0.92 * (1 - std::cos(1.26 - t)), 1e-14);
    EXPECT_NEAR(out[4], -0.92 * std::sin(1.26 - t), 1e-14);
    EXPECT_NEAR(out[5], 0.92 * std::cos(1.26 - t), 1e-14);
  }
  run.scenario.reference->Evaluate(0.0, 2, out);
  // Reference value of an independent implementation: theta_d(0) = [-0.93215, 0.01033] (5
  // decimals).
  EXPECT_NEAR(out[0], -0.93215, 5e-6);
  EXPECT_NEAR(out[3], 0.01033, 5e-6);
}

TEST(Robot2Dof, DisturbanceWindowAndNominalModel) {
  const auto run = test::PaperRun("robot_2dof", "intsmc", "tracking");
  const auto& truth = dynamic_cast<const Robot2Dof&>(*run.plants.truth);
  const auto& nominal = dynamic_cast<const Robot2Dof&>(*run.plants.nominal);
  EXPECT_EQ(truth.Disturbance(9.99), 0.0);
  EXPECT_DOUBLE_EQ(truth.Disturbance(12.0), 10 * std::sin(36.0));
  EXPECT_EQ(truth.Disturbance(15.01), 0.0);
  EXPECT_EQ(truth.DiscontinuityTimes(), (std::vector<double>{10, 15}));
  EXPECT_EQ(nominal.Disturbance(12.0), 0.0);  // the controller does not know d
  EXPECT_TRUE(nominal.DiscontinuityTimes().empty());
  const auto scaled = test::PaperRun("robot_2dof", "intsmc", "tracking", {"scenario.m2_scale=1.2"});
  EXPECT_DOUBLE_EQ(dynamic_cast<const Robot2Dof&>(*scaled.plants.truth).params().m2, 0.96);
  EXPECT_DOUBLE_EQ(dynamic_cast<const Robot2Dof&>(*scaled.plants.nominal).params().m2, 0.8);
}

// docs/models.md, robot: both controllers cancel f and b exactly, so with plant and controller
// sharing
// the model the joint errors do not depend on the E3/E4 typos; the torques do.
// (1) Algebraically: the closed-loop accelerations are q'' = nu + d for both variants, equal to
// round-off (eps times the torque-to-acceleration ratio, < 1e-12 here).
TEST(Robot2Dof, BothVariantsGiveTheSameClosedLoopAcceleration) {
  const Robot2Dof corrected(Variant(Robot2Dof::ModelVariant::kCorrected));
  const Robot2Dof published(Variant(Robot2Dof::ModelVariant::kAsPublished));
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> unit(-2, 2);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector4d x(unit(rng), unit(rng), unit(rng), unit(rng));
    const Eigen::Vector2d nu(unit(rng), unit(rng));
    Eigen::VectorXd chain(4), u_c(2), u_p(2), xdot_c(4), xdot_p(4);
    corrected.CalcChainState(0, x, chain);
    corrected.CalcInput(0, x, chain, nu, u_c);
    published.CalcInput(0, x, chain, nu, u_p);
    corrected.CalcDerivatives(0, x, u_c, xdot_c);
    published.CalcDerivatives(0, x, u_p, xdot_p);
    EXPECT_NEAR(xdot_c[2], nu[0], 1e-12);
    EXPECT_NEAR(xdot_p[2], nu[0], 1e-12);
    EXPECT_NEAR(xdot_c[3], nu[1], 1e-12);
    EXPECT_NEAR(xdot_p[3], nu[1], 1e-12);
  }
}

// (2) Along whole simulations: identical right-hand sides up to round-off, so the trajectories
// differ only where round-off changes the adaptive step sequence, i.e. by the integration
// error. At rel_tol = 1e-10 that is below 1e3 rel_tol (the closed-form bound of
// tests/sim/simulate_test.cc); the torques differ by newton-metres.
TEST(Robot2Dof, CorrectedAndAsPublishedErrorTrajectoriesAreIdentical) {
  for (const char* controller : {"intsmc", "ntsmc"}) {
    const std::vector<std::string> tight = {"simulation.rel_tol=1e-10", "simulation.abs_tol=1e-12"};
    const auto corrected = test::PaperRun("robot_2dof", controller, "tracking", tight);
    auto published_keys = tight;
    published_keys.push_back("plant.model_variant=as_published");
    const auto published = test::PaperRun("robot_2dof", controller, "tracking", published_keys);
    const auto a = test::SimulateRun(corrected);
    const auto b = test::SimulateRun(published);
    ASSERT_TRUE(a.ok() && b.ok());
    ASSERT_EQ(a.trajectory.num_samples(), b.trajectory.num_samples());
    const double error_gap = (a.trajectory.errors - b.trajectory.errors).cwiseAbs().maxCoeff();
    EXPECT_LE(error_gap, 1e3 * 1e-10) << controller;
    const double torque_gap = (a.trajectory.inputs - b.trajectory.inputs).cwiseAbs().maxCoeff();
    EXPECT_GT(torque_gap, 1.0) << controller;  // the variants are really different models
  }
}

}  // namespace
}  // namespace smctune
