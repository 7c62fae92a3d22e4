#include "smctune/controllers/intsmc.h"

#include <cmath>
#include <limits>
#include <utility>

#include "smctune/core/config_error.h"
#include "smctune/core/same_bits.h"
#include "smctune/core/signed_power.h"  // AbsPower

namespace smctune {
namespace {

std::string PowerOfSeconds(int exponent) {
  if (exponent == 0) return "1";
  if (exponent == 1) return "s";
  if (exponent == -1) return "1/s";
  if (exponent > 0) return "s^" + std::to_string(exponent);
  return "1/s^" + std::to_string(-exponent);
}

// alpha_i = alpha1 / (2^(i-1) - (2^(i-1) - 1) alpha1), the closed form of the recursion
// alpha_i = alpha_{i-1} / (2 - alpha_{i-1}).
double DerivedAlpha(double alpha1, int i) {
  const double p = static_cast<double>(1L << (i - 1));  // 2^(i-1)
  return alpha1 / (p - (p - 1.0) * alpha1);
}

// alpha_1..alpha_n for `alpha1`, remembered per thread for the last alpha1 and n it was asked
// for: the law asks at every right-hand side and output point with the same gains, and the
// divisions of DerivedAlpha are a tenth of its time. The same numbers as DerivedAlpha's (a pure
// function of alpha1 and i), so the controller stays immutable and re-entrant.
const double* CachedAlphas(double alpha1, int n) {
  thread_local double cached_alpha1 = std::numeric_limits<double>::quiet_NaN();
  thread_local int cached_n = 0;
  thread_local double alpha[Intsmc::kMaxOrder];
  if (!SameBits(alpha1, cached_alpha1) || n != cached_n) {
    for (int i = 1; i <= n; ++i) alpha[i - 1] = DerivedAlpha(alpha1, i);
    cached_alpha1 = alpha1;
    cached_n = n;
  }
  return alpha;
}

}  // namespace

double Intsmc::Alpha1UpperBound(int order) {
  const double two_n = std::ldexp(1.0, order);
  return two_n / (two_n - 1.0);
}

std::vector<double> Intsmc::Alphas(double alpha1, int order) {
  std::vector<double> alpha(static_cast<std::size_t>(order));
  for (int i = 1; i <= order; ++i) alpha[static_cast<std::size_t>(i - 1)] = DerivedAlpha(alpha1, i);
  return alpha;
}

Intsmc::Intsmc(int order, const ControllerOptions& options, const std::string& output_unit,
               std::string name)
    : order_(order), options_(options), name_(std::move(name)) {
  if (order < 2 || order > kMaxOrder) {
    throw ConfigError("intsmc supports chain orders 2.." + std::to_string(kMaxOrder) + ", got " +
                      std::to_string(order));
  }
  FindViolations(options, "controller").ThrowIfAny();
  for (int i = 1; i <= order; ++i) {
    // Unit of c_i at alpha = 1: z' has the unit of s', and c_i multiplies e^(n-i).
    const int exponent = nonsingular() ? -(i - 1) : order - i - 1;
    specs_.push_back({"c" + std::to_string(i), PowerOfSeconds(exponent),
                      "weight of sig(e^(" + std::to_string(order - i) + "))^alpha" +
                          std::to_string(i) + " in the integral",
                      0.0, HUGE_VAL, true, true, 1e-2, 1e2, true});
  }
  const double alpha_max = Alpha1UpperBound(order);
  specs_.push_back({"alpha1", "1",
                    "exponent on e^(n-1); alpha_i follow from the recursion (E9)", 1.0, alpha_max,
                    true, true, 1.0001, std::min(1.1, 1.0 + 0.75 * (alpha_max - 1.0)), false,
                    "E9: all alpha_i = alpha1/(2^(i-1) - (2^(i-1)-1) alpha1) must lie in (1, 2) "
                    "for n = " + std::to_string(order)});
  specs_.push_back({"lambda", "1/s", "slope of sigma = s' + lambda s", 0.0, HUGE_VAL, true, true,
                    1e-1, 1e2, true});
  specs_.push_back({"K", output_unit + "/s^" + std::to_string(order),
                    "switching gain K = zeta_d + eta (must exceed the matched disturbance)", 0.0,
                    HUGE_VAL, true, true, 1e-1, 1e3, true});
}

namespace {

// z' = sum_i c_i sig(e^(n-i))^alpha_i and, where `coupling` is given, the part of s'' that does
// not contain e^(n): sum_{i>=2} alpha_i c_i |e^(n-i)|^(alpha_i-1) e^(n-i+1), with
// |e^(n-1)|^(alpha1-1) in `first_factor`. One pow per term: the law needs |e|^(alpha-1) anyway,
// and sig(e)^alpha = |e|^(alpha-1) * e (both exactly 0 at e = 0). z' is the same sum, in the
// same order, with or without the rest.
double Integrand(int n, const double* e, const double* c, const double* alpha, double* coupling,
                 double* first_factor) {
  double integrand = 0.0;
  for (int i = 1; i <= n; ++i) {
    const double ei = e[n - i];
    const double factor = AbsPower(ei, alpha[i - 1] - 1.0);
    integrand += c[i - 1] * factor * ei;
    if (coupling == nullptr) continue;
    if (i == 1) *first_factor = factor;
    if (i >= 2) *coupling += alpha[i - 1] * c[i - 1] * factor * e[n - i + 1];
  }
  return integrand;
}

}  // namespace

void Intsmc::CalcInternalDerivatives(const LawPoint& point, const double* gains,
                                     double* zdot) const {
  const int n = order_;
  const double* e = point.e;
  zdot[0] = Integrand(n, e, gains, CachedAlphas(gains[n], n), nullptr, nullptr);
}

LawOutput Intsmc::CalcLaw(const LawPoint& point, const double* gains, double* zdot) const {
  const int n = order_;
  const double* e = point.e;
  const double* z = point.z;
  const double yd_n = point.yd[n];
  const double* c = gains;  // c[0..n-1] = c1..cn
  const double alpha1 = gains[n];
  const double lambda = gains[n + 1];
  const double k_switch = gains[n + 2];

  const double* alpha = CachedAlphas(alpha1, n);

  double coupling = 0.0;
  double first_factor = 0.0;  // |e^(n-1)|^(alpha1-1)
  const double integrand = Integrand(n, e, c, alpha, &coupling, &first_factor);
  zdot[0] = integrand;

  const bool nonsingular_surface = nonsingular();
  const double s = (nonsingular_surface ? e[n - 2] : e[0]) + z[0];
  const double s_dot = (nonsingular_surface ? e[n - 1] : e[1]) + integrand;
  const double sigma = s_dot + lambda * s;
  const double switching = k_switch * std::tanh(sigma / options_.smoothing_width);

  LawOutput out;
  out.sliding = sigma;
  if (nonsingular_surface) {
    const double denominator = 1.0 + c[0] * alpha1 * first_factor;
    out.nu = yd_n - (lambda * s_dot + coupling) / denominator - switching;
  } else {
    const double big_n = e[2] + lambda * s_dot + coupling;
    const double guarded = std::max(std::abs(e[n - 1]), options_.singularity_guard);
    out.nu = yd_n - std::pow(guarded, 1.0 - alpha1) * big_n / (c[0] * alpha1) - switching;
  }
  return out;
}

}  // namespace smctune
