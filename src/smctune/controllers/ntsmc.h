#pragma once
// Non-singular terminal sliding-mode control of Feng, Yu & Man (2002), the baseline
// (docs/models.md, NTSMC).
//
// n = 2, per channel (no internal state):
//   s  = e + (1/beta) sig(e')^(p/q),                 beta > 0, 1 < p/q < 2
//   nu = y_d'' - beta (q/p) sig(e')^(2-p/q) - K tanh(s/eps_sigma)
// n = 3, Feng's law on the filtered error E = e' + k0 e (docs/models.md, NTSMC, recommended form):
//   s  = E + (1/beta) sig(E')^(p/q),                  E' = e'' + k0 e'
//   nu = y_d''' - k0 e'' - beta (q/p) sig(E')^(2-p/q) - K tanh(s/eps_sigma)
// Both laws are bounded (2 - p/q > 0) and non-singular.
//
// Gains, in this order: beta, p_over_q, [k0 for n = 3], K.

#include <vector>

#include "smctune/controllers/controller_options.h"
#include "smctune/model/controller.h"

namespace smctune {

class Ntsmc final : public Controller {
 public:
  // Throws ConfigError unless order is 2 or 3.
  Ntsmc(int order, const ControllerOptions& options, const std::string& output_unit);

  std::string_view name() const override { return "ntsmc"; }
  int order() const override { return order_; }
  const std::vector<GainSpec>& gain_specs() const override { return specs_; }
  int num_internal_states() const override { return 0; }
  int sliding_time_exponent() const override { return order_ - 2; }
  using Controller::CalcLaw;
  LawOutput CalcLaw(const LawPoint& point, const double* gains, double* zdot) const override;

 private:
  int order_;
  ControllerOptions options_;
  std::vector<GainSpec> specs_;
};

}  // namespace smctune
