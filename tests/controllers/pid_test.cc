// The PID (pid, pid_ff): its algebra per channel, and closed loops on a double integrator against
// the exact linear response, an independent integration of the saturated loop, and the
// feedforward's exact tracking.

#include "smctune/controllers/pid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <unsupported/Eigen/MatrixFunctions>

#include "smctune/config/run_config.h"
#include "smctune/controllers/controller_table.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

LawContext TwoJoints() {
  LawContext context;
  context.order = 2;
  context.outputs = {{"q1", "rad"}, {"q2", "rad"}};
  context.inputs = {{"tau1", "N*m"}, {"tau2", "N*m"}};
  return context;
}

TEST(Pid, EachChannelHasItsOwnGainsNamedAfterItsOutputWithUnits) {
  const Pid pid(TwoJoints(), {}, false);
  ASSERT_EQ(pid.num_gains(), 6);
  const std::vector<std::string> names = {"kp_q1", "ki_q1", "kd_q1", "kp_q2", "ki_q2", "kd_q2"};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(pid.gain_specs()[i].name, names[i]);
  EXPECT_EQ(pid.gain_specs()[0].unit, "N*m/rad");
  EXPECT_EQ(pid.gain_specs()[1].unit, "N*m/(rad*s)");
  EXPECT_EQ(pid.gain_specs()[2].unit, "N*m*s/rad");

  LawContext hydraulic = GenericLawContext(3, "m");
  hydraulic.inputs = {{"u", "V"}};
  const Pid ff(hydraulic, {}, true);
  ASSERT_EQ(ff.num_gains(), 6);  // kp ki kd kv ka kj: one channel, no suffix
  EXPECT_EQ(ff.gain_specs()[3].name, "kv");
  EXPECT_EQ(ff.gain_specs()[3].unit, "V*s/m");
  EXPECT_EQ(ff.gain_specs()[5].name, "kj");
  EXPECT_EQ(ff.gain_specs()[5].unit, "V*s^3/m");
  EXPECT_TRUE(ff.commands_input());
}

// u = -(kp e + ki xi + kd eta) + sum kff_k y_d^(k); xi' = e + (u - sat u) / kp;
// eta' = (e' - eta) / T_f; with channel c reading the c-th block of gains.
TEST(Pid, TheCommandAndStateRatesAreTheLawsOnEveryChannel) {
  ControllerOptions options;
  options.derivative_filter = 0.02;
  LawContext context = TwoJoints();
  const Pid pid(context, options, true);
  ASSERT_EQ(pid.num_gains(), 10);  // 2 x (kp ki kd kv ka)
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-2, 2), positive(0.1, 3), integral(0.1, 300);
  for (int trial = 0; trial < 400; ++trial) {
    std::vector<double> gains(10);
    for (double& g : gains) g = positive(rng);
    // ki T_f above kp on some trials: the tracking time is then T_f.
    gains[1] = gains[6] = integral(rng);
    const double e[2] = {u(rng), u(rng)}, yd[3] = {u(rng), u(rng), u(rng)};
    const double z[2] = {u(rng), u(rng)};
    LawPoint point;
    point.channel = trial % 2;
    point.e = e;
    point.yd = yd;
    point.z = z;
    point.input_direction = (trial / 2) % 2 == 0 ? 1.0 : -1.0;
    if (trial % 3 == 0) {
      point.input_lower = -0.5;
      point.input_upper = 0.7;
    }
    double zdot[2];
    const LawOutput out = pid.CalcLaw(point, gains.data(), zdot);
    const double* g = gains.data() + 5 * point.channel;
    const double d = point.input_direction;
    const double command =
        d * (-(g[0] * e[0] + g[1] * z[0] + g[2] * z[1]) + g[3] * yd[1] + g[4] * yd[2]);
    // Sums of five products of numbers up to 300 * 2: rounding below 1e-12.
    EXPECT_NEAR(out.nu, command, 1e-12);
    EXPECT_EQ(out.sliding, e[0]);
    const double excess = command - std::clamp(command, point.input_lower, point.input_upper);
    EXPECT_NEAR(zdot[0], e[0] + d * excess / std::max(g[0], g[1] * 0.02), 1e-12);
    EXPECT_DOUBLE_EQ(zdot[1], (e[1] - z[1]) / 0.02);
  }
}

SimulationResult RunPid(const std::string& file, const std::vector<std::string>& law) {
  std::vector<std::string> keys = {"plant.file=" + file, "controller.preset=none",
                                   "simulation.method=adams", "simulation.rel_tol=1e-11",
                                   "simulation.abs_tol=1e-13"};
  keys.insert(keys.end(), law.begin(), law.end());
  return test::SimulateRun(LoadRunConfig("", keys));
}

constexpr double kKp = 6, kKi = 4, kKd = 3, kTf = 0.05;
const std::vector<std::string> kGains = {"controller.name=pid", "controller.kp=6",
                                         "controller.ki=4", "controller.kd=3",
                                         "controller.derivative_filter=0.05"};

// Unsaturated, the loop [y, v, xi, eta]' = A [y, v, xi, eta] is linear; its exact solution is
// expm(A t) x0.
TEST(Pid, UnsaturatedOnTheDoubleIntegratorTheLoopIsTheLinearClosedForm) {
  const test::DoubleIntegratorSpec spec;  // limit 1000 N: never reached
  const SimulationResult r = RunPid(test::WriteDoubleIntegratorPlant("pid_linear", spec), kGains);
  ASSERT_TRUE(r.ok()) << r.message;
  Eigen::Matrix4d a;
  a << 0, 1, 0, 0,              //
      -kKp, 0, -kKi, -kKd,      // v' = u
      1, 0, 0, 0,               // xi' = e
      0, 1 / kTf, 0, -1 / kTf;  // eta' = (e' - eta) / T_f
  const Eigen::Vector4d x0(spec.y0, spec.v0, 0, 0);
  double worst = 0;
  const auto& tr = r.trajectory;
  ASSERT_EQ(tr.states.cols(), 4);
  for (Eigen::Index k = 0; k < tr.num_samples(); k += 10) {
    const Eigen::Vector4d exact = (a * tr.time[k]).exp() * x0;
    for (int j = 0; j < 4; ++j) worst = std::max(worst, std::abs(tr.states(k, j) - exact[j]));
    EXPECT_NEAR(tr.inputs(k, 0), -(kKp * exact[0] + kKi * exact[2] + kKd * exact[3]), 1e-7);
  }
  // Adams at rel_tol 1e-11 on O(1) states over ~10^3 steps: a global error of a few 1e-10;
  // 1e-8 leaves a decade and a half and fails a gain off by one part in 10^7.
  EXPECT_LT(worst, 1e-8);
}

// The saturated loop, integrated independently: the same equations written out here and
// integrated by classical RK4 at h = 1e-5 s.
TEST(Pid, SaturatedTheAntiWindupLoopMatchesAnIndependentIntegration) {
  test::DoubleIntegratorSpec spec;
  spec.input_limit = 0.5;  // the initial command -(6 * 0.3 + 3 * 0) = -1.8 N saturates
  spec.horizon_s = 4;
  const SimulationResult r =
      RunPid(test::WriteDoubleIntegratorPlant("pid_saturated", spec), kGains);
  ASSERT_TRUE(r.ok()) << r.message;
  const auto rhs = [&](const Eigen::Vector4d& x) {
    const double command = -(kKp * x[0] + kKi * x[2] + kKd * x[3]);
    const double applied = std::clamp(command, -spec.input_limit, spec.input_limit);
    return Eigen::Vector4d(x[1], applied, x[0] + (command - applied) / kKp, (x[1] - x[3]) / kTf);
  };
  Eigen::Vector4d x(spec.y0, spec.v0, 0, 0);
  const double h = 1e-5;
  const auto& tr = r.trajectory;
  double t = 0, worst = 0;
  bool saturated = false;
  for (Eigen::Index k = 0; k < tr.num_samples(); ++k) {
    while (t < tr.time[k] - 0.5 * h) {
      const Eigen::Vector4d k1 = rhs(x), k2 = rhs(x + 0.5 * h * k1), k3 = rhs(x + 0.5 * h * k2),
                            k4 = rhs(x + h * k3);
      x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      t += h;
    }
    for (int j = 0; j < 4; ++j) worst = std::max(worst, std::abs(tr.states(k, j) - x[j]));
    saturated = saturated || std::abs(tr.commands(k, 0)) > spec.input_limit + 0.1;
  }
  EXPECT_TRUE(saturated) << "the case must exercise the anti-windup";
  // RK4's error is O(h^4) = 1e-20 per unit time where the right-hand side is smooth; at each of
  // the few crossings of the saturation limit (a kink in u, whose step h does not see) it loses
  // O(h^2 * |jump of u'|) ~ 1e-10 * 10; CVODE's part is ~1e-10 as above. 1e-7 leaves three
  // decades and fails an anti-windup term off by 1 % (which moves the states by ~2e-4).
  EXPECT_LT(worst, 1e-7) << worst;
}

// On y'' = -u the control direction is taken from the model: the same gains give the mirror
// loop, the same y with the opposite input, bit for bit.
TEST(Pid, ANegativeInputGainReversesTheActionAndMirrorsTheLoop) {
  test::DoubleIntegratorSpec spec;
  spec.input_limit = 0.5;  // saturating: the anti-windup acts in the mirrored loop too
  spec.horizon_s = 4;
  const SimulationResult positive =
      RunPid(test::WriteDoubleIntegratorPlant("pid_positive", spec), kGains);
  spec.input_gain = -1;
  const SimulationResult negative =
      RunPid(test::WriteDoubleIntegratorPlant("pid_negative", spec), kGains);
  ASSERT_TRUE(positive.ok() && negative.ok()) << negative.message;
  ASSERT_EQ(positive.trajectory.num_samples(), negative.trajectory.num_samples());
  EXPECT_EQ(positive.trajectory.states, negative.trajectory.states);
  EXPECT_EQ(positive.trajectory.inputs, -negative.trajectory.inputs);
}

// With ka = 1 = 1 / b, the feedforward alone is the exact inverse of y'' = u: from a start on
// the reference the error stays 0 whatever the feedback gains.
TEST(Pid, FeedforwardOfTheReferenceAccelerationTracksTheDoubleIntegratorExactly) {
  test::DoubleIntegratorSpec spec;
  spec.reference[0] = "sin(2*t)";
  spec.reference[1] = "2*cos(2*t)";
  spec.reference[2] = "-4*sin(2*t)";
  spec.y0 = 0;
  spec.v0 = 2;
  const std::string file = test::WriteDoubleIntegratorPlant("pid_ff", spec);
  const SimulationResult r =
      RunPid(file, {"controller.name=pid_ff", "controller.kp=6", "controller.ki=4",
                    "controller.kd=3", "controller.kv=0", "controller.ka=1"});
  ASSERT_TRUE(r.ok()) << r.message;
  // The error is the integrator's alone: ~1e-10 at these tolerances (as above).
  EXPECT_LT(r.trajectory.errors.col(0).cwiseAbs().maxCoeff(), 1e-8);
  // Without feedforward the same PID lags the reference by far more.
  const SimulationResult feedback_only = RunPid(file, kGains);
  ASSERT_TRUE(feedback_only.ok());
  EXPECT_GT(feedback_only.trajectory.errors.col(0).cwiseAbs().maxCoeff(), 0.1);
}

}  // namespace
}  // namespace smctune
