#include "smctune/core/signed_power.h"

#include <gtest/gtest.h>

#include <cmath>

namespace smctune {
namespace {

TEST(SignedPower, OddSymmetryAndExactZero) {
  EXPECT_EQ(SignedPower(0.0, 1.001), 0.0);
  EXPECT_EQ(SignedPower(-0.0, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(SignedPower(4.0, 0.5), 2.0);
  EXPECT_DOUBLE_EQ(SignedPower(-4.0, 0.5), -2.0);
  // p/q = 1.001 = 1001/1000 has an even denominator: sig() makes it well defined (E11).
  EXPECT_DOUBLE_EQ(SignedPower(-2.0, 1.001), -std::pow(2.0, 1.001));
}

TEST(AbsPower, TheDiscontinuityOfSpecSection9) {
  // |x|^(a-1) with a = 1.001 is exactly 0 at 0 but already about 0.97 at 1e-12.
  EXPECT_EQ(AbsPower(0.0, 0.001), 0.0);
  EXPECT_NEAR(AbsPower(1e-12, 0.001), 0.9727, 1e-4);
  EXPECT_TRUE(std::isinf(AbsPower(0.0, -0.001)));  // the unguarded factor of Eq. 14
}

}  // namespace
}  // namespace smctune
