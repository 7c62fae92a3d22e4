#include "smctune/controllers/pid.h"

#include <algorithm>
#include <cmath>

#include "smctune/core/config_error.h"

namespace smctune {
namespace {

// "in*s^k/out" (k > 0), "in/out" (k = 0), "in/(out*s^-k)" (k < 0).
std::string GainUnit(const std::string& in, const std::string& out, int k) {
  const auto power = [](int m) { return m == 1 ? std::string("s") : "s^" + std::to_string(m); };
  if (k > 0) return in + "*" + power(k) + "/" + out;
  if (k < 0) return in + "/(" + out + "*" + power(-k) + ")";
  return in + "/" + out;
}

std::string FeedforwardName(int k) {
  switch (k) {
    case 1:
      return "kv";
    case 2:
      return "ka";
    case 3:
      return "kj";
    default:
      return "kff" + std::to_string(k);
  }
}

}  // namespace

Pid::Pid(const LawContext& context, const ControllerOptions& options, bool feedforward)
    : order_(context.order),
      channels_(context.channels()),
      feedforward_(feedforward),
      options_(options) {
  if (order_ < 2) {
    throw ConfigError(std::string(name()) + " supports chain orders >= 2 (it needs e'), got " +
                      std::to_string(order_));
  }
  FindViolations(options, "controller").ThrowIfAny();
  SMCTUNE_CHECK(context.inputs.size() == context.outputs.size() && !context.outputs.empty());
  const bool several = context.channels() > 1;
  for (int c = 0; c < context.channels(); ++c) {
    const std::string suffix = several ? "_" + context.outputs[c].name : "";
    const std::string& in = context.inputs[c].unit;
    const std::string& out = context.outputs[c].unit;
    const std::string of = several ? " of " + context.outputs[c].name : "";
    specs_.push_back({"kp" + suffix, GainUnit(in, out, 0), "proportional gain" + of, 0.0, HUGE_VAL,
                      true, true, 1e-2, 1e6, true, "kp > 0"});
    specs_.push_back({"ki" + suffix, GainUnit(in, out, -1), "integral gain" + of, 0.0, HUGE_VAL,
                      false, true, 1e-4, 1e7, true, "ki >= 0"});
    specs_.push_back({"kd" + suffix, GainUnit(in, out, 1), "derivative gain" + of, 0.0, HUGE_VAL,
                      false, true, 1e-4, 1e4, true, "kd >= 0"});
    if (!feedforward_) continue;
    for (int k = 1; k <= order_; ++k) {
      specs_.push_back({FeedforwardName(k) + suffix, GainUnit(in, out, k),
                        "feedforward of y_d^(" + std::to_string(k) + ")" + of, 0.0, HUGE_VAL, false,
                        true, 1e-6, 1e4, true,
                        "feedforward gains >= 0 (a positive control direction)"});
    }
  }
}

LawOutput Pid::CalcLaw(const LawPoint& point, const double* gains, double* zdot) const {
  const double* g = gains + point.channel * gains_per_channel();
  const double kp = g[0], ki = g[1], kd = g[2];
  const double e = point.e[0];
  const double xi = point.z[0], eta = point.z[1];
  double v = -(kp * e + ki * xi + kd * eta);
  if (feedforward_) {
    for (int k = 1; k <= order_; ++k) v += g[2 + k] * point.yd[k];
  }
  const double direction = point.input_direction;
  const double u = direction * v;
  const double saturated = std::clamp(u, point.input_lower, point.input_upper);
  // Back-calculation with T_t = max(kp / ki, T_f): ki T_t = max(kp, ki T_f).
  zdot[0] = e + direction * (u - saturated) / std::max(kp, ki * options_.derivative_filter);
  zdot[1] = (point.e[1] - eta) / options_.derivative_filter;
  LawOutput out;
  out.nu = u;
  out.sliding = e;
  return out;
}

}  // namespace smctune
