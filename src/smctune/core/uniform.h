#pragma once
// A uniform double in [0, 1) from the top 53 bits of mt19937_64: the same on every platform
// (std::uniform_real_distribution is not specified bit for bit), so seeded samples reproduce.

#include <random>

namespace smctune {

inline double Uniform(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

}  // namespace smctune
