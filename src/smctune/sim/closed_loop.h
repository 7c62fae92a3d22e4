#pragma once
// The one closed-loop composition: true plant + controller (acting through the nominal plant's
// inverse, or on the input directly when it commands_input()) + reference. Independent of any integrator, so the tests' fixed-step RK4 oracle and
// the CVODE simulator integrate exactly the same right-hand side.
//
// Full state y = [x (plant states), z (controller states, channel-major)].
// The model objects are shared and immutable; a ClosedLoop holds references to them plus a
// preallocated workspace, so it is cheap to create one per simulation and it never allocates
// while evaluating (one ClosedLoop per thread, like Pinocchio's Data).

#include <Eigen/Core>

#include "smctune/model/controller.h"
#include "smctune/model/plant.h"
#include "smctune/model/reference.h"

namespace smctune {

enum class ControlStatus {
  kOk,
  kSingularLaw,    // the law returned a non-finite nu (e.g. Eq. 14 unguarded at e^(n-1) = 0)
  kSingularInput,  // the nominal inverse u = b^-1 (nu - f) does not exist or is not finite
};

// The control direction of each channel at the physical state x0 (at t = 0): +1 where raising
// the desired y_i^(n) raises the nominal inverse's u_i (the input gain is positive), -1 where it
// lowers it; +1 where the inverse does not exist at x0. What an engineer sets as a PID's direct or
// reverse action, from the controller's model.
Eigen::VectorXd InputDirections(const Plant& nominal, const Eigen::VectorXd& x0);

class ClosedLoop {
 public:
  // All references must outlive the ClosedLoop. Sizes are checked (internal invariants).
  // `input_directions`: each channel's control direction (+1 or -1) for a law that commands the
  // input (LawPoint::input_direction, see InputDirections); empty: +1 on every channel.
  ClosedLoop(const Plant& truth, const Plant& nominal, const Controller& controller,
             const Gains& gains, const Reference& reference,
             Eigen::VectorXd input_directions = Eigen::VectorXd());

  int num_states() const { return nx_ + nz_; }
  int num_plant_states() const { return nx_; }
  int num_channels() const { return channels_; }
  int order() const { return order_; }
  const Plant& truth() const { return truth_; }

  // [x0; 0].
  Eigen::VectorXd InitialState(const Eigen::VectorXd& x0) const;

  // Evaluates the law at (t, y): fills the diagnostics below and, in `u`, the saturated input.
  ControlStatus CalcControl(double t, const double* y, double* u);

  // Evaluates the reference, the measured chain and the errors (errors(), reference()) only.
  // Called again at the same (t, y), bit for bit, it keeps what it has (and so do the two below
  // for the law and z'): the right-hand side is a pure function of (t, y), and under a hold the
  // output row at a sample and the integrator's first right-hand side after it are evaluated at
  // the sample's (t, y).
  void EvaluateErrors(double t, const double* y);

  // Evaluates reference, measured chain and the law of every channel (the diagnostics below and
  // z'), without the nominal inverse: what a held input leaves to compute.
  ControlStatus EvaluateLaw(double t, const double* y);

  // Evaluates reference, measured chain and errors, and z' of every channel (not nu, not the
  // sliding variable): the law's part of a right-hand side under a held input.
  void EvaluateInternalDerivatives(double t, const double* y);

  // y' = [F(x, u, t); z'] with u computed from the law (u_held == nullptr: continuous control)
  // or held (zero-order hold). Returns the law's status (continuous control only: a held input
  // makes the RHS independent of nu, and the call leaves nu() and sliding() as they were).
  ControlStatus CalcDerivatives(double t, const double* y, const double* u_held, double* ydot);

  // Diagnostics of the last call that evaluated them (see above).
  const Eigen::VectorXd& errors() const { return errors_; }        // channels*n, e^(k)
  const Eigen::VectorXd& sliding() const { return sliding_; }      // channels
  const Eigen::VectorXd& reference() const { return reference_; }  // channels*(n+1)
  const Eigen::VectorXd& nu() const { return nu_; }                // channels
  // The command of the last CalcControl before saturation (u_cmd; the applied u is clamped).
  const Eigen::VectorXd& command() const { return command_; }      // inputs

 private:
  // Channel `channel`'s law inputs at the evaluated (t, y).
  LawPoint Point(int channel, const double* y) const;

  const Plant& truth_;
  const Plant& nominal_;
  const Controller& controller_;
  const Gains gains_;
  const Reference& reference_model_;
  int nx_, channels_, order_, nz_per_channel_, nz_;
  Eigen::VectorXd input_directions_;
  Eigen::VectorXd chain_, errors_, sliding_, reference_, nu_, u_, command_, zdot_;
  // The (t, y) that chain_, errors_ and reference_ belong to (if evaluated_), and whether the
  // law (nu_, sliding_, law_status_) and zdot_ do too.
  bool evaluated_ = false;
  double evaluated_t_ = 0;
  Eigen::VectorXd evaluated_y_;
  bool law_evaluated_ = false;
  ControlStatus law_status_ = ControlStatus::kOk;
  bool zdot_evaluated_ = false;
};

}  // namespace smctune
