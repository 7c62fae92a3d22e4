#pragma once
// The linear combination z = c[0] x[0] + c[1] x[1] + ... + c[m-1] x[m-1] of the integrators'
// small state vectors (CVODE's interpolation of the Nordsieck array at every output point,
// ARKODE's Runge-Kutta stages): the kernel the simulator installs as the serial vectors'
// N_VLinearCombination (sim/simulate.cc).
//
// SUNDIALS' serial kernel loops over the vectors and, inside, over the elements, so that each
// element of z is loaded and stored m times; on vectors of 4-10 elements its loop overheads
// dominate (about 70 ns for m = 6 on 6 elements, against 17 ns here). This kernel loops over the
// elements outside and keeps the running sum in a register, and does for each element the same
// floating-point operations in the same order as the serial kernel:
//   z[j] = c[0] * x[0][j];   z[j] += c[i] * x[i][j]   for i = 1, ..., m-1,
// each product and each sum rounded on its own (no fused multiply-add: this file's code must be
// compiled without floating-point contraction, which GCC does not apply without FMA hardware
// flags; the CMake target says -ffp-contract=off explicitly). Every trajectory is therefore the
// same to the bit as with the serial kernel (tests/sim/linear_combination_test.cc compares them
// on random vectors).

namespace smctune {

// The most vectors LinearCombinationInOrder takes (CVODE: order + 1 <= 13; ERK: stages + 1).
constexpr int kMaxLinearCombination = 16;

// z = sum_i c[i] x[i] as described above, for 3 <= m <= kMaxLinearCombination vectors of n
// elements, z distinct from x[1], ..., x[m-1] (z == x[0] is allowed: each element of x[0] is read
// before it is overwritten). Returns false, and leaves z untouched, for any other case, which
// the caller leaves to the serial kernel: m <= 2 (its scaling and linear-sum special cases,
// e.g. c (x + y) for c[0] == c[1], round differently from the general sum), more vectors, or z
// aliasing a later vector (the serial kernel then reads elements it has already updated).
inline bool LinearCombinationInOrder(int m, const double* c, const double* const* x, long n,
                                     double* z) {
  if (m < 3 || m > kMaxLinearCombination) return false;
  for (int i = 1; i < m; ++i) {
    if (x[i] == z) return false;
  }
  for (long j = 0; j < n; ++j) {
    double sum = c[0] * x[0][j];
    for (int i = 1; i < m; ++i) sum += c[i] * x[i][j];
    z[j] = sum;
  }
  return true;
}

}  // namespace smctune
