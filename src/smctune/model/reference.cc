#include "smctune/model/reference.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "smctune/core/config_error.h"
#include "smctune/core/same_bits.h"

namespace smctune {

double Sinusoid::Derivative(double t, int k) const {
  // d^k/dt^k sin(w t + p) = w^k sin(w t + p + k pi/2).
  constexpr double kHalfPi = 1.57079632679489661923;
  const double value = amplitude * std::pow(omega_rad_s, k) *
                       std::sin(omega_rad_s * t + phase_rad + k * kHalfPi);
  return k == 0 ? offset + value : value;
}

SinusoidReference::SinusoidReference(std::vector<Sinusoid> channels)
    : channels_(std::move(channels)) {
  for (const Sinusoid& c : channels_) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const bool still = c.omega_rad_s == 0 && !std::signbit(c.omega_rad_s);
    const double angle = 0.0 + c.phase_rad;  // omega * t + phase for omega = +0, t >= +0
    still_.push_back(still ? std::array<double, 2>{std::sin(angle), std::cos(angle)}
                           : std::array<double, 2>{nan, nan});
  }
}

void SinusoidReference::Evaluate(double t, int order, double* out) const {
  // One sin and one cos per channel: the k-th derivative cycles through sin, cos, -sin, -cos.
  // (+0 * t is +0 for every finite t >= +0, so a still channel's angle is its constructor's.)
  const bool from_still = std::isfinite(t) && !std::signbit(t);
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    const Sinusoid& c = channels_[i];
    double sin_angle = still_[i][0], cos_angle = still_[i][1];
    if (!from_still || std::isnan(sin_angle)) {
      const double angle = c.omega_rad_s * t + c.phase_rad;
      sin_angle = std::sin(angle);
      cos_angle = std::cos(angle);
    }
    const double cycle[4] = {sin_angle, cos_angle, -sin_angle, -cos_angle};
    double scale = c.amplitude;
    for (int k = 0; k <= order; ++k) {
      out[i * (order + 1) + k] = scale * cycle[k % 4];
      scale *= c.omega_rad_s;
    }
    out[i * (order + 1)] += c.offset;
  }
}

TabulatedReference::TabulatedReference(std::shared_ptr<const Reference> base, double dt,
                                       long rows, int order)
    : base_(std::move(base)),
      dt_(dt),
      rows_(rows),
      order_(order),
      width_(base_->num_channels() * (order + 1)) {
  SMCTUNE_CHECK(dt > 0 && rows > 0 && order >= 0);
  auto table = std::make_shared<std::vector<double>>(static_cast<std::size_t>(rows * width_));
  for (long k = 0; k < rows; ++k) {
    base_->Evaluate(static_cast<double>(k) * dt_, order_, table->data() + k * width_);
  }
  table_ = std::move(table);
}

TabulatedReference::TabulatedReference(std::shared_ptr<const Reference> base,
                                       const TabulatedReference& same)
    : base_(std::move(base)),
      dt_(same.dt_),
      rows_(same.rows_),
      order_(same.order_),
      width_(same.width_),
      table_(same.table_) {
  SMCTUNE_CHECK(base_->num_channels() == same.num_channels());
}

void TabulatedReference::Evaluate(double t, int order, double* out) const {
  if (order == order_) {
    const double k = std::nearbyint(t / dt_);
    if (k >= 0 && k < static_cast<double>(rows_) && k * dt_ == t) {
      const double* row = table_->data() + static_cast<long>(k) * width_;
      std::copy(row, row + width_, out);
      return;
    }
  }
  base_->Evaluate(t, order, out);
}

bool TabulatedReference::SameValues(const TabulatedReference& other) const {
  return dt_ == other.dt_ && rows_ == other.rows_ && order_ == other.order_ &&
         width_ == other.width_ &&
         (table_ == other.table_ || SameBits(table_->data(), other.table_->data(), table_->size()));
}

}  // namespace smctune
