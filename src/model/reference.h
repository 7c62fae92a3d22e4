#pragma once
// Reference trajectories y_d(t) with their time derivatives up to the chain order.

#include <memory>
#include <vector>

namespace smctune {

class Reference {
 public:
  virtual ~Reference() = default;
  virtual int num_channels() const = 0;
  // out[i*(order+1) + k] = k-th derivative of y_d,i at t, for k = 0..order.
  virtual void Evaluate(double t, int order, double* out) const = 0;
};

// y(t) = offset + amplitude * sin(omega * t + phase), all derivatives analytic.
struct Sinusoid {
  double offset = 0;       // output unit
  double amplitude = 0;    // output unit
  double omega_rad_s = 0;  // rad/s
  double phase_rad = 0;    // rad
  double Derivative(double t, int k) const;
};

class SinusoidReference final : public Reference {
 public:
  explicit SinusoidReference(std::vector<Sinusoid> channels) : channels_(std::move(channels)) {}
  int num_channels() const override { return static_cast<int>(channels_.size()); }
  void Evaluate(double t, int order, double* out) const override;
  const std::vector<Sinusoid>& channels() const { return channels_; }

 private:
  std::vector<Sinusoid> channels_;
};

}  // namespace smctune
