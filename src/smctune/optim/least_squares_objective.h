#pragma once
// What the optimisers see of a tuning problem: a bounded least-squares objective. No ODE here;
// tests/optim runs both stages on Rosenbrock and a bounded quadratic.
//
// One cost convention for both stages: cost = 0.5 * ||r||^2 with r = Residuals(x). The global
// stage minimises Cost(x), which for a robust aggregate (worst case, CVaR) weights the residual
// blocks of the current point; the local stage first freezes those weights at its start point
// (FreezeWeights), so that it refines a fixed sum of squares, and its result is accepted only if
// Cost(x) improves.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace smctune {

class LeastSquaresObjective {
 public:
  virtual ~LeastSquaresObjective() = default;
  virtual int num_parameters() const = 0;
  virtual int num_residuals() const = 0;
  virtual Eigen::VectorXd lower_bounds() const = 0;  // finite
  virtual Eigen::VectorXd upper_bounds() const = 0;  // finite, > lower

  // The objective of record: finite for every x in the bounds (a failed evaluation returns a
  // finite penalty), never NaN.
  virtual double Cost(const Eigen::VectorXd& x) = 0;

  // Residuals of the (frozen) weighted sum of squares; false if the evaluation failed.
  virtual bool Residuals(const Eigen::VectorXd& x, Eigen::VectorXd* r) = 0;

  // A hint that Residuals is about to be asked for at the points `xs` (the columns of a
  // finite-difference Jacobian): an objective may evaluate them all at once, in parallel, and
  // answer those calls from the results. Each call of Residuals still returns, counts and tracks
  // exactly what it would without the hint, in the order of the calls; the hint only moves the
  // work. It holds until the next call (an empty `xs` drops what was not asked for). The default
  // ignores it.
  virtual void PrefetchResiduals(const std::vector<Eigen::VectorXd>& /*xs*/) {}

  // Fixes the aggregate's weights at x for a local refinement and returns Cost(x) (one
  // evaluation for both); the default is a plain sum of squares with nothing to freeze.
  virtual double FreezeWeights(const Eigen::VectorXd& x) { return Cost(x); }

  // The point of lowest Cost() among those evaluated since the last FreezeWeights (Residuals
  // included: they evaluate the cost of record too), or false if the objective does not track it.
  // The local stage keeps that point where it is lower than Ceres' end point: for a robust
  // aggregate, the frozen-weight surrogate can descend past a point of lower true cost.
  virtual bool LowestSinceFreeze(Eigen::VectorXd* /*x*/, double* /*cost*/) const { return false; }

  // Polled by the optimisers between evaluations: true ends the search cleanly (Ctrl-C).
  virtual bool StopRequested() const { return false; }

  // The cost in constrained form, for RunConstrainedLocal: Cost(x) is (up to its penalty) half
  // the largest of `terms` (a minimax), and `constraints` are signed, <= 0 where met, in units
  // of each constraint's own scale. Sets *cost to Cost(x) (one evaluation for all three).
  // Returns false if any run fails, or, leaving *cost alone, if the objective has no such form
  // (the default).
  virtual bool ConstrainedForm(const Eigen::VectorXd& /*x*/, std::vector<double>* /*terms*/,
                               std::vector<double>* /*constraints*/, double* /*cost*/) {
    return false;
  }
};

}  // namespace smctune
