#pragma once
// Integral non-singular terminal sliding-mode control (INTSMC), docs/models.md, INTSMC.
//
// Per channel, with e[k] = e^(k) (k < n), one integral state z (z(0) = 0):
//   z'    = sum_{i=1..n} c_i sig(e^(n-i))^alpha_i
//   alpha_i = alpha1 / (2^(i-1) - (2^(i-1) - 1) alpha1)            (recursion of Eq. 3/12)
//   s     = e + z                 (published surface; n = 2 always)
//         = e^(n-2) + z           (non-singular surface, n >= 3)
//   sigma = s' + lambda s
// n = 2 (Eq. 5), and the non-singular surface for any n:
//   nu = y_d^(n) - [lambda s' + sum_{i>=2} alpha_i c_i |e^(n-i)|^(alpha_i-1) e^(n-i+1)]
//                  / (1 + c1 alpha1 |e^(n-1)|^(alpha1-1)) - K tanh(sigma/eps_sigma)
// n >= 3, published surface (Eq. 14, with the eps_s guard):
//   N  = e'' + lambda s' + sum_{i>=2} alpha_i c_i |e^(n-i)|^(alpha_i-1) e^(n-i+1)
//   nu = y_d^(n) - max(|e^(n-1)|, eps_s)^(1-alpha1) N / (c1 alpha1) - K tanh(sigma/eps_sigma)
//
// Gains, in this order: c1..cn, alpha1, lambda, K (K = zeta_d + eta).
// Admissibility (E9): all alpha_i must lie in (1, 2), which holds iff 1 < alpha1 < 2^n/(2^n - 1)
// (4/3 for n = 2, 8/7 for n = 3). This is stricter than alpha_n > 0 (alpha1 < 2^(n-1)/(2^(n-1)-1))
// and is the premise the paper states for its theorems.

#include <string>
#include <vector>

#include "smctune/controllers/controller_options.h"
#include "smctune/model/controller.h"

namespace smctune {

class Intsmc final : public Controller {
 public:
  static constexpr int kMaxOrder = 8;
  // `output_unit` is the tracked output's SI unit (used in the gains' unit strings only).
  // Throws ConfigError if order is outside [2, kMaxOrder] or options are invalid.
  // `name` is the entry's: "intsmc", or "intsmc_ns" for the entry that fixes the non-singular
  // surface (its options.surface is then kNonsingular).
  Intsmc(int order, const ControllerOptions& options, const std::string& output_unit,
         std::string name = "intsmc");

  std::string_view name() const override { return name_; }
  int order() const override { return order_; }
  const std::vector<GainSpec>& gain_specs() const override { return specs_; }
  int num_internal_states() const override { return 1; }
  int sliding_time_exponent() const override { return nonsingular() ? order_ - 1 : 1; }
  int internal_state_time_exponent(int /*state*/) const override {
    return nonsingular() ? order_ - 2 : 0;
  }
  using Controller::CalcLaw;
  LawOutput CalcLaw(const LawPoint& point, const double* gains, double* zdot) const override;
  // z' alone (no pow for the eps_s guard, no tanh): the held-input right-hand side.
  using Controller::CalcInternalDerivatives;
  void CalcInternalDerivatives(const LawPoint& point, const double* gains,
                               double* zdot) const override;

  // Upper admissible bound of alpha1 for chain order n: 2^n / (2^n - 1).
  static double Alpha1UpperBound(int order);
  // alpha_i, i = 1..n (returned 0-based).
  static std::vector<double> Alphas(double alpha1, int order);

 private:
  bool nonsingular() const { return order_ == 2 || options_.surface == IntsmcSurface::kNonsingular; }

  int order_;
  ControllerOptions options_;
  std::string name_;
  std::vector<GainSpec> specs_;
};

}  // namespace smctune
