#include "smctune/controllers/ntsmc.h"

#include <cmath>

#include "smctune/core/config_error.h"
#include "smctune/core/signed_power.h"

namespace smctune {

Ntsmc::Ntsmc(int order, const ControllerOptions& options, const std::string& output_unit)
    : order_(order), options_(options) {
  if (order != 2 && order != 3) {
    throw ConfigError("ntsmc supports chain orders 2 and 3, got " + std::to_string(order));
  }
  FindViolations(options, "controller").ThrowIfAny();
  specs_.push_back({"beta", "1/s", "surface weight, s = E + (1/beta) sig(E')^(p/q)", 0.0,
                    HUGE_VAL, true, true, 1e-2, 1e2, true});
  specs_.push_back({"p_over_q", "1", "terminal exponent p/q of Feng et al. (2002)", 1.0, 2.0,
                    true, true, 1.0001, 1.9, false});
  if (order == 3) {
    specs_.push_back({"k0", "1/s",
                      "filter E = e' + k0 e of the 3rd-order extension (docs/models.md)", 0.0,
                      HUGE_VAL, true, true, 1e-2, 1e2, true});
  }
  specs_.push_back({"K", output_unit + "/s^" + std::to_string(order),
                    "switching gain K = zeta_d + eta", 0.0, HUGE_VAL, true, true, 1e-1, 1e3,
                    true});
}

LawOutput Ntsmc::CalcLaw(const LawPoint& point, const double* gains, double* /*zdot*/) const {
  const double* e = point.e;
  const double yd_n = point.yd[order_];
  const double beta = gains[0];
  const double p_over_q = gains[1];
  const double k0 = order_ == 3 ? gains[2] : 0.0;
  const double k_switch = gains[order_ == 3 ? 3 : 2];

  // The filtered error E and its derivative; for n = 2, E = e.
  const double big_e = order_ == 3 ? e[1] + k0 * e[0] : e[0];
  const double big_e_dot = order_ == 3 ? e[2] + k0 * e[1] : e[1];
  const double s = big_e + SignedPower(big_e_dot, p_over_q) / beta;

  LawOutput out;
  out.sliding = s;
  out.nu = yd_n - (order_ == 3 ? k0 * e[2] : 0.0) -
           beta / p_over_q * SignedPower(big_e_dot, 2.0 - p_over_q) -
           k_switch * std::tanh(s / options_.smoothing_width);
  return out;
}

}  // namespace smctune
