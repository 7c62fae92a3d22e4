#include "smctune/model/reference.h"

#include <cmath>

namespace smctune {

double Sinusoid::Derivative(double t, int k) const {
  // d^k/dt^k sin(w t + p) = w^k sin(w t + p + k pi/2).
  constexpr double kHalfPi = 1.57079632679489661923;
  const double value = amplitude * std::pow(omega_rad_s, k) *
                       std::sin(omega_rad_s * t + phase_rad + k * kHalfPi);
  return k == 0 ? offset + value : value;
}

void SinusoidReference::Evaluate(double t, int order, double* out) const {
  // One sin and one cos per channel: the k-th derivative cycles through sin, cos, -sin, -cos.
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    const Sinusoid& c = channels_[i];
    const double angle = c.omega_rad_s * t + c.phase_rad;
    const double cycle[4] = {std::sin(angle), std::cos(angle), -std::sin(angle), -std::cos(angle)};
    double scale = c.amplitude;
    for (int k = 0; k <= order; ++k) {
      out[i * (order + 1) + k] = scale * cycle[k % 4];
      scale *= c.omega_rad_s;
    }
    out[i * (order + 1)] += c.offset;
  }
}

}  // namespace smctune
