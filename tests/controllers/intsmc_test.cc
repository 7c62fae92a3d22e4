#include "smctune/controllers/intsmc.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <thread>

#include "smctune/controllers/controller_table.h"
#include "smctune/core/config_error.h"
#include "smctune/core/signed_power.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

using ::testing::HasSubstr;

Gains PaperHydraulicGains() {
  Gains g(6);
  g << 2.1, 4.7, 1.5, 1.001, 3, 10;
  return g;
}

TEST(Intsmc, AlphaRecursionAndTable4Values) {
  const auto a = Intsmc::Alphas(1.001, 3);
  // Independent values of the recursion: alpha2 = 1.002002, alpha3 = 1.004012 (7 digits: half-unit
  // 5e-7).
  EXPECT_NEAR(a[1], 1.002002, 5e-7);
  EXPECT_NEAR(a[2], 1.004012, 5e-7);
  // The closed form equals the recursion alpha_i = alpha_{i-1} / (2 - alpha_{i-1}).
  const auto b = Intsmc::Alphas(1.1, 3);
  EXPECT_NEAR(b[1], b[0] / (2 - b[0]), 1e-15);
  EXPECT_NEAR(b[2], b[1] / (2 - b[1]), 1e-15);
}

TEST(Intsmc, AdmissibilityBoundE9) {
  EXPECT_DOUBLE_EQ(Intsmc::Alpha1UpperBound(2), 4.0 / 3.0);
  EXPECT_DOUBLE_EQ(Intsmc::Alpha1UpperBound(3), 8.0 / 7.0);
  const Intsmc law(3, ControllerOptions{}, "m");
  Gains g = PaperHydraulicGains();
  EXPECT_TRUE(law.ValidateGains(g, "controller").empty());
  g[3] = 1.2;  // alpha3 = 1.2 / (4 - 3.6) = 3 > 2
  const auto v = law.ValidateGains(g, "controller");
  ASSERT_EQ(v.messages().size(), 1u);
  EXPECT_THAT(v.messages()[0], HasSubstr("controller.alpha1 = 1.2 violates"));
  EXPECT_THAT(v.messages()[0], HasSubstr("E9"));
  g[3] = 1.0;
  EXPECT_FALSE(law.ValidateGains(g, "controller").empty());
  g = PaperHydraulicGains();
  g[0] = -1;
  g[5] = 0;
  EXPECT_EQ(law.ValidateGains(g, "controller").messages().size(), 2u);
}

TEST(Intsmc, RejectsUnsupportedOrdersAndOptions) {
  EXPECT_THROW(Intsmc(1, ControllerOptions{}, "m"), ConfigError);
  ControllerOptions bad;
  bad.smoothing_width = 0;
  EXPECT_THAT([&] { Intsmc(2, bad, "m"); },
              ::testing::ThrowsMessage<ConfigError>(HasSubstr("controller.smoothing_width = 0")));
}

TEST(Intsmc, IntegrandIsTheSumOfSignedPowers) {
  const Intsmc law(3, ControllerOptions{}, "m");
  const Gains g = PaperHydraulicGains();
  const double e[3] = {-0.2, 0.3, -0.05};
  const double z[1] = {0.01};
  double zdot[1];
  law.CalcLaw(e, 0.0, z, g.data(), zdot);
  const auto a = Intsmc::Alphas(1.001, 3);
  const double expected = 2.1 * SignedPower(-0.05, a[0]) + 4.7 * SignedPower(0.3, a[1]) +
                          1.5 * SignedPower(-0.2, a[2]);
  EXPECT_NEAR(zdot[0], expected, 1e-15);
}

// The law remembers alpha_i of the last alpha1 per thread: gain sets that alternate on one thread
// (and laws of two orders) must each give what they give first on a thread of their own, to the
// bit (nu, sigma and z').
TEST(Intsmc, AlternatingGainSetsGiveEachItsOwnLaw) {
  const Intsmc third(3, ControllerOptions{}, "m"), fourth(4, ControllerOptions{}, "m");
  Gains a = PaperHydraulicGains(), b = a, c(7);
  b[3] = 1.02;  // alpha1
  c << 2.1, 4.7, 1.5, 0.8, 1.001, 3.0, 10.0;
  const double e[4] = {-0.2, 0.3, -0.05, 0.02};
  const double z[1] = {0.01};
  struct Out {
    double nu, sliding, zdot;
  };
  const auto law = [&](const Intsmc& l, const Gains& g) {
    double zdot[1];
    const LawOutput out = l.CalcLaw(e, 0.1, z, g.data(), zdot);
    return Out{out.nu, out.sliding, zdot[0]};
  };
  const auto alone = [&](const Intsmc& l, const Gains& g) {
    Out out{};
    std::thread([&] { out = law(l, g); }).join();
    return out;
  };
  const auto same = [](const Out& x, const Out& y) { return std::memcmp(&x, &y, sizeof x) == 0; };
  const Out a0 = alone(third, a), b0 = alone(third, b), c0 = alone(fourth, c);
  EXPECT_FALSE(same(a0, b0));
  Gains d = c;
  d[4] = 1.05;
  law(fourth, d);  // this thread's alpha_4 is now another alpha1's, whatever ran before
  EXPECT_FALSE(same(law(fourth, d), c0));
  for (int round = 0; round < 2; ++round) {
    EXPECT_TRUE(same(law(third, a), a0)) << round;
    EXPECT_TRUE(same(law(fourth, c), c0)) << round;  // a's alpha1 1.001, n = 4
    EXPECT_TRUE(same(law(third, b), b0)) << round;
    EXPECT_TRUE(same(law(third, a), a0)) << round;
  }
}

// Along the exact error flow, Eq. 5/14 make the sliding variable obey (docs/models.md, INTSMC; Eq.
// 15)
//   published, n >= 3:  sigma' = -c1 alpha1 |e^(n-1)|^(alpha1-1) K tanh(sigma/eps)
//                       (guard inactive: |e^(n-1)| > eps_s; Eq. 15 with d = 0),
//   non-singular / n=2: sigma' = -(1 + c1 alpha1 |e^(n-1)|^(alpha1-1)) K tanh(sigma/eps).
// Central differences with h = 1e-6 s: truncation ~h^2 |sigma'''| < 1e-10, round-off
// ~eps |sigma| / h < 1e-8 for |sigma| < 50; tolerance 1e-6 relative plus 1e-7 absolute.
constexpr double kFlowStep = 1e-6;
double FlowTolerance(double rate) { return 1e-6 * std::abs(rate) + 1e-7; }

TEST(Intsmc, SlidingDynamicsSecondOrder) {
  const Intsmc law(2, ControllerOptions{}, "rad");
  Gains g(5);
  g << 0.1, 0.1, 1.001, 10, 50;
  for (const auto& e : std::vector<std::vector<double>>{{1.9, 0.4}, {-0.3, 0.7}, {0.2, -1.5}}) {
    const std::vector<double> z = {0.05};
    double zdot[1];
    const double sigma = law.CalcLaw(e.data(), 0.23, z.data(), g.data(), zdot).sliding;
    const double expected =
        -(1 + 0.1 * 1.001 * AbsPower(e[1], 0.001)) * 50 * std::tanh(sigma / 1.0);
    EXPECT_NEAR(test::SlidingRateAlongFlow(law, g, e, z, 0.23, kFlowStep), expected,
                FlowTolerance(expected));
  }
}

TEST(Intsmc, SlidingDynamicsThirdOrderBothSurfaces) {
  const Gains g = PaperHydraulicGains();
  const std::vector<double> e = {0.1, -0.2, 0.35}, z = {-0.02};
  for (IntsmcSurface surface : {IntsmcSurface::kPublished, IntsmcSurface::kNonsingular}) {
    ControllerOptions options;
    options.surface = surface;
    const Intsmc law(3, options, "m");
    double zdot[1];
    const double sigma = law.CalcLaw(e.data(), -1.2, z.data(), g.data(), zdot).sliding;
    const double factor = 2.1 * 1.001 * AbsPower(e[2], 0.001);
    const double gain = surface == IntsmcSurface::kPublished ? factor : 1.0 + factor;
    const double expected = -gain * 10 * std::tanh(sigma);
    EXPECT_NEAR(test::SlidingRateAlongFlow(law, g, e, z, -1.2, kFlowStep), expected,
                FlowTolerance(expected))
        << ToString(surface);
  }
}

TEST(Intsmc, Eq14IsSingularOnlyWithoutTheGuard) {
  const Gains g = PaperHydraulicGains();
  const double e[3] = {0.4, 0.005, 0.0};  // regulation at t = 0: e'' = 0 exactly
  const double z[1] = {0.0};
  double zdot[1];
  ControllerOptions unguarded;
  unguarded.singularity_guard = 0;
  EXPECT_FALSE(std::isfinite(Intsmc(3, unguarded, "m").CalcLaw(e, 0, z, g.data(), zdot).nu));
  EXPECT_TRUE(std::isfinite(Intsmc(3, ControllerOptions{}, "m").CalcLaw(e, 0, z, g.data(), zdot).nu));
  ControllerOptions nonsingular = unguarded;
  nonsingular.surface = IntsmcSurface::kNonsingular;
  EXPECT_TRUE(std::isfinite(Intsmc(3, nonsingular, "m").CalcLaw(e, 0, z, g.data(), zdot).nu));
}

TEST(Intsmc, SecondOrderLawIsNonSingularAtZeroRate) {
  const Intsmc law(2, ControllerOptions{}, "rad");
  Gains g(5);
  g << 0.1, 0.1, 1.001, 10, 50;
  const double e[2] = {0.0, 0.0}, z[1] = {0.0};
  double zdot[1];
  const LawOutput out = law.CalcLaw(e, 0.5, z, g.data(), zdot);
  EXPECT_EQ(out.nu, 0.5);  // at rest on the reference: nu = y_d''
  EXPECT_EQ(out.sliding, 0.0);
}

TEST(Intsmc, GainSpecsAreOrderedAndSearchRangesAdmissible) {
  for (int order : {2, 3, 5}) {
    const Intsmc law(order, ControllerOptions{}, "m");
    ASSERT_EQ(law.num_gains(), order + 3);
    EXPECT_EQ(law.gain_specs()[static_cast<std::size_t>(order)].name, "alpha1");
    for (const auto& s : law.gain_specs()) {
      EXPECT_LT(s.lower, s.search_lower) << s.name;
      EXPECT_LT(s.search_lower, s.search_upper) << s.name;
      EXPECT_LT(s.search_upper, s.upper) << s.name;
      if (s.log_scale) {
        EXPECT_GT(s.search_lower, 0) << s.name;
      }
    }
  }
}

// intsmc_ns is the INTSMC with the non-singular surface fixed, whatever controller.surface says:
// the same law as intsmc with surface = nonsingular (equal outputs, bit for bit), its own name
// (for presets and gain-set names), and the non-singular surface's gain units.
TEST(Intsmc, TheNonSingularEntryFixesTheSurface) {
  ControllerOptions published;
  published.surface = IntsmcSurface::kPublished;
  ControllerOptions nonsingular;
  nonsingular.surface = IntsmcSurface::kNonsingular;
  const auto ns = FindController("intsmc_ns", "controller.name").make(GenericLawContext(3, "m"), published);
  const auto reference = FindController("intsmc", "controller.name").make(GenericLawContext(3, "m"), nonsingular);
  const auto other = FindController("intsmc", "controller.name").make(GenericLawContext(3, "m"), published);
  EXPECT_EQ(ns->name(), "intsmc_ns");
  EXPECT_EQ(ns->gain_specs()[2].unit, reference->gain_specs()[2].unit);  // c3 in 1/s^2
  EXPECT_NE(ns->gain_specs()[2].unit, other->gain_specs()[2].unit);
  const double gains[] = {2.1, 4.7, 1.5, 1.001, 3, 10};
  const double e[] = {0.01, -0.02, 0.3}, z[] = {0.004};
  double zdot_ns = 0, zdot_ref = 0;
  const LawOutput a = ns->CalcLaw(e, 0.2, z, gains, &zdot_ns);
  const LawOutput b = reference->CalcLaw(e, 0.2, z, gains, &zdot_ref);
  EXPECT_EQ(a.nu, b.nu);
  EXPECT_EQ(a.sliding, b.sliding);
  EXPECT_EQ(zdot_ns, zdot_ref);
}

}  // namespace
}  // namespace smctune
