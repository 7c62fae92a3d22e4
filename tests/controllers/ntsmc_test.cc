#include "smctune/controllers/ntsmc.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "smctune/core/config_error.h"
#include "smctune/core/signed_power.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

// See intsmc_test.cc for the derivation of the finite-difference tolerance.
constexpr double kFlowStep = 1e-6;
double FlowTolerance(double rate) { return 1e-6 * std::abs(rate) + 1e-7; }

TEST(Ntsmc, SecondOrderSurfaceAndReachingLaw) {
  const Ntsmc law(2, ControllerOptions{}, "rad");
  Gains g(3);
  g << 10, 1.001, 50;
  for (const auto& e : std::vector<std::vector<double>>{{1.9, 0.4}, {-0.3, 0.7}, {0.2, -1.5}}) {
    const LawOutput out = law.CalcLaw(e.data(), 0.1, nullptr, g.data(), nullptr);
    EXPECT_NEAR(out.sliding, e[0] + SignedPower(e[1], 1.001) / 10, 1e-15);
    // s' = (1/beta)(p/q)|e'|^(p/q-1) (d - K tanh(s/eps)) with d = 0 (docs/models.md, NTSMC).
    const double expected = 1.001 / 10 * AbsPower(e[1], 0.001) * -50 * std::tanh(out.sliding);
    EXPECT_NEAR(test::SlidingRateAlongFlow(law, g, e, {}, 0.1, kFlowStep), expected,
                FlowTolerance(expected));
  }
}

TEST(Ntsmc, ThirdOrderFilteredErrorExtension) {
  const Ntsmc law(3, ControllerOptions{}, "m");
  Gains g(4);
  g << 1 / 2.1, 1.001, 1.5, 10;
  const std::vector<double> e = {0.1, -0.2, 0.35};
  const LawOutput out = law.CalcLaw(e.data(), -1.2, nullptr, g.data(), nullptr);
  const double big_e = e[1] + 1.5 * e[0], big_e_dot = e[2] + 1.5 * e[1];
  EXPECT_NEAR(out.sliding, big_e + 2.1 * SignedPower(big_e_dot, 1.001), 1e-15);
  const double expected = 2.1 * 1.001 * AbsPower(big_e_dot, 0.001) * -10 * std::tanh(out.sliding);
  EXPECT_NEAR(test::SlidingRateAlongFlow(law, g, e, {}, -1.2, kFlowStep), expected,
              FlowTolerance(expected));
}

TEST(Ntsmc, BoundedNonSingularControl) {
  const Ntsmc law(3, ControllerOptions{}, "m");
  Gains g(4);
  g << 1 / 2.1, 1.5, 1.5, 10;
  const double e[3] = {0, 0, 0};
  EXPECT_EQ(law.CalcLaw(e, 0.7, nullptr, g.data(), nullptr).nu, 0.7);
}

TEST(Ntsmc, ValidatesGainsAndOrder) {
  const Ntsmc law(2, ControllerOptions{}, "rad");
  Gains g(3);
  g << 10, 2.0, 50;  // p/q must be < 2
  EXPECT_THAT(law.ValidateGains(g, "controller").messages(),
              ::testing::ElementsAre("controller.p_over_q = 2 violates: 1 < controller.p_over_q < 2"));
  EXPECT_THROW(Ntsmc(4, ControllerOptions{}, "m"), ConfigError);
  EXPECT_EQ(Ntsmc(3, ControllerOptions{}, "m").gain_specs()[2].name, "k0");
}

}  // namespace
}  // namespace smctune
