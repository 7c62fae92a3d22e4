#include "smctune/model/reference.h"

#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace smctune
