#pragma once
// Whether doubles are the same to the bit: what a cache of a pure function may compare its
// arguments by. Unlike ==, -0 and +0 differ (1 / x, copysign and sqrt tell them apart) and a NaN
// equals the NaN with its own bits.

#include <cstddef>
#include <cstring>

namespace smctune {

inline bool SameBits(const double* a, const double* b, std::size_t n) {
  return std::memcmp(a, b, sizeof(double) * n) == 0;
}

inline bool SameBits(double a, double b) { return SameBits(&a, &b, 1); }

}  // namespace smctune
