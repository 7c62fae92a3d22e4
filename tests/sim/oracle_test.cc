// Independent check of the CVODE results (docs/accuracy.md): every plant x controller x scenario is
// integrated by a fixed-step classical RK4 written here (the test's oracle, not product code)
// and by CVODE Adams and BDF and ARKODE ERK; the RMSEs must agree within the oracle's own error
// estimate.

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "smctune/objective/metrics.h"
#include "smctune/sim/closed_loop.h"
#include "tests/sim/tolerances.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

struct Case {
  std::string plant, controller, scenario;
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.plant << "/" << c.controller << "/" << c.scenario; }

std::vector<Case> AllCases() {
  return {{"robot_2dof", "intsmc", "tracking"},     {"robot_2dof", "ntsmc", "tracking"},
          {"hydraulic_axis", "intsmc", "tracking"}, {"hydraulic_axis", "ntsmc", "tracking"},
          {"hydraulic_axis", "intsmc", "regulation"}, {"hydraulic_axis", "ntsmc", "regulation"}};
}

// RMSE of every error signal over the whole horizon, by RK4 with step dt. Continuous control is
// evaluated inside each stage; a zero-order hold (period a multiple of dt) is sampled at the
// start of the step that begins a period. The plant's switching times (robot disturbance at
// 10 s and 15 s) fall on the dt grid.
std::vector<double> Rk4Rmse(const RunConfig& run, double dt) {
  ClosedLoop loop(*run.plants.truth, *run.plants.nominal, *run.controller, run.gains,
                  *run.scenario.reference);
  const int n = loop.num_states(), m = loop.num_channels();
  const double period = run.simulation.control_period_s;
  const long steps = std::lround(run.scenario.horizon_s / dt);
  const long per_output = std::lround(run.simulation.output_interval_s / dt);
  const long per_sample = period > 0 ? std::lround(period / dt) : 0;
  Eigen::VectorXd y = loop.InitialState(run.scenario.x0), k1(n), k2(n), k3(n), k4(n), tmp(n), u(m);
  const double* held = per_sample > 0 ? u.data() : nullptr;
  std::vector<double> sum(static_cast<std::size_t>(m * loop.order()), 0.0);
  long count = 0;
  for (long step = 0; step <= steps; ++step) {
    const double t = static_cast<double>(step) * dt;
    if (per_sample > 0 && step % per_sample == 0) loop.CalcControl(t, y.data(), u.data());
    if (step % per_output == 0) {
      Eigen::VectorXd scratch(m);
      loop.CalcControl(t, y.data(), scratch.data());
      for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += std::pow(loop.errors()[static_cast<Eigen::Index>(i)], 2);
      ++count;
    }
    if (step == steps) break;
    loop.CalcDerivatives(t, y.data(), held, k1.data());
    tmp = y + 0.5 * dt * k1;
    loop.CalcDerivatives(t + 0.5 * dt, tmp.data(), held, k2.data());
    tmp = y + 0.5 * dt * k2;
    loop.CalcDerivatives(t + 0.5 * dt, tmp.data(), held, k3.data());
    tmp = y + dt * k3;
    loop.CalcDerivatives(t + dt, tmp.data(), held, k4.data());
    y += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  for (double& s : sum) s = std::sqrt(s / static_cast<double>(count));
  return sum;
}

class Oracle : public ::testing::TestWithParam<Case> {};

// Tolerance: the RK4 error estimated by step halving (Richardson, order 4: err(dt/2) ~
// |R(dt) - R(dt/2)| / 15), doubled, plus the CVODE error at the default tolerances. That is
// bounded by the convergence study's bound (the change to 100x tighter tolerances; the tighter
// run's own error is ~1 % of it when the error scales with the tolerance), so 1.01 x bound.
TEST_P(Oracle, CvodeAdamsAndBdfAgreeWithFixedStepRk4) {
  const Case& c = GetParam();
  const RunConfig run = test::PaperRun(c.plant, c.controller, c.scenario);
  const double dt = 1e-4;
  const auto coarse = Rk4Rmse(run, 2 * dt);
  const auto fine = Rk4Rmse(run, dt);
  for (IntegrationMethod method :
       {IntegrationMethod::kAdams, IntegrationMethod::kBdf, IntegrationMethod::kErk}) {
    RunConfig variant = test::PaperRun(c.plant, c.controller, c.scenario,
                                       {"simulation.method=" + std::string(ToString(method))});
    const auto result = test::SimulateRun(variant);
    ASSERT_TRUE(result.ok()) << result.message;
    const auto metrics = ComputeMetrics(result.trajectory, *run.plants.truth,
                                        {0, run.scenario.horizon_s});
    for (std::size_t i = 0; i < fine.size(); ++i) {
      const double rk4_error = std::abs(coarse[i] - fine[i]) / 15.0;
      const double tolerance = 2 * rk4_error + 1.01 * test::DefaultToleranceBound(c.plant, std::string(ToString(method))) * fine[i];
      EXPECT_NEAR(metrics.error_rmse[i], fine[i], tolerance)
          << c.plant << "/" << c.controller << "/" << c.scenario << " " << ToString(method)
          << " signal " << i;
      std::cout << c.plant << "/" << c.controller << "/" << c.scenario << " " << ToString(method)
                << " signal " << i << ": cvode " << metrics.error_rmse[i] << " rk4 " << fine[i]
                << " (rk4 error estimate " << rk4_error << ")\n";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllSeedCases, Oracle, ::testing::ValuesIn(AllCases()),
                         [](const auto& param_info) {
                           return param_info.param.plant + "_" + param_info.param.controller + "_" +
                                  param_info.param.scenario;
                         });

}  // namespace
}  // namespace smctune
