#pragma once
// Reference trajectories y_d(t) with their time derivatives up to the chain order.

#include <array>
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
  explicit SinusoidReference(std::vector<Sinusoid> channels);
  int num_channels() const override { return static_cast<int>(channels_.size()); }
  void Evaluate(double t, int order, double* out) const override;
  const std::vector<Sinusoid>& channels() const { return channels_; }

 private:
  std::vector<Sinusoid> channels_;
  // Per channel: sin and cos of its angle where that does not depend on t (omega = +0, so the
  // angle is +0 + phase at every finite t >= +0: a regulation scenario), else NaN.
  std::vector<std::array<double, 2>> still_;
};

// A reference with its values tabulated on a uniform grid t_k = k * dt, k = 0, ..., rows - 1.
// The simulator evaluates the reference at every point of its output grid in every run (the
// robot's 20 001 points per 20 s run: a sin and a cos per channel each), and every member of a
// tuning set and every evaluation of a search visit the same grid; the table computes those
// values once. Evaluate copies the table's row where t is a grid time exactly (t == k * dt in
// double, as the simulator forms its output times) and `order` is the table's, and asks the base
// anywhere else (the integrator's own times). Either way the values are the base's, bit for bit.
class TabulatedReference final : public Reference {
 public:
  // The table of `base` at k * dt (dt > 0, s) for k < rows, derivatives 0 ... order.
  TabulatedReference(std::shared_ptr<const Reference> base, double dt, long rows, int order);
  // `base` off the grid, and on it the table of `same`, which must hold base's values there
  // (SameValues): members whose references agree on the grid share one table.
  TabulatedReference(std::shared_ptr<const Reference> base, const TabulatedReference& same);

  int num_channels() const override { return base_->num_channels(); }
  void Evaluate(double t, int order, double* out) const override;
  // The same grid, order and tabulated values as `other`.
  bool SameValues(const TabulatedReference& other) const;
  std::size_t table_bytes() const { return sizeof(double) * table_->size(); }

 private:
  std::shared_ptr<const Reference> base_;
  double dt_ = 0;
  long rows_ = 0;
  int order_ = 0;
  int width_ = 0;  // doubles per row: channels * (order + 1)
  std::shared_ptr<const std::vector<double>> table_;
};

}  // namespace smctune
