#pragma once
// Shared by the benchmarks that compare searches (smctune_bench --tuning-study and
// smctune_sample_efficiency).

#include <cstddef>
#include <vector>

namespace smctune {

// Evaluations until the best cost comes within 1 % of `target` (-1: never); best[k] is the
// best cost after k + 1 evaluations.
inline long EvaluationsToTarget(const std::vector<double>& best, double target) {
  for (std::size_t i = 0; i < best.size(); ++i) {
    if (best[i] <= 1.01 * target) return static_cast<long>(i + 1);
  }
  return -1;
}

}  // namespace smctune
