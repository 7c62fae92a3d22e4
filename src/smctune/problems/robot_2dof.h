#pragma once
// 2-DoF planar rigid manipulator (docs/models.md, robot; paper Eqs. 16-18, Tables 1-2).
//
//   D(q) q'' + C(q, q') q' + G(q) = tau + D(q) d(t)       (d in the acceleration channel [A])
//   D11 = (m1+m2) L1^2 + m2 L2^2 + 2 m2 L1 L2 cos q2,  D12 = D21 = m2 L2^2 + m2 L1 L2 cos q2,
//   D22 = m2 L2^2,   det D = m2 L1^2 L2^2 (m1 + m2 sin^2 q2) > 0
//   corrected (E3, E4):   (C q')1 = -h (2 q1' q2' + q2'^2),  (C q')2 = h q1'^2,   h = m2 L1 L2 sin
// q2
//                         G1 = [(m1+m2) L1 cos q1 + m2 L2 cos(q1+q2)] g,  G2 = m2 L2 cos(q1+q2) g
//   as published:         (C q')1 = -h q1'^2 - 2 h q1' q2',  (C q')2 = h q2'^2,
//                         G1 = [(m1+m2) L1 cos q2 + m2 L2 cos(q1+q2)] g
// State x = [q1 (rad), q2 (rad), q1' (rad/s), q2' (rad/s)]; input tau = [tau1, tau2] (N*m).
// Chain form (n = 2, per joint): y_i = q_i, f = -D^-1 (C q' + G), b = D^-1.
// Disturbance: d_i(t) = amplitude sin(omega t) on start <= t <= end, both joints [P, channel A].

#include <string_view>

#include "smctune/core/param_spec.h"
#include "smctune/model/plant.h"

namespace smctune {

class Robot2Dof final : public Plant {
 public:
  enum class ModelVariant { kCorrected, kAsPublished };

  struct Params {
    double m1 = 0.5;  // kg, point mass at the tip of link 1 [P Table 1]
    double m2 = 0.8;  // kg, point mass at the tip of link 2 [P Table 1]
    double l1 = 1.0;  // m, length of link 1 [P Table 1]
    double l2 = 0.8;  // m, length of link 2 [P Table 1]
    double g = 9.81;  // m/s^2, gravity [P, unit corrected E5]
    ModelVariant model_variant = ModelVariant::kCorrected;  // E3/E4 corrected or as printed
    // Disturbance added to both joint accelerations (zero in the controller's model).
    double disturbance_amplitude = 0;  // rad/s^2 [P: 10 in the paper's scenario]
    double disturbance_omega = 3;      // rad/s [P]
    double disturbance_start_s = 10;   // s [P]
    double disturbance_end_s = 15;     // s [P]
  };

  explicit Robot2Dof(const Params& params);
  std::string_view name() const override { return "robot_2dof"; }
  std::vector<double> DiscontinuityTimes() const override;
  const Params& params() const { return params_; }

  // Inertia matrix, and the Coriolis/centripetal plus gravity vector h = C q' + G.
  void CalcInertia(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Matrix2d* d) const;
  Eigen::Vector2d CalcBias(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  double Disturbance(double t) const;

  // Specs of the config keys (plant.* and the truth part of scenario.*).
  static std::vector<ParamSpec> ParamSpecs();
  static std::vector<ParamSpec> TruthSpecs();
  static Params FromValues(const ParamValues& params, const ParamValues& truth);

 private:
  struct Trig {
    double c1, c2, s2, c12;  // cos q1, cos q2, sin q2, cos(q1 + q2)
  };
  static Trig CalcTrig(const Eigen::Ref<const Eigen::VectorXd>& x);
  Eigen::Matrix2d Inertia(const Trig& trig) const;
  Eigen::Vector2d Bias(const Eigen::Ref<const Eigen::VectorXd>& x, const Trig& trig) const;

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
