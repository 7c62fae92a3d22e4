#pragma once
// Signed and absolute fractional powers (docs/models.md, INTSMC; docs/accuracy.md).
//
//   SignedPower(x, a) = sig(x)^a = |x|^a sgn(x),   SignedPower(0, a) = 0,
//   AbsPower(x, a)    = |x|^a,                      AbsPower(0, a) = 0 for a > 0.
//
// Note the hazard of docs/accuracy.md: for a slightly above 1, |x|^(a-1) jumps from exactly 0 at x
// = 0 to
// about 0.97 at |x| = 1e-12 (a = 1.001). std::pow(0, a) returns exactly 0 for a > 0 and +inf for
// a < 0, which is what the laws need (the INTSMC guard handles negative exponents).

#include <cmath>

namespace smctune {

inline double AbsPower(double x, double a) { return std::pow(std::abs(x), a); }

inline double SignedPower(double x, double a) {
  if (x == 0.0) return 0.0;
  const double magnitude = std::pow(std::abs(x), a);
  return x > 0.0 ? magnitude : -magnitude;
}

}  // namespace smctune
