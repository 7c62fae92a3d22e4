// The simulator's vector kernels against SUNDIALS' serial ones, bit for bit.

#include "smctune/sim/vector_kernels.h"

#include <gtest/gtest.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <vector>

namespace smctune {
namespace {

// A context and serial vectors that free themselves.
class Vectors {
 public:
  Vectors(int count, long n) {
    SUNContext_Create(nullptr, &context_);
    for (int i = 0; i < count; ++i) vectors_.push_back(N_VNew_Serial(n, context_));
  }
  ~Vectors() {
    for (N_Vector v : vectors_) N_VDestroy(v);
    SUNContext_Free(&context_);
  }
  Vectors(const Vectors&) = delete;
  Vectors& operator=(const Vectors&) = delete;
  N_Vector operator[](int i) const { return vectors_[static_cast<std::size_t>(i)]; }

 private:
  SUNContext context_ = nullptr;
  std::vector<N_Vector> vectors_;
};

// Numbers of every sign and of magnitudes 2^-40 ... 2^40, so that sums in another order or with
// a fused multiply-add would round differently, with the special coefficients the serial kernel
// treats apart (1, -1, equal neighbours, 0) mixed in.
class Numbers {
 public:
  double Value() { return std::ldexp(unit_(rng_), exponent_(rng_)); }
  double Coefficient(int i, const double* previous) {
    switch (pick_(rng_)) {
      case 0: return 1.0;
      case 1: return -1.0;
      case 2: return i > 0 ? previous[i - 1] : 0.0;
      case 3: return i > 0 ? -previous[i - 1] : 0.0;
      default: return Value();
    }
  }

 private:
  std::mt19937_64 rng_{20261221};
  std::uniform_real_distribution<double> unit_{-1.0, 1.0};
  std::uniform_int_distribution<int> exponent_{-40, 40};
  std::uniform_int_distribution<int> pick_{0, 9};
};

// The linear combination the simulator installs (sim/simulate.cc): one vector is a scaling and
// two a linear sum, as in the serial kernel; the kernel where it applies, else the serial kernel.
void Installed(int m, double* c, N_Vector* X, N_Vector z) {
  const long n = NV_LENGTH_S(z);
  if (m == 1) return ScaleInOrder(c[0], NV_DATA_S(X[0]), n, NV_DATA_S(z));
  if (m == 2) return LinearSumInOrder(c[0], NV_DATA_S(X[0]), c[1], NV_DATA_S(X[1]), n, NV_DATA_S(z));
  std::vector<const double*> x;
  for (int i = 0; i < m; ++i) x.push_back(NV_DATA_S(X[i]));
  if (!LinearCombinationInOrder(m, c, x.data(), n, NV_DATA_S(z))) {
    N_VLinearCombination_Serial(m, c, X, z);
  }
}

TEST(LinearCombination, IsTheSerialKernelBitForBit) {
  Numbers numbers;
  long compared = 0, differing = 0;
  for (long n : {1L, 2L, 3L, 5L, 6L, 7L, 10L, 17L}) {
    for (int m = 1; m <= kMaxLinearCombination + 2; ++m) {
      for (int in_place = 0; in_place < 2; ++in_place) {  // z == x[0], as CVODE's updates
        for (int trial = 0; trial < 40; ++trial) {
          Vectors v(m + 2, n);  // x[0..m-1], then the serial result and the installed one
          std::vector<double> c(static_cast<std::size_t>(m));
          for (int i = 0; i < m; ++i) {
            c[static_cast<std::size_t>(i)] = numbers.Coefficient(i, c.data());
            for (long j = 0; j < n; ++j) NV_Ith_S(v[i], j) = numbers.Value();
          }
          std::vector<N_Vector> X_serial, X_installed;
          for (int i = 0; i < m; ++i) X_serial.push_back(v[i]);
          N_Vector z_serial = v[m], z_installed = v[m + 1];
          if (in_place) {  // both results start as x[0] and take its place
            N_VScale_Serial(1.0, v[0], z_serial);
            N_VScale_Serial(1.0, v[0], z_installed);
          }
          X_installed = X_serial;
          if (in_place) {
            X_serial[0] = z_serial;
            X_installed[0] = z_installed;
          }
          N_VLinearCombination_Serial(m, c.data(), X_serial.data(), z_serial);
          Installed(m, c.data(), X_installed.data(), z_installed);
          ++compared;
          differing += std::memcmp(NV_DATA_S(z_serial), NV_DATA_S(z_installed),
                                   sizeof(double) * static_cast<std::size_t>(n)) != 0;
        }
      }
    }
  }
  EXPECT_EQ(differing, 0) << "of " << compared << " combinations";
}

TEST(LinearCombination, LeavesTheSerialKernelItsSpecialCases) {
  const double a[3] = {1, 2, 3}, b[3] = {4, 5, 6};
  double z[3] = {7, 8, 9};
  const double* two[2] = {a, b};
  const double c2[2] = {0.5, 0.5};  // the serial kernel computes 0.5 (a + b) here
  EXPECT_FALSE(LinearCombinationInOrder(2, c2, two, 3, z));
  const double* aliased[3] = {a, z, b};  // z is read after the serial kernel updated it
  const double c3[3] = {1, 2, 3};
  EXPECT_FALSE(LinearCombinationInOrder(3, c3, aliased, 3, z));
  std::vector<const double*> many(kMaxLinearCombination + 1, a);
  const std::vector<double> cm(many.size(), 1.0);
  EXPECT_FALSE(LinearCombinationInOrder(static_cast<int>(many.size()), cm.data(), many.data(), 3, z));
  EXPECT_EQ(z[0], 7);  // untouched
  EXPECT_EQ(z[1], 8);
  EXPECT_EQ(z[2], 9);
  const double* three[3] = {a, b, a};
  ASSERT_TRUE(LinearCombinationInOrder(3, c3, three, 3, z));
  EXPECT_EQ(z[0], 1 * 1 + 2 * 4 + 3 * 1);
}

// The same bits (NaNs included: a negation and a product by -1 give NaNs of different signs).
bool SameBits(N_Vector a, N_Vector b) {
  return std::memcmp(NV_DATA_S(a), NV_DATA_S(b),
                     sizeof(double) * static_cast<std::size_t>(NV_LENGTH_S(a))) == 0;
}

// Values as Numbers gives, with zeros and NaNs mixed in.
double Entry(Numbers& numbers, std::mt19937_64& rng) {
  switch (std::uniform_int_distribution<int>(0, 19)(rng)) {
    case 0: return 0.0;
    case 1: return -0.0;
    case 2: return std::numeric_limits<double>::quiet_NaN();
    default: return numbers.Value();
  }
}

// Scaling and linear sums in every aliasing the integrators use (z apart, z == x, z == y) with
// the coefficients the serial kernel treats apart (1, -1, a == b, a == -b, 0).
TEST(VectorKernels, ScaleAndLinearSumAreTheSerialKernelsBitForBit) {
  Numbers numbers;
  std::mt19937_64 rng(20261223);
  long compared = 0, differing = 0;
  for (long n : {1L, 2L, 5L, 6L, 17L}) {
    for (int trial = 0; trial < 400; ++trial) {
      Vectors v(8, n);  // x, y; serial x, y, z; installed x, y, z
      double c[2];
      for (int i = 0; i < 2; ++i) c[i] = numbers.Coefficient(i, c);
      if (trial % 7 == 0) c[trial % 2] = 0.0;
      for (long j = 0; j < n; ++j) {
        NV_Ith_S(v[0], j) = Entry(numbers, rng);
        NV_Ith_S(v[1], j) = Entry(numbers, rng);
      }
      for (int alias = 0; alias < 3; ++alias) {  // z apart, z == x, z == y
        for (int op = 0; op < 2; ++op) {          // scale, linear sum
          for (int k = 0; k < 2; ++k) {
            N_VScale_Serial(1.0, v[k], v[2 + k]);
            N_VScale_Serial(1.0, v[k], v[5 + k]);
          }
          N_Vector zs = alias == 0 ? v[4] : v[1 + alias], zi = alias == 0 ? v[7] : v[4 + alias];
          if (op == 0) {
            if (alias == 2) continue;
            N_VScale_Serial(c[0], v[2], zs);
            ScaleInOrder(c[0], NV_DATA_S(v[5]), n, NV_DATA_S(zi));
          } else {
            N_VLinearSum_Serial(c[0], v[2], c[1], v[3], zs);
            LinearSumInOrder(c[0], NV_DATA_S(v[5]), c[1], NV_DATA_S(v[6]), n, NV_DATA_S(zi));
          }
          ++compared;
          differing += !SameBits(zs, zi);
        }
      }
    }
  }
  EXPECT_EQ(differing, 0) << "of " << compared << " operations";
}

TEST(VectorKernels, WrmsNormIsTheSerialKernelBitForBit) {
  Numbers numbers;
  std::mt19937_64 rng(20261224);
  long compared = 0, differing = 0;
  for (long n : {1L, 2L, 5L, 6L, 17L}) {
    for (int trial = 0; trial < 400; ++trial) {
      Vectors v(2, n);
      const bool zero = trial % 11 == 0;  // a zero error: the norm's sum <= 0 branch
      for (long j = 0; j < n; ++j) {
        NV_Ith_S(v[0], j) = zero ? 0.0 : Entry(numbers, rng);
        NV_Ith_S(v[1], j) = std::abs(numbers.Value());  // weights 1 / (rtol |y| + atol)
      }
      const double serial = N_VWrmsNorm_Serial(v[0], v[1]);
      const double installed = WrmsNormInOrder(NV_DATA_S(v[0]), NV_DATA_S(v[1]), n);
      ++compared;
      differing += std::memcmp(&serial, &installed, sizeof serial) != 0;
    }
  }
  EXPECT_EQ(differing, 0) << "of " << compared << " norms";
}

}  // namespace
}  // namespace smctune
