#pragma once
// Kernels for the integrators' small state vectors (4-10 elements), which the simulator installs
// in the serial vectors' operation table (sim/simulate.cc): the linear combination (CVODE's
// interpolation of the Nordsieck array at every output point, ARKODE's Runge-Kutta stages), the
// scaling and copy, the linear sum and the weighted RMS norm (every step's error test).
//
// On such vectors SUNDIALS' serial kernels spend most of their time outside the arithmetic:
// calls through helper functions and, for the linear combination, a loop over the vectors
// outside the loop over the elements, so that each element of z is loaded and stored m times
// (about 70 ns for m = 6 on 6 elements, against 17 ns here). These kernels do for each element
// the same floating-point operations in the same order as the serial kernels, in the same
// special cases (a linear sum with a == b is a (x + y), not a x + b y):
//   linear combination  z[j] = c[0] * x[0][j];   z[j] += c[i] * x[i][j]   for i = 1, ..., m-1;
//   weighted RMS norm   sum += (x[j] * w[j])^2 for j = 0, ..., n-1, then sqrt(sum / n) (0 for a
//                       sum <= 0);
// each product and each sum rounded on its own (no fused multiply-add: code calling these must
// be compiled without floating-point contraction, which GCC does not apply without FMA hardware
// flags; CMakeLists.txt sets -ffp-contract=off on each source file that includes this header). Every trajectory is therefore the
// same to the bit as with the serial kernels (tests/sim/vector_kernels_test.cc compares them on
// random vectors, with the special coefficients and the aliasing the serial kernels treat apart).

#include <cmath>

namespace smctune {

// The most vectors LinearCombinationInOrder takes (CVODE: order + 1 <= 13; ERK: stages + 1).
constexpr int kMaxLinearCombination = 16;

// z = c x (N_VScale_Serial): in place, x *= c; else a copy for c == 1, a negation for c == -1
// (which differ from the product for a NaN), else the product.
inline void ScaleInOrder(double c, const double* x, long n, double* z) {
  if (z == x) {
    for (long j = 0; j < n; ++j) z[j] *= c;
  } else if (c == 1.0) {
    for (long j = 0; j < n; ++j) z[j] = x[j];
  } else if (c == -1.0) {
    for (long j = 0; j < n; ++j) z[j] = -x[j];
  } else {
    for (long j = 0; j < n; ++j) z[j] = c * x[j];
  }
}

// z = a x + b y (N_VLinearSum_Serial), case by case as the serial kernel. Each element is read
// before it is written, so z may alias x or y.
inline void LinearSumInOrder(double a, const double* x, double b, const double* y, long n,
                             double* z) {
  // y += a x (and x += b y): the serial kernel's axpy, which adds, subtracts or multiplies-adds.
  const auto axpy = [n](double c, const double* from, double* to) {
    if (c == 1.0) {
      for (long j = 0; j < n; ++j) to[j] += from[j];
    } else if (c == -1.0) {
      for (long j = 0; j < n; ++j) to[j] -= from[j];
    } else {
      for (long j = 0; j < n; ++j) to[j] += c * from[j];
    }
  };
  if (b == 1.0 && z == y) return axpy(a, x, z);
  if (a == 1.0 && z == x) return axpy(b, y, z);
  if (a == 1.0 && b == 1.0) {
    for (long j = 0; j < n; ++j) z[j] = x[j] + y[j];
    return;
  }
  bool test = a == 1.0 && b == -1.0;
  if (test || (a == -1.0 && b == 1.0)) {  // z = v2 - v1
    const double* v1 = test ? y : x;
    const double* v2 = test ? x : y;
    for (long j = 0; j < n; ++j) z[j] = v2[j] - v1[j];
    return;
  }
  test = a == 1.0;
  if (test || b == 1.0) {  // z = c v1 + v2
    const double c = test ? b : a;
    const double* v1 = test ? y : x;
    const double* v2 = test ? x : y;
    for (long j = 0; j < n; ++j) z[j] = (c * v1[j]) + v2[j];
    return;
  }
  test = a == -1.0;
  if (test || b == -1.0) {  // z = c v1 - v2
    const double c = test ? b : a;
    const double* v1 = test ? y : x;
    const double* v2 = test ? x : y;
    for (long j = 0; j < n; ++j) z[j] = (c * v1[j]) - v2[j];
    return;
  }
  if (a == b) {
    for (long j = 0; j < n; ++j) z[j] = a * (x[j] + y[j]);
    return;
  }
  if (a == -b) {
    for (long j = 0; j < n; ++j) z[j] = a * (x[j] - y[j]);
    return;
  }
  for (long j = 0; j < n; ++j) z[j] = (a * x[j]) + (b * y[j]);
}

// The weighted RMS norm sqrt(sum_j (x[j] w[j])^2 / n) (N_VWrmsNorm_Serial), 0 for a sum <= 0.
inline double WrmsNormInOrder(const double* x, const double* w, long n) {
  double sum = 0.0;
  for (long j = 0; j < n; ++j) {
    const double product = x[j] * w[j];
    sum += product * product;
  }
  const double mean = sum / static_cast<double>(n);
  return mean <= 0.0 ? 0.0 : std::sqrt(mean);
}

// z = sum_i c[i] x[i] as described above, for 3 <= m <= kMaxLinearCombination vectors of n
// elements, z distinct from x[1], ..., x[m-1] (z == x[0] is allowed: each element of x[0] is read
// before it is overwritten). Returns false, and leaves z untouched, for any other case, which
// the caller leaves to the serial kernel: m <= 2 (the serial kernel's scaling and linear sum:
// ScaleInOrder and LinearSumInOrder), more vectors, or z aliasing a later vector (the serial
// kernel then reads elements it has already updated).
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
