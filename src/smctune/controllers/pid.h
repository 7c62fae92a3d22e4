#pragma once
// PID on the tracking error, acting on the plant input directly (no model, no nominal inverse),
// as industry would use one: per channel c, with e = y - y_d, the channel's control direction d
// (+1 or -1, LawPoint::input_direction) and two internal states, the integral xi and the
// filtered error rate eta (xi(0) = eta(0) = 0),
//   u_cmd = d (-(kp e + ki xi + kd eta) [+ sum_{k=1..n} kff_k y_d^(k)])   ("pid_ff": feedforward)
//   eta'  = (e' - eta) / T_f                               T_f = controller.derivative_filter
//   xi'   = e + d (u_cmd - sat(u_cmd)) / (ki T_t)          back-calculation anti-windup
// sat() is the channel's input range. The back-calculation is Astrom & Hagglund's (Advanced PID
// Control, 2006, Sec. 3.5) with tracking time T_t = max(T_i, T_f), T_i = kp / ki: it keeps the
// integral from winding up while the input saturates and vanishes inside the range; T_t >= T_f
// bounds its rate by the filter's (ki T_t = max(kp, ki T_f)). The rate filter acts on the
// measured e' (the chain-form measurement), so eta starts at 0 without a kick from e(0).
//
// Each channel has its own gains (a joint's PID sees its own inertia): channel-major blocks
// [kp, ki, kd, (kv, ka, kj, ...)], suffixed with the output's name when there are several
// channels (kp_q1, ...). With the direction d taken from the model, kp > 0 and ki, kd >= 0 are
// the admissible gains (whether they stabilise the plant is what the tuning decides), and a
// feedforward gain is >= 0.

#include <string>
#include <vector>

#include "smctune/controllers/controller_options.h"
#include "smctune/model/controller.h"

namespace smctune {

class Pid final : public Controller {
 public:
  // Throws ConfigError for chain orders below 2 (the law needs e') or invalid options.
  Pid(const LawContext& context, const ControllerOptions& options, bool feedforward);

  std::string_view name() const override { return feedforward_ ? "pid_ff" : "pid"; }
  int order() const override { return order_; }
  const std::vector<GainSpec>& gain_specs() const override { return specs_; }
  int num_internal_states() const override { return 2; }
  int sliding_time_exponent() const override { return 0; }
  // xi has the unit of y*s, eta that of y/s.
  int internal_state_time_exponent(int state) const override { return state == 0 ? -1 : 1; }
  bool commands_input() const override { return true; }
  int channels() const override { return channels_; }
  using Controller::CalcLaw;
  LawOutput CalcLaw(const LawPoint& point, const double* gains, double* zdot) const override;

  // Gains per channel: 3, plus the order's feedforward gains for pid_ff.
  int gains_per_channel() const { return 3 + (feedforward_ ? order_ : 0); }

 private:
  int order_;
  int channels_;
  bool feedforward_;
  ControllerOptions options_;
  std::vector<GainSpec> specs_;
};

}  // namespace smctune
