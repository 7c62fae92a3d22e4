#include "smctune/model/reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "smctune/config/run_config.h"
#include "smctune/core/same_bits.h"
#include "smctune/sim/simulate.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

// Central differences of order 2 have error h^2/6 |f'''|; with h = 1e-4 and |f'''| <= A w^3 the
// truncation error is below 2e-9 for the seed references, and round-off is ~eps/h = 2e-12.
constexpr double kStep = 1e-4;
constexpr double kFiniteDifferenceTol = 1e-8;

TEST(SinusoidReference, DerivativesMatchFiniteDifferences) {
  const SinusoidReference ref({{0.3, 0.15, 2.0, 0.0}, {-0.6, -0.92, 0.5, 0.31}});
  constexpr int kOrder = 3;
  double here[8], plus[8], minus[8];
  for (double t : {0.0, 0.7, 3.3, 9.9}) {
    ref.Evaluate(t, kOrder, here);
    ref.Evaluate(t + kStep, kOrder, plus);
    ref.Evaluate(t - kStep, kOrder, minus);
    for (int c = 0; c < 2; ++c) {
      for (int k = 0; k < kOrder; ++k) {
        const double fd = (plus[c * 4 + k] - minus[c * 4 + k]) / (2 * kStep);
        EXPECT_NEAR(here[c * 4 + k + 1], fd, kFiniteDifferenceTol) << "t=" << t << " k=" << k;
      }
    }
  }
}

TEST(SinusoidReference, ConstantWhenAmplitudeIsZero) {
  const SinusoidReference ref({{0.0, 0.0, 0.0, 0.0}});
  double out[4];
  ref.Evaluate(1.0, 3, out);
  for (double v : out) EXPECT_EQ(v, 0.0);
}

// A still channel (omega = +0) keeps its sin and cos from construction; every value must be the
// formula's, omega t + phase recomputed, to the bit: signs of zero included, at t = +0 and -0,
// and for channels that only look still (omega = -0, a phase of -0).
TEST(SinusoidReference, StillChannelsGiveTheFormulasValuesBitForBit) {
  const std::vector<Sinusoid> channels = {
      {0.0, 0.0, 0.0, 0.0}, {0.4, -0.7, 0.0, 1.3}, {0.1, 0.2, -0.0, 0.5}, {0.0, 1.0, 0.0, -0.0},
      {0.3, 0.15, 2.0, 0.0}};
  const SinusoidReference ref(channels);
  constexpr int kOrder = 4;
  double out[5 * (kOrder + 1)];
  for (double t : {0.0, -0.0, 1e-300, 0.7, 10.0, 1e300, -2.0}) {
    ref.Evaluate(t, kOrder, out);
    for (std::size_t i = 0; i < channels.size(); ++i) {
      const Sinusoid& c = channels[i];
      const double angle = c.omega_rad_s * t + c.phase_rad;
      const double cycle[4] = {std::sin(angle), std::cos(angle), -std::sin(angle),
                               -std::cos(angle)};
      double scale = c.amplitude;
      for (int k = 0; k <= kOrder; ++k) {
        const double value = scale * cycle[k % 4];
        const double expected = k == 0 ? value + c.offset : value;
        const double got = out[i * (kOrder + 1) + k];
        EXPECT_TRUE(SameBits(got, expected))
            << "t=" << t << " channel " << i << " k=" << k << ": " << got << " vs " << expected;
        scale *= c.omega_rad_s;
      }
    }
  }
}

// The table must be invisible: on the grid and off it, every value is the base's to the bit.
TEST(TabulatedReference, GivesTheBaseValuesBitForBitOnAndOffTheGrid) {
  const auto base = std::make_shared<const SinusoidReference>(
      std::vector<Sinusoid>{{0.3, 0.15, 2.0, 0.0}, {-0.6, -0.92, 0.5, 0.31}});
  constexpr double kDt = 1e-3;
  constexpr long kRows = 20001;
  constexpr int kOrder = 2;
  const TabulatedReference table(base, kDt, kRows, kOrder);
  double tabulated[6], direct[6];
  const auto same = [&](double t, int order) {
    table.Evaluate(t, order, tabulated);
    base->Evaluate(t, order, direct);
    const int n = 2 * (order + 1);
    return std::memcmp(tabulated, direct, sizeof(double) * static_cast<std::size_t>(n)) == 0;
  };
  for (long k = 0; k < kRows; ++k) {
    const double t = static_cast<double>(k) * kDt;  // the simulator's output times
    ASSERT_TRUE(same(t, kOrder)) << "grid point " << k;
  }
  // Off the grid: between points, one ulp beside a grid time, beyond its end, another order.
  for (double t : {0.00049, 1.2345678, std::nextafter(5.0, 6.0), std::nextafter(5.0, 4.0),
                   20.001, 25.0}) {
    EXPECT_TRUE(same(t, kOrder)) << "t = " << t;
  }
  EXPECT_TRUE(same(3.0, 1));
  // A shared table gives the same values; SameValues tells equal tables from others.
  const TabulatedReference shared(base, table);
  shared.Evaluate(7.0, kOrder, tabulated);
  base->Evaluate(7.0, kOrder, direct);
  EXPECT_EQ(std::memcmp(tabulated, direct, sizeof(direct)), 0);
  EXPECT_TRUE(shared.SameValues(table));
  EXPECT_TRUE(TabulatedReference(base, kDt, kRows, kOrder).SameValues(table));
  const auto other = std::make_shared<const SinusoidReference>(
      std::vector<Sinusoid>{{0.3, 0.15, 2.0, 0.0}, {-0.6, -0.92, 0.5, 0.32}});
  EXPECT_FALSE(TabulatedReference(other, kDt, kRows, kOrder).SameValues(table));
  EXPECT_FALSE(TabulatedReference(base, kDt, kRows - 1, kOrder).SameValues(table));
}

// What the objective relies on: a closed loop simulated with its reference tabulated on the
// output grid is the same run, every signal of every sample to the bit.
TEST(TabulatedReference, LeavesAClosedLoopRunBitForBit) {
  for (const std::string plant : {"robot_2dof", "hydraulic_axis"}) {
    RunConfig run = test::PaperRun(plant, "intsmc", "tracking");
    const SimulationResult direct = test::SimulateRun(run);
    const long rows = direct.trajectory.num_samples();
    run.scenario.reference = std::make_shared<const TabulatedReference>(
        run.scenario.reference, run.simulation.output_interval_s, rows,
        run.plants.truth->chain_order());
    const SimulationResult tabulated = test::SimulateRun(run);
    ASSERT_TRUE(direct.ok() && tabulated.ok()) << plant;
    const auto equal = [](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
      return a.rows() == b.rows() && a.cols() == b.cols() &&
             std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
    };
    const Trajectory& a = direct.trajectory;
    const Trajectory& b = tabulated.trajectory;
    EXPECT_TRUE(equal(a.time, b.time) && equal(a.states, b.states) &&
                equal(a.reference, b.reference) && equal(a.errors, b.errors) &&
                equal(a.inputs, b.inputs) && equal(a.commands, b.commands) &&
                equal(a.sliding, b.sliding))
        << plant;
    EXPECT_EQ(direct.stats.steps, tabulated.stats.steps) << plant;
  }
}

}  // namespace
}  // namespace smctune
