#pragma once
// Valve-controlled single-rod hydraulic cylinder (docs/models.md, hydraulic axis; paper Eqs. 19-30,
// Tables 4-5).
//
// Truth model, physical order 4, state x = [x_p (m), v (m/s), p1 (Pa), p2 (Pa)], input u (V):
//   V1 = A1 x_p + v01,   V2 = A2 (L - x_p) + v02                                    (Eq. 22)
//   u >= 0: g1 = r(Ps - p1), g2 = r(p2 - Pa);   u < 0: g1 = r(p1 - Pa), g2 = r(Ps - p2)
//   Q1 = Cs u g1 (into chamber 1),  Q2o = Cs u g2 (out of chamber 2)                  (Eq. 21)
//   QI = Ki (p2 - p1),  QE1 = KE1 (p1 - Pa),  QE2 = KE2 (p2 - Pa)
//   p1' = be/V1 (Q1 - A1 v + QI - QE1)
//   p2' = be/V2 (-Q2o + A2 v - QI - QE2)                                   (Eq. 20, E12 corrected)
//   (M + delta) v' = -b v + A1 p1 - A2 p2 - Fe                                        (Eq. 19)
// r(dp) is the orifice root (E16): sqrt(max(dp, 0)) when orifice_transition_pa = 0, otherwise
// the regularised dp / (dp^2 + dpt^2)^(1/4), smooth through dp = 0 (for variable-step solvers).
// The input is saturated to +-u_max by the simulator.
//
// Third-order chain form used by the controller (exact, docs/models.md, hydraulic axis; E13
// corrected):
//   x3 = x_p'' = (-b v + A1 p1 - A2 p2 - Fe) / (M + delta)       (measured)
//   x3' = (-b x3 + phi(x, sgn u) u + psi(x)) / (M + delta)
//   phi = Cs be (A1 g1/V1 + A2 g2/V2) > 0 for Pa < p1, p2 < Ps
//   psi = -be (A1^2/V1 + A2^2/V2) v + be Ki (p2 - p1)(A1/V1 + A2/V2)
//         - be A1 KE1 (p1 - Pa)/V1 + be A2 KE2 (p2 - Pa)/V2
// The controller's nominal model uses M (delta = 0); the truth uses M + delta. Sign of u without
// an algebraic loop: phi > 0 on both branches, so sgn u = sgn w with w = M nu + b x3 - psi, and
// u = w / phi(branch of sgn w).

#include <string_view>

#include "smctune/core/param_spec.h"
#include "smctune/model/plant.h"

namespace smctune {

class HydraulicAxis final : public Plant {
 public:
  struct Params {
    double mass = 270;           // kg, nominal load mass M [P Table 5]
    double delta = 0;            // kg, load-mass error: the plant moves M + delta [P, 0..60]
    double friction = 418.33;    // N*s/m, viscous friction b [P]
    double a1 = 8.04e-4;         // m^2, piston area (bore side) [P = LUT]
    double a2 = 4.24e-4;         // m^2, annulus area (rod side) [P = LUT]
    double v01 = 2.13e-4;        // m^3, dead volume of chamber 1 incl. line [P]
    double v02 = 1.07e-4;        // m^3, dead volume of chamber 2 incl. line [P]
    double stroke = 1.0;         // m, maximum piston position L [P = LUT]
    double bulk_modulus = 7e8;   // Pa, effective bulk modulus beta_e [P]
    double supply_pressure = 1.4e7;  // Pa, Ps [P value, LUT unit, E14]
    double tank_pressure = 9e5;      // Pa, Pa [P value, unit A, E14]
    double flow_coefficient = 3.021e-8;  // m^3/(s*V*sqrt(Pa)), valve Cs [LUT]
    double internal_leakage = 1.19e-12;  // m^3/(s*Pa), Ki [LUT]
    double external_leakage1 = 1.038e-13;  // m^3/(s*Pa), KE1 [LUT]
    double external_leakage2 = 8.485e-13;  // m^3/(s*Pa), KE2 [LUT]
    double external_force = 0;   // N, constant Fe (Fe' = 0) [A: horizontal slider]
    double max_input = 10;       // V, valve command limit [LUT]
    double orifice_transition_pa = 1e4;  // Pa, dpt of the regularised root; 0: sqrt(max(dp,0)) [A]
  };

  explicit HydraulicAxis(const Params& params);
  std::string_view name() const override { return "hydraulic_axis"; }
  const Params& params() const { return params_; }

  // Pieces of the chain form, exposed for tests and reports.
  double Acceleration(const Eigen::Ref<const Eigen::VectorXd>& x) const;  // x3, m/s^2
  double Phi(const Eigen::Ref<const Eigen::VectorXd>& x, bool positive_input) const;
  double Psi(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  double OrificeRoot(double dp) const;

  // Chamber pressures of steady, load-free motion consistent with (x_p, v, x3) (docs/models.md,
  // hydraulic axis):
  //   A1 p1 - A2 p2 = F0 = b v + Fe + (M + delta) x3,   (Ps - p1)/(p2 - Pa) = (A1/A2)^2.
  // p1 is then polished by a few ulps so that Acceleration() returns x3 exactly in floating
  // point: the regulation scenario starts with e''(0) = 0 exactly, as the paper states.
  // `pressure_offset` (Pa) raises p2 by that much and p1 by A2/A1 of it: another pre-load of
  // the same force balance (x3(0) unchanged), for studying the unstated initial pressures (E15).
  Eigen::Vector4d InitialState(double position, double velocity, double acceleration,
                               double pressure_offset = 0.0) const;

  static std::vector<ParamSpec> ParamSpecs();
  static std::vector<ParamSpec> TruthSpecs();
  static Params FromValues(const ParamValues& params, const ParamValues& truth);

 private:
  void DoCalcDerivatives(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                         const Eigen::Ref<const Eigen::VectorXd>& u,
                         Eigen::Ref<Eigen::VectorXd> xdot) const override;
  void DoCalcChainState(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                        Eigen::Ref<Eigen::VectorXd> chain) const override;
  bool DoCalcInput(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                   const Eigen::Ref<const Eigen::VectorXd>& chain,
                   const Eigen::Ref<const Eigen::VectorXd>& nu,
                   Eigen::Ref<Eigen::VectorXd> u) const override;

  Params params_;
};

}  // namespace smctune
