#pragma once
// Known-optimum least-squares problems for the optimiser tests (no ODE).

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "smctune/optim/least_squares_objective.h"

namespace smctune::test {

// Rosenbrock: r = [10 (x2 - x1^2), 1 - x1], minimum 0 at (1, 1); box [-2, 2]^2.
class Rosenbrock : public LeastSquaresObjective {
 public:
  int num_parameters() const override { return 2; }
  int num_residuals() const override { return 2; }
  Eigen::VectorXd lower_bounds() const override { return Eigen::Vector2d(-2, -2); }
  Eigen::VectorXd upper_bounds() const override { return Eigen::Vector2d(2, 2); }
  bool Residuals(const Eigen::VectorXd& x, Eigen::VectorXd* r) override {
    ++evaluations;
    r->resize(2);
    (*r)[0] = 10 * (x[1] - x[0] * x[0]);
    (*r)[1] = 1 - x[0];
    return true;
  }
  double Cost(const Eigen::VectorXd& x) override {
    Eigen::VectorXd r;
    Residuals(x, &r);
    if (throw_after > 0 && evaluations > throw_after) throw std::runtime_error("model exploded");
    return 0.5 * r.squaredNorm();
  }
  bool StopRequested() const override { return stop_after > 0 && evaluations >= stop_after; }
  long evaluations = 0;
  long throw_after = 0;
  long stop_after = 0;
};

// Rosenbrock whose evaluation fails (a simulation that diverged) for x1 > fail_above; its Cost
// there is a finite penalty that grows into the failed region, as RobustObjective's does.
class FailingRosenbrock : public Rosenbrock {
 public:
  bool Residuals(const Eigen::VectorXd& x, Eigen::VectorXd* r) override {
    if (x[0] > fail_above) {
      ++evaluations;
      ++failures;
      return false;
    }
    return Rosenbrock::Residuals(x, r);
  }
  double Cost(const Eigen::VectorXd& x) override {
    if (x[0] > fail_above) {
      ++evaluations;
      ++failures;
      return 1e3 * (1 + x[0] - fail_above);
    }
    return Rosenbrock::Cost(x);
  }
  double fail_above = 1.0005;
  long failures = 0;
};

// r = x - c on the box [0, 1]^3 with c = (0.3, 1.7, -0.4): the minimum is on the bounds,
// x* = (0.3, 1, 0), cost 0.5 (0.7^2 + 0.4^2).
class BoundedQuadratic : public LeastSquaresObjective {
 public:
  int num_parameters() const override { return 3; }
  int num_residuals() const override { return 3; }
  Eigen::VectorXd lower_bounds() const override { return Eigen::Vector3d::Zero(); }
  Eigen::VectorXd upper_bounds() const override { return Eigen::Vector3d::Ones(); }
  bool Residuals(const Eigen::VectorXd& x, Eigen::VectorXd* r) override {
    for (int i = 0; i < 3; ++i) {
      if (x[i] < 0 || x[i] > 1) outside = true;  // must never be evaluated outside the box
    }
    *r = x - Eigen::Vector3d(0.3, 1.7, -0.4);
    return true;
  }
  double Cost(const Eigen::VectorXd& x) override {
    Eigen::VectorXd r;
    Residuals(x, &r);
    return 0.5 * r.squaredNorm();
  }
  bool outside = false;
};

// A penalised minimax: cost = 0.5 max(f1, f2) + 0.5 (w max(0, c))^2 with f1 = (x0 - 1)^2 + x1^2,
// f2 = (x0 + 1)^2 + x1^2 and the limit c = (0.5 - x1) / 0.5 <= 0, w = 100, on [-2, 2]^2. The
// constrained minimum is x* = (0, 0.5), max(f1, f2) = 1.25, where the two terms tie and the
// limit is active; its constrained form is terms (f1, f2) and constraints (c).
class PenalisedMinimax : public LeastSquaresObjective {
 public:
  int num_parameters() const override { return 2; }
  int num_residuals() const override { return 2; }
  Eigen::VectorXd lower_bounds() const override { return Eigen::Vector2d(-2, -2); }
  Eigen::VectorXd upper_bounds() const override { return Eigen::Vector2d(2, 2); }
  static double F1(const Eigen::VectorXd& x) { return (x[0] - 1) * (x[0] - 1) + x[1] * x[1]; }
  static double F2(const Eigen::VectorXd& x) { return (x[0] + 1) * (x[0] + 1) + x[1] * x[1]; }
  static double C(const Eigen::VectorXd& x) { return (0.5 - x[1]) / 0.5; }
  bool Residuals(const Eigen::VectorXd& x, Eigen::VectorXd* r) override {
    ++evaluations;
    r->resize(2);
    (*r)[0] = std::sqrt(std::max(F1(x), F2(x)));
    (*r)[1] = 100 * std::max(0.0, C(x));
    return true;
  }
  double Cost(const Eigen::VectorXd& x) override {
    Eigen::VectorXd r;
    Residuals(x, &r);
    return 0.5 * r.squaredNorm();
  }
  bool ConstrainedForm(const Eigen::VectorXd& x, std::vector<double>* terms,
                       std::vector<double>* constraints, double* cost) override {
    simulated.emplace_back(x.data(), x.data() + x.size());
    if (throw_at > 0 && static_cast<long>(simulated.size()) == throw_at) {
      throw std::runtime_error("planted failure in the objective");
    }
    if (x[0] > fail_above) {  // a failed run: the penalty as its cost, no terms
      ++evaluations;
      *cost = 1e4;
      terms->clear();
      constraints->clear();
      return false;
    }
    *cost = Cost(x);
    *terms = {F1(x), F2(x)};
    *constraints = {C(x)};
    return true;
  }
  bool StopRequested() const override { return stop_after > 0 && evaluations >= stop_after; }
  long evaluations = 0;
  long stop_after = 0;
  double fail_above = std::numeric_limits<double>::infinity();  // runs fail where x0 > this
  long throw_at = 0;  // > 0: the throw_at-th ConstrainedForm call throws
  std::vector<std::vector<double>> simulated;  // every x ConstrainedForm was asked for
};

}  // namespace smctune::test
