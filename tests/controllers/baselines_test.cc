// The conventional baselines (smc_bl, sta): the law's algebra on the nominal chain, and closed
// loops on a double integrator against what the law makes of it.

#include "smctune/controllers/baselines.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "smctune/config/run_config.h"
#include "smctune/core/signed_power.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

// On the nominal chain y^(n) = nu, e^(n) = nu - y_d^(n), so the surface's rate is
//   n = 2: s' = e'' + lambda e',   n = 3: s' = e''' + 2 lambda e'' + lambda^2 e'.
double SurfaceRate(int n, const double* e, double nu, double yd_n, double lambda) {
  const double top = nu - yd_n;
  return n == 2 ? top + lambda * e[1] : top + 2 * lambda * e[2] + lambda * lambda * e[1];
}
double Surface(int n, const double* e, double lambda) {
  return n == 2 ? e[1] + lambda * e[0] : e[2] + 2 * lambda * e[1] + lambda * lambda * e[0];
}

TEST(SmcBoundaryLayer, TheSurfaceObeysTheSaturatedSwitchingLaw) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int n : {2, 3}) {
    const SmcBoundaryLayer law(n, {}, "m");
    ASSERT_EQ(law.num_gains(), 3);
    for (int k = 0; k < 200; ++k) {
      const double e[3] = {u(rng), u(rng), u(rng)}, yd_n = u(rng);
      const double gains[3] = {0.5 + std::abs(u(rng)), 0.1 + std::abs(u(rng)), 0.1 + std::abs(u(rng))};
      const LawOutput out = law.CalcLaw(e, yd_n, nullptr, gains, nullptr);
      const double s = Surface(n, e, gains[0]);
      EXPECT_NEAR(out.sliding, s, 1e-14);
      // s' = -K sat(s / phi): linear inside the layer, -K sgn(s) outside. The terms cancel to
      // rounding of numbers up to ~20.
      const double expected = -gains[1] * std::clamp(s / gains[2], -1.0, 1.0);
      EXPECT_NEAR(SurfaceRate(n, e, out.nu, yd_n, gains[0]), expected, 1e-13) << n;
    }
  }
}

TEST(SuperTwisting, TheSurfaceAndItsIntegralObeyTheSuperTwistingLaw) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-2, 2);
  ControllerOptions options;
  options.smoothing_width = 0.3;
  for (int n : {2, 3}) {
    const SuperTwisting law(n, options, "rad");
    ASSERT_EQ(law.num_internal_states(), 1);
    EXPECT_EQ(law.internal_state_time_exponent(0), n);
    for (int k = 0; k < 200; ++k) {
      const double e[3] = {u(rng), u(rng), u(rng)}, yd_n = u(rng), z = u(rng);
      const double gains[3] = {0.5 + std::abs(u(rng)), 0.1 + std::abs(u(rng)), 0.1 + std::abs(u(rng))};
      double zdot = 0, zdot_alone = 0;
      const LawOutput out = law.CalcLaw(e, yd_n, &z, gains, &zdot);
      const double s = Surface(n, e, gains[0]);
      // s' = -k1 sig(s)^(1/2) + v, v' = -k2 tanh(s / eps_sigma).
      EXPECT_NEAR(SurfaceRate(n, e, out.nu, yd_n, gains[0]), -gains[1] * SignedPower(s, 0.5) + z,
                  1e-13);
      EXPECT_DOUBLE_EQ(zdot, -gains[2] * std::tanh(s / 0.3));
      law.CalcInternalDerivatives(e, &z, gains, &zdot_alone);
      EXPECT_EQ(zdot, zdot_alone) << "bit for bit, as the simulator requires";
    }
  }
}

// y'' = u from y = 0.3, y' = -0.2, the reference at 0: e = y.
std::string DoubleIntegratorFile() {
  return test::WriteDoubleIntegratorPlant("baselines", test::DoubleIntegratorSpec{});
}

SimulationResult RunLaw(const std::string& file, const std::vector<std::string>& law) {
  std::vector<std::string> keys = {"plant.file=" + file, "controller.preset=none",
                                   "simulation.method=adams", "simulation.rel_tol=1e-11",
                                   "simulation.abs_tol=1e-13"};
  keys.insert(keys.end(), law.begin(), law.end());
  return SimulateRun(LoadRunConfig("", keys));
}

// Inside the boundary layer the loop is linear: s = s0 exp(-a t), a = K / phi, and e' + lambda e
// = s gives e(t) = C exp(-lambda t) + D exp(-a t), D = s0 / (lambda - a), C = e0 - D.
TEST(SmcBoundaryLayer, InsideTheLayerTheDoubleIntegratorFollowsTheLinearClosedForm) {
  const double lambda = 2, K = 4, phi = 1, e0 = 0.3, de0 = -0.2;
  const double s0 = de0 + lambda * e0, a = K / phi;  // |s0| = 0.4 < phi: inside all along
  const SimulationResult r = RunLaw(DoubleIntegratorFile(),
                                 {"controller.name=smc_bl", "controller.lambda=2",
                                  "controller.K=4", "controller.phi=1"});
  ASSERT_TRUE(r.ok()) << r.message;
  const double D = s0 / (lambda - a), C = e0 - D;
  double worst = 0;
  for (Eigen::Index k = 0; k < r.trajectory.num_samples(); ++k) {
    const double t = r.trajectory.time[k];
    const double exact = C * std::exp(-lambda * t) + D * std::exp(-a * t);
    worst = std::max(worst, std::abs(r.trajectory.errors(k, 0) - exact));
    EXPECT_NEAR(r.trajectory.sliding(k, 0), s0 * std::exp(-a * t), 1e-8);
  }
  // Adams at rel_tol 1e-11 on O(0.3) states over ~10^3 steps: a global error of a few 1e-10 at
  // most; 1e-8 leaves two decades and still fails a law off by one part in 10^7.
  EXPECT_LT(worst, 1e-8);
}

// Unperturbed, the super-twisting loop brings s toward rest, and the v the integrator carries is the integral of -k2 tanh(s / eps_sigma) along the run (trapezoid on the
// 1 ms grid).
TEST(SuperTwisting, OnTheDoubleIntegratorTheIntegralStateIsTheLawsIntegralAndSConverges) {
  const double k2 = 3, eps = 0.05;
  const SimulationResult r = RunLaw(DoubleIntegratorFile(),
                                 {"controller.name=sta", "controller.lambda=2", "controller.k1=3",
                                  "controller.k2=3", "controller.smoothing_width=0.05"});
  ASSERT_TRUE(r.ok()) << r.message;
  const auto& tr = r.trajectory;
  ASSERT_EQ(tr.states.cols(), 3);  // y, v and the law's integral
  double integral = 0, worst = 0;
  for (Eigen::Index k = 1; k < tr.num_samples(); ++k) {
    const double h = tr.time[k] - tr.time[k - 1];
    integral -= 0.5 * h * k2 * (std::tanh(tr.sliding(k - 1, 0) / eps) + std::tanh(tr.sliding(k, 0) / eps));
    worst = std::max(worst, std::abs(tr.states(k, 2) - integral));
  }
  // The trapezoid's error is h^2 / 12 * T * max |d^2/dt^2 (k2 tanh(s / eps))|: with the output
  // step h = 1 ms, T = 5 s and that second derivative below ~1e3 (|s'| <~ 2, |s''| <~ 20,
  // eps = 0.05), 4e-4; a v that missed a step of the law would be off by k2 h = 3e-3 at least.
  EXPECT_LT(worst, 4e-4) << worst;
  // It settles (s from 0.4; measured 9.5e-5 at 5 s, the smoothed law's linear tail near 0).
  const Eigen::Index last = tr.num_samples() - 1;
  EXPECT_LT(std::abs(tr.sliding(last, 0)), 1e-3 * 0.4);
}

}  // namespace
}  // namespace smctune
