// Convergence study of the default integrator settings: every RMSE and effort metric of every
// seed case, with Adams, BDF and ERK, at the default tolerances against 100x tighter ones
// (rel_tol and abs_tol / 100). The stated bound (tests/sim/tolerances.h) is what the other
// tests (oracle, acceptance) and the docs rely on.

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "smctune/objective/metrics.h"
#include "tests/sim/tolerances.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

struct Case {
  std::string plant, controller, scenario;
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.plant << "/" << c.controller << "/" << c.scenario; }

class Convergence : public ::testing::TestWithParam<Case> {};

TEST_P(Convergence, DefaultTolerancesAgreeWithHundredfoldTighter) {
  const Case& c = GetParam();
  for (const char* method : {"adams", "bdf", "erk"}) {
  const double bound = test::DefaultToleranceBound(c.plant, method);
  const std::string m = std::string("simulation.method=") + method;
  const RunConfig run = test::PaperRun(c.plant, c.controller, c.scenario, {m});
  const RunConfig tight = test::PaperRun(
      c.plant, c.controller, c.scenario,
      {m, "simulation.rel_tol=" + FormatNumber(run.simulation.rel_tol / 100),
       "simulation.abs_tol=" + FormatNumber(run.simulation.abs_tol / 100)});
  const auto a = test::SimulateRun(run), b = test::SimulateRun(tight);
  ASSERT_TRUE(a.ok() && b.ok());
  const TimeWindow window{0, run.scenario.horizon_s};
  const auto ma = ComputeMetrics(a.trajectory, *run.plants.truth, window);
  const auto mb = ComputeMetrics(b.trajectory, *run.plants.truth, window);
  double worst = 0;
  for (std::size_t i = 0; i < ma.error_rmse.size(); ++i) {
    const double change = std::abs(ma.error_rmse[i] - mb.error_rmse[i]) / mb.error_rmse[i];
    EXPECT_LT(change, bound) << "rmse " << i;
    worst = std::max(worst, change);
  }
  for (std::size_t j = 0; j < ma.effort.size(); ++j) {
    for (auto [x, y] : {std::pair{ma.effort[j].max_abs, mb.effort[j].max_abs},
                        std::pair{ma.effort[j].rms, mb.effort[j].rms}}) {
      EXPECT_LT(std::abs(x - y) / y, bound) << "effort " << j;
      worst = std::max(worst, std::abs(x - y) / y);
    }
  }
  std::cout << c.plant << "/" << c.controller << "/" << c.scenario << " " << method
            << ": worst relative change " << worst << " (bound " << bound << "); steps "
            << a.stats.steps << " vs " << b.stats.steps << "\n";
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllSeedCases, Convergence,
    ::testing::Values(Case{"robot_2dof", "intsmc", "tracking"}, Case{"robot_2dof", "ntsmc", "tracking"},
                      Case{"hydraulic_axis", "intsmc", "tracking"},
                      Case{"hydraulic_axis", "ntsmc", "tracking"},
                      Case{"hydraulic_axis", "intsmc", "regulation"},
                      Case{"hydraulic_axis", "ntsmc", "regulation"}),
    [](const auto& param_info) {
      return param_info.param.plant + "_" + param_info.param.controller + "_" + param_info.param.scenario;
    });

}  // namespace
}  // namespace smctune
