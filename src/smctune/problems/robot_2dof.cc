// 2-DoF planar rigid manipulator: see robot_2dof.h for the equations.
//
// Key fact (docs/models.md, robot): both controllers cancel f and b exactly (computed torque), so
// with plant
// and controller sharing one model and d acting at acceleration level, the joint errors do not
// depend on m, L, g or the E3/E4 typos; those change the torque levels only.

#include "smctune/problems/robot_2dof.h"

#include <cmath>

#include "smctune/core/config_error.h"

namespace smctune {
namespace {

PlantShape RobotShape() {
  PlantShape shape;
  shape.states = {{"q1", "rad"}, {"q2", "rad"}, {"dq1", "rad/s"}, {"dq2", "rad/s"}};
  shape.inputs = {{"tau1", "N*m"}, {"tau2", "N*m"}};
  shape.outputs = {{"q1", "rad"}, {"q2", "rad"}};
  shape.chain_order = 2;
  shape.state_scales = Eigen::VectorXd::Ones(4);
  shape.input_lower = Eigen::VectorXd::Constant(2, -HUGE_VAL);
  shape.input_upper = Eigen::VectorXd::Constant(2, HUGE_VAL);
  return shape;
}

}  // namespace

Robot2Dof::Robot2Dof(const Params& params) : Plant(RobotShape()), params_(params) {}

std::vector<double> Robot2Dof::DiscontinuityTimes() const {
  if (params_.disturbance_amplitude == 0.0) return {};
  return {params_.disturbance_start_s, params_.disturbance_end_s};
}

double Robot2Dof::Disturbance(double t) const {
  if (t < params_.disturbance_start_s || t > params_.disturbance_end_s) return 0.0;
  return params_.disturbance_amplitude * std::sin(params_.disturbance_omega * t);
}

Robot2Dof::Trig Robot2Dof::CalcTrig(const Eigen::Ref<const Eigen::VectorXd>& x) {
  return {std::cos(x[0]), std::cos(x[1]), std::sin(x[1]), std::cos(x[0] + x[1])};
}

Eigen::Matrix2d Robot2Dof::Inertia(const Trig& trig) const {
  const auto& p = params_;
  const double m2l2l2 = p.m2 * p.l2 * p.l2;
  const double m2l1l2c2 = p.m2 * p.l1 * p.l2 * trig.c2;
  Eigen::Matrix2d d;
  d(0, 0) = (p.m1 + p.m2) * p.l1 * p.l1 + m2l2l2 + 2.0 * m2l1l2c2;
  d(0, 1) = m2l2l2 + m2l1l2c2;
  d(1, 0) = d(0, 1);
  d(1, 1) = m2l2l2;
  return d;
}

Eigen::Vector2d Robot2Dof::Bias(const Eigen::Ref<const Eigen::VectorXd>& x, const Trig& trig) const {
  const auto& p = params_;
  const double dq1 = x[2], dq2 = x[3];
  const double h = p.m2 * p.l1 * p.l2 * trig.s2;
  Eigen::Vector2d bias;
  if (p.model_variant == ModelVariant::kCorrected) {
    bias[0] = -h * (2.0 * dq1 * dq2 + dq2 * dq2) +
              ((p.m1 + p.m2) * p.l1 * trig.c1 + p.m2 * p.l2 * trig.c12) * p.g;
    bias[1] = h * dq1 * dq1 + p.m2 * p.l2 * trig.c12 * p.g;
  } else {
    bias[0] = -h * dq1 * dq1 - 2.0 * h * dq1 * dq2 +
              ((p.m1 + p.m2) * p.l1 * trig.c2 + p.m2 * p.l2 * trig.c12) * p.g;
    bias[1] = h * dq2 * dq2 + p.m2 * p.l2 * trig.c12 * p.g;
  }
  return bias;
}

void Robot2Dof::CalcInertia(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Matrix2d* d) const {
  *d = Inertia(CalcTrig(x));
}

Eigen::Vector2d Robot2Dof::CalcBias(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  return Bias(x, CalcTrig(x));
}

void Robot2Dof::DoCalcDerivatives(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                                  const Eigen::Ref<const Eigen::VectorXd>& u,
                                  Eigen::Ref<Eigen::VectorXd> xdot) const {
  const Trig trig = CalcTrig(x);
  const Eigen::Matrix2d d = Inertia(trig);
  // q'' = D^-1 (tau - C q' - G) + d(t); D is 2x2 SPD, solved in closed form (fixed-size Eigen
  // only: the right-hand side allocates nothing).
  const Eigen::Vector2d rhs = Eigen::Vector2d(u[0], u[1]) - Bias(x, trig);
  const double det = d(0, 0) * d(1, 1) - d(0, 1) * d(1, 0);
  const double disturbance = Disturbance(t);
  xdot[0] = x[2];
  xdot[1] = x[3];
  xdot[2] = (d(1, 1) * rhs[0] - d(0, 1) * rhs[1]) / det + disturbance;
  xdot[3] = (d(0, 0) * rhs[1] - d(1, 0) * rhs[0]) / det + disturbance;
}

void Robot2Dof::DoCalcChainState(double /*t*/, const Eigen::Ref<const Eigen::VectorXd>& x,
                                 Eigen::Ref<Eigen::VectorXd> chain) const {
  chain[0] = x[0];
  chain[1] = x[2];
  chain[2] = x[1];
  chain[3] = x[3];
}

bool Robot2Dof::DoCalcInput(double /*t*/, const Eigen::Ref<const Eigen::VectorXd>& x,
                            const Eigen::Ref<const Eigen::VectorXd>& /*chain*/,
                            const Eigen::Ref<const Eigen::VectorXd>& nu,
                            Eigen::Ref<Eigen::VectorXd> u) const {
  // Computed torque: tau = D nu + C q' + G, so that q'' = nu under this model.
  const Trig trig = CalcTrig(x);
  const Eigen::Vector2d tau = Inertia(trig) * Eigen::Vector2d(nu[0], nu[1]) + Bias(x, trig);
  u[0] = tau[0];
  u[1] = tau[1];
  return tau.allFinite();
}

std::vector<ParamSpec> Robot2Dof::ParamSpecs() {
  const double inf = HUGE_VAL;
  std::vector<ParamSpec> specs = {
      {"m1", 0.5, "kg", "point mass at the tip of link 1", "[P] Table 1", 0, inf, true},
      {"m2", 0.8, "kg", "point mass at the tip of link 2", "[P] Table 1", 0, inf, true},
      {"l1", 1.0, "m", "length of link 1", "[P] Table 1", 0, inf, true},
      {"l2", 0.8, "m", "length of link 2", "[P] Table 1", 0, inf, true},
      {"g", 9.81, "m/s^2", "gravitational acceleration", "[P], unit corrected (E5)", 0, inf},
  };
  ParamSpec variant{"model_variant", 0, "1",
                    "corrected (E3, E4) or as_published (the printed C and G, reproduction only)",
                    "[P*]"};
  variant.choices = {"corrected", "as_published"};
  specs.push_back(variant);
  return specs;
}

std::vector<ParamSpec> Robot2Dof::TruthSpecs() {
  const double inf = HUGE_VAL;
  // A model error beyond a factor of 10 is another robot, not an uncertainty (and 1e-300 makes
  // the mass matrix singular in floating point): the scales are admissible in [0.1, 10].
  auto scale = [&](const std::string& name, const std::string& what, double lo, double hi) {
    ParamSpec s{name, 1.0, "1", "true " + what + " / nominal " + what, "[A]", 0.1, 10.0};
    s.nominal_value = 1.0;
    s.uncertainty_lower = lo;
    s.uncertainty_upper = hi;
    return s;
  };
  ParamSpec amplitude{"disturbance_amplitude", 10.0, "rad/s^2",
                      "amplitude of d(t) = A sin(omega t), added to both joint accelerations",
                      "[P] amplitude; channel [A]", 0, inf};
  amplitude.nominal_value = 0.0;
  amplitude.uncertainty_lower = 0.0;
  amplitude.uncertainty_upper = 10.0;
  ParamSpec omega{"disturbance_omega", 3.0, "rad/s", "angular frequency of d(t)", "[P]", 0, inf,
                  true};
  ParamSpec start{"disturbance_start_s", 10.0, "s", "d(t) is on for start <= t <= end", "[P]",
                  0, inf};
  ParamSpec end{"disturbance_end_s", 15.0, "s", "end of the disturbance window", "[P]", 0, inf};
  // The paper's robot study has only the disturbance; a +-20 % link-2 mass error is the
  // tuner's assumption [A] (issue 3), link-1 mass and lengths are exact by default.
  // Held-out evaluation [A] (issue 4): link-2 mass anywhere in its range, a disturbance up to
  // 1.5x the paper's amplitude at 1-5 rad/s instead of 3 rad/s.
  return {scale("m1_scale", "m1", 1.0, 1.0),
          WithHeldOut(scale("m2_scale", "m2", 0.8, 1.2), 0.8, 1.2),
          scale("l1_scale", "l1", 1.0, 1.0),
          scale("l2_scale", "l2", 1.0, 1.0),
          WithHeldOut(amplitude, 0.0, 15.0),
          WithHeldOut(omega, 1.0, 5.0),
          start,
          end};
}

Robot2Dof::Params Robot2Dof::FromValues(const ParamValues& params, const ParamValues& truth) {
  Violations v;
  if (Get(truth, "disturbance_end_s") < Get(truth, "disturbance_start_s")) {
    v.Add("scenario.disturbance_end_s", Get(truth, "disturbance_end_s"),
          "scenario.disturbance_end_s >= scenario.disturbance_start_s = " +
              FormatNumber(Get(truth, "disturbance_start_s")));
  }
  v.ThrowIfAny();
  Params p;
  p.m1 = Get(params, "m1") * Get(truth, "m1_scale");
  p.m2 = Get(params, "m2") * Get(truth, "m2_scale");
  p.l1 = Get(params, "l1") * Get(truth, "l1_scale");
  p.l2 = Get(params, "l2") * Get(truth, "l2_scale");
  p.g = Get(params, "g");
  p.model_variant = Get(params, "model_variant") == 0 ? ModelVariant::kCorrected
                                                      : ModelVariant::kAsPublished;
  p.disturbance_amplitude = Get(truth, "disturbance_amplitude");
  p.disturbance_omega = Get(truth, "disturbance_omega");
  p.disturbance_start_s = Get(truth, "disturbance_start_s");
  p.disturbance_end_s = Get(truth, "disturbance_end_s");
  return p;
}

}  // namespace smctune
