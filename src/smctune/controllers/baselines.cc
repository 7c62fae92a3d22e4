#include "smctune/controllers/baselines.h"

#include <algorithm>
#include <cmath>

#include "smctune/core/config_error.h"
#include "smctune/core/signed_power.h"

namespace smctune {
namespace {

std::string PerSecond(const std::string& unit, int exponent) {
  return unit + "/s" + (exponent > 1 ? "^" + std::to_string(exponent) : "");
}

}  // namespace

LinearSurfaceLaw::LinearSurfaceLaw(std::string_view name, int order) : order_(order) {
  if (order != 2 && order != 3) {
    throw ConfigError(std::string(name) + " supports chain orders 2 and 3, got " +
                      std::to_string(order));
  }
  specs_.push_back({"lambda", "1/s",
                    order == 2 ? "surface s = e' + lambda e: the error's rate on s = 0"
                               : "surface s = e'' + 2 lambda e' + lambda^2 e (double pole)",
                    0.0, HUGE_VAL, true, true, 1e-1, 1e2, true,
                    "lambda > 0: the surface is Hurwitz"});
}

void LinearSurfaceLaw::Surface(const double* e, double yd_n, double lambda, double* s,
                               double* nu_s) const {
  if (order_ == 2) {
    *s = e[1] + lambda * e[0];
    *nu_s = yd_n - lambda * e[1];
  } else {
    *s = e[2] + 2 * lambda * e[1] + lambda * lambda * e[0];
    *nu_s = yd_n - 2 * lambda * e[2] - lambda * lambda * e[1];
  }
}

SmcBoundaryLayer::SmcBoundaryLayer(int order, const ControllerOptions& options,
                                   const std::string& output_unit)
    : LinearSurfaceLaw("smc_bl", order) {
  FindViolations(options, "controller").ThrowIfAny();
  specs_.push_back({"K", PerSecond(output_unit, order), "switching gain", 0.0, HUGE_VAL, true,
                    true, 1e-1, 1e3, true, "K > 0"});
  specs_.push_back({"phi", PerSecond(output_unit, order - 1),
                    "boundary-layer width: sgn(s) -> sat(s / phi)", 0.0, HUGE_VAL, true, true,
                    1e-3, 1e3, true, "phi > 0"});
}

LawOutput SmcBoundaryLayer::CalcLaw(const LawPoint& point, const double* gains,
                                    double* /*zdot*/) const {
  LawOutput out;
  double nu_s = 0;
  Surface(point.e, point.yd[order_], gains[0], &out.sliding, &nu_s);
  out.nu = nu_s - gains[1] * std::clamp(out.sliding / gains[2], -1.0, 1.0);
  return out;
}

SuperTwisting::SuperTwisting(int order, const ControllerOptions& options,
                             const std::string& output_unit)
    : LinearSurfaceLaw("sta", order), options_(options) {
  FindViolations(options, "controller").ThrowIfAny();
  const std::string s_unit = PerSecond(output_unit, order - 1);
  specs_.push_back({"k1", "(" + s_unit + ")^(1/2)/s", "proportional term k1 sig(s)^(1/2)", 0.0,
                    HUGE_VAL, true, true, 1e-2, 1e2, true,
                    "k1 > 0 (sufficient bounds depend on the perturbation: Moreno & Osorio "
                    "2012)"});
  specs_.push_back({"k2", PerSecond(output_unit, order + 1), "integral term v' = -k2 sgn(s)",
                    0.0, HUGE_VAL, true, true, 1e-4, 1e3, true,
                    "k2 > 0 (above the perturbation's rate bound for robustness)"});
}

LawOutput SuperTwisting::CalcLaw(const LawPoint& point, const double* gains,
                                 double* zdot) const {
  LawOutput out;
  double nu_s = 0;
  Surface(point.e, point.yd[order_], gains[0], &out.sliding, &nu_s);
  out.nu = nu_s - gains[1] * SignedPower(out.sliding, 0.5) + point.z[0];
  zdot[0] = -gains[2] * std::tanh(out.sliding / options_.smoothing_width);
  return out;
}

void SuperTwisting::CalcInternalDerivatives(const LawPoint& point, const double* gains,
                                            double* zdot) const {
  double s = 0, nu_s = 0;
  Surface(point.e, 0.0, gains[0], &s, &nu_s);
  zdot[0] = -gains[2] * std::tanh(s / options_.smoothing_width);
}

}  // namespace smctune
