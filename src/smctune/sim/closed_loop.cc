#include "smctune/sim/closed_loop.h"

#include <algorithm>
#include <cmath>

#include "smctune/core/config_error.h"
#include "smctune/core/same_bits.h"

namespace smctune {

Eigen::VectorXd InputDirections(const Plant& nominal, const Eigen::VectorXd& x0) {
  const int channels = nominal.num_channels();
  Eigen::VectorXd directions = Eigen::VectorXd::Ones(channels);
  Eigen::VectorXd chain(channels * nominal.chain_order()), u0(channels), u1(channels);
  nominal.CalcChainState(0.0, x0, chain);
  Eigen::VectorXd nu = Eigen::VectorXd::Zero(channels);
  if (!nominal.CalcInput(0.0, x0, chain, nu, u0)) return directions;
  for (int i = 0; i < channels; ++i) {
    nu.setZero();
    nu[i] = 1.0;
    if (nominal.CalcInput(0.0, x0, chain, nu, u1) && u1[i] < u0[i]) directions[i] = -1.0;
  }
  return directions;
}

ClosedLoop::ClosedLoop(const Plant& truth, const Plant& nominal, const Controller& controller,
                       const Gains& gains, const Reference& reference,
                       Eigen::VectorXd input_directions)
    : truth_(truth),
      nominal_(nominal),
      controller_(controller),
      gains_(gains),
      reference_model_(reference),
      nx_(truth.num_states()),
      channels_(truth.num_channels()),
      order_(truth.chain_order()),
      nz_per_channel_(controller.num_internal_states()),
      nz_(channels_ * nz_per_channel_) {
  SMCTUNE_CHECK(nominal.num_states() == nx_ && nominal.num_channels() == channels_);
  SMCTUNE_CHECK(controller.order() == order_);
  SMCTUNE_CHECK(reference.num_channels() == channels_);
  SMCTUNE_CHECK(gains.size() == controller.num_gains());
  SMCTUNE_CHECK(controller.channels() == 0 || controller.channels() == channels_);
  input_directions_ = input_directions.size() == 0 ? Eigen::VectorXd::Ones(channels_)
                                                   : std::move(input_directions);
  SMCTUNE_CHECK(input_directions_.size() == channels_);
  chain_.resize(channels_ * order_);
  errors_.resize(channels_ * order_);
  sliding_.resize(channels_);
  reference_.resize(channels_ * (order_ + 1));
  nu_.resize(channels_);
  u_.resize(channels_);
  command_ = Eigen::VectorXd::Zero(channels_);
  zdot_.resize(nz_);
  evaluated_y_.resize(num_states());
}

Eigen::VectorXd ClosedLoop::InitialState(const Eigen::VectorXd& x0) const {
  SMCTUNE_CHECK(x0.size() == nx_);
  Eigen::VectorXd y = Eigen::VectorXd::Zero(num_states());
  y.head(nx_) = x0;
  return y;
}

void ClosedLoop::EvaluateErrors(double t, const double* y) {
  // Bits, not ==: -0 and 0 are different inputs to a model.
  const std::size_t n = static_cast<std::size_t>(num_states());
  if (evaluated_ && SameBits(t, evaluated_t_) && SameBits(y, evaluated_y_.data(), n)) return;
  evaluated_ = false;  // until the evaluation below is whole (a model may throw)
  law_evaluated_ = false;
  zdot_evaluated_ = false;
  const Eigen::Map<const Eigen::VectorXd> x(y, nx_);
  reference_model_.Evaluate(t, order_, reference_.data());
  truth_.CalcChainState(t, x, chain_);  // measurements come from the true plant
  for (int i = 0; i < channels_; ++i) {
    for (int k = 0; k < order_; ++k) {
      errors_[i * order_ + k] = chain_[i * order_ + k] - reference_[i * (order_ + 1) + k];
    }
  }
  evaluated_t_ = t;
  std::copy(y, y + n, evaluated_y_.data());
  evaluated_ = true;
}

LawPoint ClosedLoop::Point(int channel, const double* y) const {
  LawPoint point;
  point.channel = channel;
  point.e = errors_.data() + channel * order_;
  point.yd = reference_.data() + channel * (order_ + 1);
  point.z = y + nx_ + channel * nz_per_channel_;
  // The controller's knowledge of its actuator: the nominal model's range.
  point.input_lower = nominal_.shape().input_lower[channel];
  point.input_upper = nominal_.shape().input_upper[channel];
  point.input_direction = input_directions_[channel];
  return point;
}

ControlStatus ClosedLoop::EvaluateLaw(double t, const double* y) {
  EvaluateErrors(t, y);
  if (law_evaluated_) return law_status_;
  bool finite = true;
  for (int i = 0; i < channels_; ++i) {
    const LawOutput out =
        controller_.CalcLaw(Point(i, y), gains_.data(), zdot_.data() + i * nz_per_channel_);
    nu_[i] = out.nu;
    sliding_[i] = out.sliding;
    finite = finite && std::isfinite(out.nu);
  }
  law_status_ = finite ? ControlStatus::kOk : ControlStatus::kSingularLaw;
  law_evaluated_ = true;
  zdot_evaluated_ = true;  // CalcLaw's z' is CalcInternalDerivatives', bit for bit
  return law_status_;
}

void ClosedLoop::EvaluateInternalDerivatives(double t, const double* y) {
  EvaluateErrors(t, y);
  if (zdot_evaluated_) return;
  for (int i = 0; i < channels_; ++i) {
    controller_.CalcInternalDerivatives(Point(i, y), gains_.data(),
                                        zdot_.data() + i * nz_per_channel_);
  }
  zdot_evaluated_ = true;
}

ControlStatus ClosedLoop::CalcControl(double t, const double* y, double* u) {
  const ControlStatus law = EvaluateLaw(t, y);
  if (law != ControlStatus::kOk) return law;
  const Eigen::Map<const Eigen::VectorXd> x(y, nx_);
  Eigen::Map<Eigen::VectorXd> u_out(u, channels_);
  if (controller_.commands_input()) {
    u_out = nu_;
  } else if (!nominal_.CalcInput(t, x, chain_, nu_, u_out)) {
    return ControlStatus::kSingularInput;
  }
  command_ = u_out;
  const auto& shape = truth_.shape();
  for (int j = 0; j < channels_; ++j) {
    u[j] = std::clamp(u[j], shape.input_lower[j], shape.input_upper[j]);
  }
  return ControlStatus::kOk;
}

ControlStatus ClosedLoop::CalcDerivatives(double t, const double* y, const double* u_held,
                                          double* ydot) {
  ControlStatus status = ControlStatus::kOk;
  if (u_held == nullptr) {
    status = CalcControl(t, y, u_.data());
    if (status != ControlStatus::kOk) return status;
  } else {
    // z' only (a held input does not depend on nu); a law without internal states needs nothing.
    if (nz_ > 0) EvaluateInternalDerivatives(t, y);
    u_ = Eigen::Map<const Eigen::VectorXd>(u_held, channels_);
  }
  Eigen::Map<Eigen::VectorXd>(ydot + nx_, nz_) = zdot_;
  const Eigen::Map<const Eigen::VectorXd> x(y, nx_);
  Eigen::Map<Eigen::VectorXd> xdot(ydot, nx_);
  truth_.CalcDerivatives(t, x, u_, xdot);
  return status;
}

}  // namespace smctune
