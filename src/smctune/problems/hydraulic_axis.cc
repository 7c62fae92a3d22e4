// Valve-controlled single-rod cylinder: see hydraulic_axis.h for the equations and sources.
//
// Stiffness (docs/models.md, hydraulic axis): the hydraulic spring gives omega_h = 59-94 rad/s,
// lightly damped, and
// the Jacobian eigenvalues reach -830 1/s near the pressure limits: integrate with BDF.

#include "smctune/problems/hydraulic_axis.h"

#include <cmath>

#include "smctune/core/config_error.h"

namespace smctune {
namespace {

PlantShape HydraulicShape(const HydraulicAxis::Params& p) {
  PlantShape shape;
  shape.states = {{"x_p", "m"}, {"v", "m/s"}, {"p1", "Pa"}, {"p2", "Pa"}};
  shape.inputs = {{"u", "V"}};
  shape.outputs = {{"x_p", "m"}};
  shape.chain_order = 3;
  shape.state_scales.resize(4);
  shape.state_scales << 1.0, 1.0, p.supply_pressure, p.supply_pressure;
  shape.input_lower = Eigen::VectorXd::Constant(1, -p.max_input);
  shape.input_upper = Eigen::VectorXd::Constant(1, p.max_input);
  return shape;
}

}  // namespace

HydraulicAxis::HydraulicAxis(const Params& params)
    : Plant(HydraulicShape(params)), params_(params) {}

double HydraulicAxis::OrificeRoot(double dp) const {
  const double dpt = params_.orifice_transition_pa;
  if (dpt == 0.0) return std::sqrt(std::max(dp, 0.0));
  return dp / std::sqrt(std::sqrt(dp * dp + dpt * dpt));
}

double HydraulicAxis::Acceleration(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const auto& p = params_;
  return (-p.friction * x[1] + p.a1 * x[2] - p.a2 * x[3] - p.external_force) / (p.mass + p.delta);
}

double HydraulicAxis::Phi(const Eigen::Ref<const Eigen::VectorXd>& x, bool positive_input) const {
  const auto& p = params_;
  const double v1 = p.a1 * x[0] + p.v01;
  const double v2 = p.a2 * (p.stroke - x[0]) + p.v02;
  const double g1 = positive_input ? OrificeRoot(p.supply_pressure - x[2])
                                   : OrificeRoot(x[2] - p.tank_pressure);
  const double g2 = positive_input ? OrificeRoot(x[3] - p.tank_pressure)
                                   : OrificeRoot(p.supply_pressure - x[3]);
  return p.flow_coefficient * p.bulk_modulus * (p.a1 * g1 / v1 + p.a2 * g2 / v2);
}

double HydraulicAxis::Psi(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const auto& p = params_;
  const double v1 = p.a1 * x[0] + p.v01;
  const double v2 = p.a2 * (p.stroke - x[0]) + p.v02;
  const double be = p.bulk_modulus;
  return -be * (p.a1 * p.a1 / v1 + p.a2 * p.a2 / v2) * x[1] +
         be * p.internal_leakage * (x[3] - x[2]) * (p.a1 / v1 + p.a2 / v2) -
         be * p.a1 * p.external_leakage1 * (x[2] - p.tank_pressure) / v1 +
         be * p.a2 * p.external_leakage2 * (x[3] - p.tank_pressure) / v2;
}

void HydraulicAxis::DoCalcDerivatives(double /*t*/, const Eigen::Ref<const Eigen::VectorXd>& x,
                                      const Eigen::Ref<const Eigen::VectorXd>& u,
                                      Eigen::Ref<Eigen::VectorXd> xdot) const {
  const auto& p = params_;
  const double xp = x[0], v = x[1], p1 = x[2], p2 = x[3];
  const double v1 = p.a1 * xp + p.v01;
  const double v2 = p.a2 * (p.stroke - xp) + p.v02;
  const bool positive = u[0] >= 0.0;
  const double g1 = positive ? OrificeRoot(p.supply_pressure - p1) : OrificeRoot(p1 - p.tank_pressure);
  const double g2 = positive ? OrificeRoot(p2 - p.tank_pressure) : OrificeRoot(p.supply_pressure - p2);
  const double q1 = p.flow_coefficient * u[0] * g1;
  const double q2_out = p.flow_coefficient * u[0] * g2;
  const double q_internal = p.internal_leakage * (p2 - p1);
  const double q_external1 = p.external_leakage1 * (p1 - p.tank_pressure);
  const double q_external2 = p.external_leakage2 * (p2 - p.tank_pressure);
  xdot[0] = v;
  xdot[1] = Acceleration(x);
  xdot[2] = p.bulk_modulus / v1 * (q1 - p.a1 * v + q_internal - q_external1);
  xdot[3] = p.bulk_modulus / v2 * (-q2_out + p.a2 * v - q_internal - q_external2);
}

void HydraulicAxis::DoCalcChainState(double /*t*/, const Eigen::Ref<const Eigen::VectorXd>& x,
                                     Eigen::Ref<Eigen::VectorXd> chain) const {
  chain[0] = x[0];
  chain[1] = x[1];
  chain[2] = Acceleration(x);  // measured acceleration of the true plant ([A], docs/models.md)
}

bool HydraulicAxis::DoCalcInput(double /*t*/, const Eigen::Ref<const Eigen::VectorXd>& x,
                                const Eigen::Ref<const Eigen::VectorXd>& chain,
                                const Eigen::Ref<const Eigen::VectorXd>& nu,
                                Eigen::Ref<Eigen::VectorXd> u) const {
  const auto& p = params_;
  // x3' = nu under the nominal model  <=>  phi u = M nu + b x3 - psi (+ Fe' = 0).
  const double w = (p.mass + p.delta) * nu[0] + p.friction * chain[2] - Psi(x);
  const double phi = Phi(x, w >= 0.0);
  u[0] = w / phi;
  return std::isfinite(u[0]) && phi > 0.0;
}

Eigen::Vector4d HydraulicAxis::InitialState(double position, double velocity,
                                            double acceleration, double pressure_offset) const {
  const auto& p = params_;
  const double f0 = p.friction * velocity + p.external_force + (p.mass + p.delta) * acceleration;
  const double r2 = (p.a1 / p.a2) * (p.a1 / p.a2);
  const double p2 =
      (p.supply_pressure - f0 / p.a1 + r2 * p.tank_pressure) / (r2 + p.a2 / p.a1) +
      pressure_offset;
  double p1 = (f0 + p.a2 * p2) / p.a1;
  Eigen::Vector4d x(position, velocity, p1, p2);
  // Polish p1 (a few ulps at most) so that the measured x3(0) equals `acceleration` exactly.
  double best_error = std::abs(Acceleration(x) - acceleration);
  double best_p1 = p1;
  for (int direction : {-1, 1}) {
    double trial = p1;
    for (int step = 0; step < 16 && best_error > 0.0; ++step) {
      trial = std::nextafter(trial, direction * HUGE_VAL);
      x[2] = trial;
      const double error = std::abs(Acceleration(x) - acceleration);
      if (error < best_error) {
        best_error = error;
        best_p1 = trial;
      }
    }
  }
  x[2] = best_p1;
  return x;
}

std::vector<ParamSpec> HydraulicAxis::ParamSpecs() {
  const double inf = HUGE_VAL;
  return {
      {"mass", 270, "kg", "nominal load mass M (the controller's model)", "[P] Table 5", 0, inf,
       true},
      {"friction", 418.33, "N*s/m", "viscous friction b", "[P] Table 5", 0, inf},
      {"a1", 8.04e-4, "m^2", "piston area, bore side", "[P] = [LUT]", 0, inf, true},
      {"a2", 4.24e-4, "m^2", "annulus area, rod side", "[P] = [LUT]", 0, inf, true},
      {"v01", 2.13e-4, "m^3", "dead volume of chamber 1", "[P] Table 5", 0, inf, true},
      {"v02", 1.07e-4, "m^3", "dead volume of chamber 2", "[P] Table 5", 0, inf, true},
      {"stroke", 1.0, "m", "maximum piston position L", "[P] = [LUT]", 0, inf, true},
      {"bulk_modulus", 7e8, "Pa", "effective bulk modulus beta_e", "[P] Table 5", 0, inf, true},
      {"supply_pressure", 1.4e7, "Pa", "supply pressure Ps (14 MPa)", "[P] value, [LUT] unit (E14)",
       0, inf, true},
      {"tank_pressure", 9e5, "Pa", "return pressure Pa (0.9 MPa)", "[P] value, [A] unit (E14)", 0,
       inf},
      {"flow_coefficient", 3.021e-8, "m^3/(s*V*sqrt(Pa))", "valve flow coefficient Cs", "[LUT]",
       0, inf, true},
      {"internal_leakage", 1.19e-12, "m^3/(s*Pa)", "internal leakage Ki", "[LUT]", 0, inf},
      {"external_leakage1", 1.038e-13, "m^3/(s*Pa)", "external leakage KE1", "[LUT]", 0, inf},
      {"external_leakage2", 8.485e-13, "m^3/(s*Pa)", "external leakage KE2", "[LUT]", 0, inf},
      {"external_force", 0, "N", "constant external force Fe", "[A] horizontal slider"},
      {"max_input", 10, "V", "valve command limit, |u| <= max_input", "[LUT]", 0, inf, true},
      {"orifice_transition_pa", 1e4, "Pa",
       "regularisation width of the orifice root; 0 gives sqrt(max(dp, 0)) (E16)", "[A]", 0, inf},
  };
}

std::vector<ParamSpec> HydraulicAxis::TruthSpecs() {
  ParamSpec delta{"delta", 60.0, "kg", "load-mass error: the true plant moves mass + delta",
                  "[P] range 0..60, constant worst case [A]", 0, HUGE_VAL};
  delta.nominal_value = 0.0;
  delta.uncertainty_lower = 0.0;
  delta.uncertainty_upper = 60.0;
  // Held-out evaluation [A] (issue 4): the whole range, not only its ends.
  return {WithHeldOut(delta, 0.0, 60.0)};
}

HydraulicAxis::Params HydraulicAxis::FromValues(const ParamValues& values,
                                                const ParamValues& truth) {
  Params p;
  p.mass = Get(values, "mass");
  p.delta = Get(truth, "delta");
  p.friction = Get(values, "friction");
  p.a1 = Get(values, "a1");
  p.a2 = Get(values, "a2");
  p.v01 = Get(values, "v01");
  p.v02 = Get(values, "v02");
  p.stroke = Get(values, "stroke");
  p.bulk_modulus = Get(values, "bulk_modulus");
  p.supply_pressure = Get(values, "supply_pressure");
  p.tank_pressure = Get(values, "tank_pressure");
  p.flow_coefficient = Get(values, "flow_coefficient");
  p.internal_leakage = Get(values, "internal_leakage");
  p.external_leakage1 = Get(values, "external_leakage1");
  p.external_leakage2 = Get(values, "external_leakage2");
  p.external_force = Get(values, "external_force");
  p.max_input = Get(values, "max_input");
  p.orifice_transition_pa = Get(values, "orifice_transition_pa");
  Violations v;
  if (!(p.tank_pressure < p.supply_pressure)) {
    v.Add("plant.tank_pressure", p.tank_pressure,
          "plant.tank_pressure < plant.supply_pressure = " + FormatNumber(p.supply_pressure));
  }
  v.ThrowIfAny();
  return p;
}

}  // namespace smctune
