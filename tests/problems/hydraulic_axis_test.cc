#include "smctune/problems/hydraulic_axis.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/test_util.h"

namespace smctune {
namespace {

struct RandomAxisState {
  Eigen::Vector4d x;
  double u;
};

// Uniform over the stroke, |v| < 0.5 m/s, Pa < p1, p2 < Ps, |u| <= 10 V.
RandomAxisState Draw(std::mt19937& rng, const HydraulicAxis::Params& p) {
  std::uniform_real_distribution<double> unit(0, 1);
  const double pa = p.tank_pressure, ps = p.supply_pressure;
  return {Eigen::Vector4d(p.stroke * unit(rng), unit(rng) - 0.5, pa + (ps - pa) * unit(rng),
                          pa + (ps - pa) * unit(rng)),
          20 * unit(rng) - 10};
}

// docs/models.md, hydraulic axis: x3' of the 4-state model equals (-b x3 + phi(sgn u) u + psi)/(M +
// delta)
// to round-off. Both sides sum about ten products of magnitude up to S = (|b x3| + |phi u| +
// |psi|)/(M + delta), each with relative error ~eps, so |difference| <= 64 eps S.
TEST(HydraulicAxis, ThirdOrderIdentityAtRandomStates) {
  std::mt19937 rng(2024);
  double worst = 0;
  for (double transition : {0.0, 1e4}) {
    for (double delta : {0.0, 33.0, 60.0}) {
      HydraulicAxis::Params p;
      p.delta = delta;
      p.orifice_transition_pa = transition;
      const HydraulicAxis axis(p);
      for (int i = 0; i < 1000; ++i) {
        const auto s = Draw(rng, p);
        Eigen::Vector4d xdot;
        axis.CalcDerivatives(0, s.x, Eigen::VectorXd::Constant(1, s.u), xdot);
        const double m = p.mass + p.delta;
        const double x3dot_truth = (-p.friction * xdot[1] + p.a1 * xdot[2] - p.a2 * xdot[3]) / m;
        const double x3 = axis.Acceleration(s.x);
        const double phi_u = axis.Phi(s.x, s.u >= 0) * s.u;
        const double psi = axis.Psi(s.x);
        const double x3dot_form = (-p.friction * x3 + phi_u + psi) / m;
        const double scale = (std::abs(p.friction * x3) + std::abs(phi_u) + std::abs(psi)) / m;
        EXPECT_LE(std::abs(x3dot_truth - x3dot_form), 64 * 2.2e-16 * scale);
        worst = std::max(worst, std::abs(x3dot_truth - x3dot_form) / scale);
      }
    }
  }
  std::cout << "worst relative mismatch of the 3rd-order identity over 6000 states: " << worst
            << "\n";
}

TEST(HydraulicAxis, PhiIsPositiveInsideThePressureRange) {
  std::mt19937 rng(5);
  for (double transition : {0.0, 1e4}) {
    HydraulicAxis::Params p;
    p.orifice_transition_pa = transition;
    const HydraulicAxis axis(p);
    for (int i = 0; i < 2000; ++i) {
      const auto s = Draw(rng, p);
      EXPECT_GT(axis.Phi(s.x, true), 0);
      EXPECT_GT(axis.Phi(s.x, false), 0);
    }
  }
}

TEST(HydraulicAxis, OrificeRootGuardAndRegularisation) {
  HydraulicAxis::Params p;
  p.orifice_transition_pa = 0;
  const HydraulicAxis hard(p);
  EXPECT_EQ(hard.OrificeRoot(-5e5), 0.0);  // E16: no root of a negative pressure drop
  EXPECT_DOUBLE_EQ(hard.OrificeRoot(4e6), 2000.0);
  p.orifice_transition_pa = 1e4;
  const HydraulicAxis smooth(p);
  EXPECT_EQ(smooth.OrificeRoot(0.0), 0.0);
  EXPECT_DOUBLE_EQ(smooth.OrificeRoot(-1e6), -smooth.OrificeRoot(1e6));
  // dp / (dp^2 + dpt^2)^(1/4) = sqrt(dp) (1 - dpt^2 / (4 dp^2) + ...): 2.5e-5 relative at 1 MPa.
  EXPECT_NEAR(smooth.OrificeRoot(1e6) / 1000.0, 1.0, 2.6e-5);
}

// Reference values of an independent implementation: p1(0) = 2.2069 MPa, p2(0) = 4.1798 MPa for Pa
// = 0.9 MPa, 1.9309 / 3.6566 MPa for
// Pa = 0.3 MPa (quoted to 5e-5 MPa), the same for any delta since x3(0) = 0.
TEST(HydraulicAxis, InitialPressuresOfSteadyExtension) {
  for (double delta : {0.0, 60.0}) {
    for (auto [pa, p1, p2] : {std::tuple{9e5, 2.2069e6, 4.1798e6}, {3e5, 1.9309e6, 3.6566e6}}) {
      HydraulicAxis::Params p;
      p.delta = delta;
      p.tank_pressure = pa;
      const HydraulicAxis axis(p);
      const Eigen::Vector4d x = axis.InitialState(0.4, 0.005, 0.0);
      EXPECT_NEAR(x[2], p1, 50.0);
      EXPECT_NEAR(x[3], p2, 50.0);
      EXPECT_EQ(axis.Acceleration(x), 0.0);  // e''(0) = 0 exactly, as the paper's X0 says
      const double r2 = (p.a1 / p.a2) * (p.a1 / p.a2);
      EXPECT_NEAR((p.supply_pressure - x[2]) / (x[3] - pa), r2, 1e-9 * r2);
    }
  }
}

// A pre-load offset keeps the force balance: p2 + d, p1 + (A2/A1) d, x3(0) still exactly 0.
TEST(HydraulicAxis, PressureOffsetKeepsTheForceBalance) {
  const HydraulicAxis axis{HydraulicAxis::Params{}};
  const auto& p = axis.params();
  const Eigen::Vector4d base = axis.InitialState(0.4, 0.005, 0.0);
  for (double offset : {-1e6, 3e6}) {
    const Eigen::Vector4d x = axis.InitialState(0.4, 0.005, 0.0, offset);
    EXPECT_NEAR(x[3] - base[3], offset, 1e-9 * p.supply_pressure);
    EXPECT_NEAR(x[2] - base[2], p.a2 / p.a1 * offset, 1e-9 * p.supply_pressure);
    EXPECT_EQ(axis.Acceleration(x), 0.0);
  }
}

TEST(HydraulicAxis, SignOfTheInputFollowsW) {
  const auto run = test::PaperRun("hydraulic_axis", "intsmc", "tracking");
  const Plant& nominal = *run.plants.nominal;
  const auto& axis = dynamic_cast<const HydraulicAxis&>(nominal);
  Eigen::VectorXd x = run.scenario.x0, chain(3), u(1);
  nominal.CalcChainState(0, x, chain);
  for (double nu : {-3.0, -1e-3, 0.0, 1e-3, 3.0}) {
    ASSERT_TRUE(nominal.CalcInput(0, x, chain, Eigen::VectorXd::Constant(1, nu), u));
    const double w = axis.params().mass * nu + axis.params().friction * chain[2] - axis.Psi(x);
    EXPECT_EQ(u[0] > 0, w > 0);
    EXPECT_DOUBLE_EQ(u[0], w / axis.Phi(x, w >= 0));
  }
}

TEST(HydraulicAxis, TruthMovesTheExtraMassNominalDoesNot) {
  const auto run = test::PaperRun("hydraulic_axis", "intsmc", "tracking");
  const auto& truth = dynamic_cast<const HydraulicAxis&>(*run.plants.truth);
  const auto& nominal = dynamic_cast<const HydraulicAxis&>(*run.plants.nominal);
  EXPECT_EQ(truth.params().delta, 60);
  EXPECT_EQ(nominal.params().delta, 0);
  const Eigen::Vector4d x(0.5, 0.0, 5e6, 3e6);
  EXPECT_DOUBLE_EQ(truth.Acceleration(x) * 330, nominal.Acceleration(x) * 270);
}

}  // namespace
}  // namespace smctune
