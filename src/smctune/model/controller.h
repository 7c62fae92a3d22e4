#pragma once
// The controller interface: a per-channel law on the chain form.
//
// A Controller is immutable; gains are passed in on every call. Internal states (such as the
// INTSMC integral z) are declared by num_internal_states() and integrated by the simulator inside
// the CVODE state vector: the controller only returns their derivatives.
//
// For channel i with chain order n, the law receives (LawPoint) the error chain
//   e[k] = y^(k) - y_d^(k),  k = 0..n-1,
// the reference chain y_d^(k), k = 0..n, the channel's internal states z and its input range,
// and returns the sliding variable that the switching term acts on, zdot, and either
//   * the desired n-th derivative nu, which the plant's nominal inverse turns into u (the
//     sliding-mode laws), or
//   * the channel's input command u itself (commands_input(): a PID acting on the plant input,
//     without a model).

#include <Eigen/Core>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "smctune/core/violations.h"
#include "smctune/model/signal_info.h"

namespace smctune {

// One tunable gain: the tuner searches exactly these.
struct GainSpec {
  std::string name;         // config key within [controller], e.g. "lambda"
  std::string unit;         // SI unit (for fractional powers: the unit at alpha = 1)
  std::string description;  // one line
  // Admissible range (the law is defined and the stability argument holds).
  double lower = 0;
  double upper = std::numeric_limits<double>::infinity();
  bool lower_open = true;
  bool upper_open = true;
  // Default search range for the tuner, inside the admissible range.
  double search_lower = 0;
  double search_upper = 0;
  bool log_scale = false;  // positive gains spanning decades are searched in log scale
  std::string rule_note;   // why the admissible range is what it is (shown in messages)
};

using Gains = Eigen::VectorXd;  // ordered as gain_specs()

struct LawOutput {
  double nu = 0;       // desired y^(n); the input command u when commands_input()
  double sliding = 0;  // the variable inside the switching term (sigma or s; a PID: e)
};

// What a law is built for: the plant's chain order and its channels' signals.
struct LawContext {
  int order = 2;
  std::vector<SignalInfo> outputs;  // tracked outputs, one per channel
  std::vector<SignalInfo> inputs;   // plant inputs, one per channel (channel i drives input i)
  int channels() const { return static_cast<int>(outputs.size()); }
  // The tracked output's SI unit (the sliding-mode laws name their gains' units with it).
  const std::string& output_unit() const { return outputs.front().unit; }
};

// One channel's inputs to the law at one instant (pointers into the caller's storage).
struct LawPoint {
  int channel = 0;
  const double* e = nullptr;   // order() entries, e^(k)
  const double* yd = nullptr;  // order() + 1 entries, y_d^(k)
  const double* z = nullptr;   // num_internal_states() entries
  // The channel's input range (the nominal model's saturation limits; may be infinite).
  double input_lower = -std::numeric_limits<double>::infinity();
  double input_upper = std::numeric_limits<double>::infinity();
  // The channel's control direction, +1 or -1: the sign with which its input acts on y^(n) in the
  // controller's model at the run's start (what a law that commands the input acts through).
  double input_direction = 1.0;
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string_view name() const = 0;
  virtual int order() const = 0;  // chain order n the law is built for
  virtual const std::vector<GainSpec>& gain_specs() const = 0;
  int num_gains() const { return static_cast<int>(gain_specs().size()); }
  virtual int num_internal_states() const = 0;  // per channel
  // Units, for output headers: the sliding variable has the unit of y / s^k and an internal
  // state that of y / s^m, with k and m returned here.
  virtual int sliding_time_exponent() const = 0;
  virtual int internal_state_time_exponent(int /*state*/) const { return 0; }
  // True when CalcLaw's nu is the input command itself (no nominal inverse).
  virtual bool commands_input() const { return false; }
  // The channel count the law was built for, where its gains are per channel (0: any count).
  virtual int channels() const { return 0; }

  // Checks each gain against its admissible range; keys are prefixed with `section`
  // (e.g. "controller"). One message per violated rule.
  Violations ValidateGains(const Gains& gains, const std::string& section) const;

  // Evaluates the law for one channel. `gains` has num_gains() entries, `zdot` (written)
  // num_internal_states(). A non-finite nu means the law is singular at this point (the
  // simulator reports it as such).
  virtual LawOutput CalcLaw(const LawPoint& point, const double* gains, double* zdot) const = 0;

  // The internal states' derivatives alone: what CalcLaw writes to zdot, bit for bit. The
  // simulator calls it in the right-hand side between the samples of a held input, where nu is
  // not used. The default evaluates the whole law; a law with internal states overrides it when
  // zdot is cheaper than nu.
  virtual void CalcInternalDerivatives(const LawPoint& point, const double* gains,
                                       double* zdot) const;

  // Channel 0 with unlimited input, the reference chain zero but y_d^(n) = yd_n: a shorthand
  // for the tests of the chain-form laws (which read only y_d^(n)).
  LawOutput CalcLaw(const double* e, double yd_n, const double* z, const double* gains,
                    double* zdot) const;
  void CalcInternalDerivatives(const double* e, const double* z, const double* gains,
                               double* zdot) const;
};

}  // namespace smctune
