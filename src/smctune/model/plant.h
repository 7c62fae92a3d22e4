#pragma once
// The plant interface.
//
// A Plant is one immutable physical model with fixed parameters. The closed loop uses two
// instances of the same plant type (see src/smctune/sim/closed_loop.h):
//   * the *truth* instance, built with the scenario's true parameters and disturbance, integrates
//     the physics and provides the measurements (CalcDerivatives, CalcChainState);
//   * the *nominal* instance, built with the nominal parameters, is the controller's model and
//     only ever answers CalcInput (the computed-torque inverse of the chain form).
// That split is what the tuner's uncertainty scenarios drive.
//
// Chain form. Each input channel i has a tracked output y_i whose n-th derivative is affected
// by the input: y_i^(n) = f_i(x) + sum_j b_ij(x) u_j + d_i(t), with n = chain_order(). The
// controller computes a desired y^(n) =: nu per channel; CalcInput inverts the nominal model,
// u = b(x)^-1 (nu - f(x)). Plants resolve any dependence of b on u (e.g. the sign of a valve
// command) inside CalcInput, without an algebraic loop.
//
// Layouts: `chain` is channel-major, chain[i*n + k] = k-th derivative of y_i (k < n).
// All quantities are SI.

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "smctune/model/signal_info.h"

namespace smctune {


// Sizes and ranges of a plant, fixed at construction.
struct PlantShape {
  std::vector<SignalInfo> states;   // physical states x
  std::vector<SignalInfo> inputs;   // inputs u, one per channel
  std::vector<SignalInfo> outputs;  // tracked outputs y, one per channel
  int chain_order = 2;              // n
  Eigen::VectorXd state_scales;     // typical magnitudes (absolute tolerances, divergence)
  Eigen::VectorXd input_lower;      // saturation limits (may be -inf)
  Eigen::VectorXd input_upper;      // saturation limits (may be +inf)
  // The failure region: a run fails (SimulationStatus::kStateLimit) when a physical state leaves
  // [state_limit_lower, state_limit_upper] on the output grid. Empty: no limits (+-inf).
  Eigen::VectorXd state_limit_lower, state_limit_upper;
};

class Plant {
 public:
  explicit Plant(PlantShape shape);
  virtual ~Plant() = default;
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  virtual std::string_view name() const = 0;

  int num_states() const { return static_cast<int>(shape_.states.size()); }
  int num_inputs() const { return static_cast<int>(shape_.inputs.size()); }
  int num_channels() const { return num_inputs(); }
  int chain_order() const { return shape_.chain_order; }
  const PlantShape& shape() const { return shape_; }

  // Times at which the truth dynamics are discontinuous in t (e.g. a disturbance switching on
  // or off); the simulator restarts the integrator there.
  virtual std::vector<double> DiscontinuityTimes() const { return {}; }

  // xdot = F(x, u, t) of this instance (truth dynamics including its disturbance).
  void CalcDerivatives(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                       const Eigen::Ref<const Eigen::VectorXd>& u,
                       Eigen::Ref<Eigen::VectorXd> xdot) const;

  // Measured chain coordinates y_i^(k), k < n, from the physical state (size channels*n).
  void CalcChainState(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                      Eigen::Ref<Eigen::VectorXd> chain) const;

  // u = b^-1 (nu - f) with this instance's parameters, before saturation. Returns false when
  // the inverse does not exist at x (b singular or non-finite); u is then unspecified.
  bool CalcInput(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                 const Eigen::Ref<const Eigen::VectorXd>& chain,
                 const Eigen::Ref<const Eigen::VectorXd>& nu, Eigen::Ref<Eigen::VectorXd> u) const;

 private:
  virtual void DoCalcDerivatives(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                                 const Eigen::Ref<const Eigen::VectorXd>& u,
                                 Eigen::Ref<Eigen::VectorXd> xdot) const = 0;
  virtual void DoCalcChainState(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                                Eigen::Ref<Eigen::VectorXd> chain) const = 0;
  virtual bool DoCalcInput(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                           const Eigen::Ref<const Eigen::VectorXd>& chain,
                           const Eigen::Ref<const Eigen::VectorXd>& nu,
                           Eigen::Ref<Eigen::VectorXd> u) const = 0;

  PlantShape shape_;
};

}  // namespace smctune
