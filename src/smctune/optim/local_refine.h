#pragma once
// Local stage: Ceres' trust-region least squares on LeastSquaresObjective::Residuals, with
// central differences whose steps are clamped to the bounds (one-sided at a bound or next to a
// failed simulation, shrunk where both neighbours fail).

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "smctune/core/violations.h"
#include "smctune/optim/least_squares_objective.h"

namespace smctune {

struct LocalRefineOptions {
  int max_iterations = 15;          // Ceres iterations, >= 1
  double function_tolerance = 1e-6;  // Ceres' relative cost decrease to stop
  // Finite-difference step relative to max(|x_i|, 1). Must exceed the noise of the objective:
  // with the simulation tightened to rel_tol 1e-8 (stage default) 1e-3 keeps it well above.
  double relative_step = 1e-3;
};

Violations FindViolations(const LocalRefineOptions& options, const std::string& section);

struct LocalRefineResult {
  Eigen::VectorXd x;
  double start_cost = 0;   // Cost() at the start point (true robust objective)
  double final_cost = 0;   // Cost() at x
  bool accepted = false;   // Cost improved, so x is the refined point; else x = start
  int iterations = 0;
  long evaluations = 0;    // residual evaluations, Jacobian columns included
  std::string message;     // Ceres' termination message
  // Ceres could not evaluate the residuals or the Jacobian at the start point (failed
  // simulations); the caller may fall back to RunDerivativeFreeLocal from the same start.
  bool evaluation_failed = false;
  std::string fallback;    // the fallback's algorithm, "" if none ran
  // Per successful Ceres iteration (and the start): (residual evaluations so far, Ceres' cost). The cost is the frozen-
  // weight sum of squares the local stage minimises (equal to Cost() at the start point).
  std::vector<std::pair<long, double>> trace;
};

LocalRefineResult RunLocalRefine(LeastSquaresObjective& objective, const Eigen::VectorXd& start,
                                 const LocalRefineOptions& options);

// The most objective evaluations RunLocalRefine makes on n parameters: the start (1), the
// Jacobian there (2n + 1), per iteration a Jacobian (2n + 1) and a line search of at most 9
// trial points, and the final cost (1). Only steps shrunk beside failed simulations (up to 3
// per Jacobian column) come on top.
long LocalRefineEvaluationBound(int n, const LocalRefineOptions& options);

// Ceres' own log (glog, to stderr): silent by default, everything with verbose = true. Set it
// before tuning, not while a local stage runs (glog's flags are plain globals).
void SetOptimiserLogging(bool verbose);

std::string CeresVersion();

}  // namespace smctune
