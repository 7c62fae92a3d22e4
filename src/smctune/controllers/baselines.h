#pragma once
// The conventional sliding-mode baselines an engineer compares a new law with, on the same
// linear surface of the chain-form error (one gain: a double pole at -lambda for n = 3):
//   n = 2:  s = e' + lambda e,                         nu_s = y_d'' - lambda e'
//   n = 3:  s = e'' + 2 lambda e' + lambda^2 e,        nu_s = y_d''' - 2 lambda e'' - lambda^2 e'
// so that s' = nu - nu_s along the nominal chain y^(n) = nu. On s = 0 the error decays as
// exp(-lambda t) (n = 2) or (1 + lambda t) exp(-lambda t) (n = 3).
//
// SmcBoundaryLayer ("smc_bl"): nu = nu_s - K sat(s / phi). Inside the layer |s| < phi the loop
// is linear, s' = -(K / phi) s; outside, s' = -K sgn(s): it reaches the layer in finite time.
// Gains: lambda, K, phi. No internal state.
//
// SuperTwisting ("sta", Levant 1993): nu = nu_s - k1 sig(s)^(1/2) + v, v' = -k2 sgn(s), with
// sgn(s) -> tanh(s / eps_sigma) (controller.smoothing_width, as the INTSMC and NTSMC smooth
// theirs). The integral v is the law's internal state (in the integrator's state vector). For
// any k1, k2 > 0 the unperturbed s, s' reach 0 in finite time; under a perturbation of s' whose
// derivative is bounded by L, Moreno & Osorio (2012, strict Lyapunov functions) give sufficient
// conditions on k1, k2 in terms of L (e.g. k2 > L and k1 large enough), which the plant's
// uncertainty, not the gains alone, decides: the admissible set is k1, k2 > 0 and the tuner
// finds the gains that hold on the scenario set. Gains: lambda, k1, k2.

#include <string>
#include <vector>

#include "smctune/controllers/controller_options.h"
#include "smctune/model/controller.h"

namespace smctune {

// The linear surface above, for orders 2 and 3 (throws ConfigError otherwise).
class LinearSurfaceLaw : public Controller {
 public:
  int order() const override { return order_; }
  const std::vector<GainSpec>& gain_specs() const override { return specs_; }
  int sliding_time_exponent() const override { return order_ - 1; }

 protected:
  LinearSurfaceLaw(std::string_view name, int order);
  // s and nu_s of the surface for the error chain e (lambda = gains[0]).
  void Surface(const double* e, double yd_n, double lambda, double* s, double* nu_s) const;

  int order_;
  std::vector<GainSpec> specs_;  // lambda first; the derived laws append theirs
};

class SmcBoundaryLayer final : public LinearSurfaceLaw {
 public:
  SmcBoundaryLayer(int order, const ControllerOptions& options, const std::string& output_unit);
  std::string_view name() const override { return "smc_bl"; }
  int num_internal_states() const override { return 0; }
  using Controller::CalcLaw;
  LawOutput CalcLaw(const LawPoint& point, const double* gains, double* zdot) const override;
};

class SuperTwisting final : public LinearSurfaceLaw {
 public:
  SuperTwisting(int order, const ControllerOptions& options, const std::string& output_unit);
  std::string_view name() const override { return "sta"; }
  int num_internal_states() const override { return 1; }
  int internal_state_time_exponent(int /*state*/) const override { return order_; }
  using Controller::CalcLaw;
  LawOutput CalcLaw(const LawPoint& point, const double* gains, double* zdot) const override;
  using Controller::CalcInternalDerivatives;
  void CalcInternalDerivatives(const LawPoint& point, const double* gains,
                               double* zdot) const override;

 private:
  ControllerOptions options_;
};

}  // namespace smctune
