#pragma once
// Global stage: NLopt's derivative-free global algorithms on LeastSquaresObjective::Cost.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "smctune/core/violations.h"
#include "smctune/optim/least_squares_objective.h"

namespace smctune {

struct GlobalSearchOptions {
  // NLopt algorithm in NLopt's own spelling. GN_CRS2_LM (controlled random search with local
  // mutation) is derivative-free, global, handles bounds, and is reproducible under
  // nlopt::srand(seed).
  std::string algorithm = "GN_CRS2_LM";
  long max_evaluations = 400;  // >= 1
  double max_time_s = 600;     // wall-clock budget, > 0
  double xtol_rel = 1e-4;      // stop when the step is below this fraction of the parameters
  unsigned seed = 1;           // nlopt::srand before the run (the RNG is process-global)
  long population = 0;         // 0: NLopt's default population for CRS2/ISRES/ESCH
};

Violations FindViolations(const GlobalSearchOptions& options, const std::string& section);
// The algorithms smctune accepts: NLopt's global derivative-free ones that need no local
// optimiser (valid choices in messages).
std::vector<std::string> GlobalAlgorithmNames();

struct SearchTrace {
  std::vector<double> best_cost;  // best cost after each evaluation
};

struct GlobalSearchResult {
  Eigen::VectorXd x;       // best point found
  double cost = 0;         // Cost(x)
  long evaluations = 0;
  std::string status;      // NLopt's result name, or "interrupted"
  bool interrupted = false;
  SearchTrace trace;
};

// Throws std::runtime_error with the objective's own message if Cost throws.
GlobalSearchResult RunGlobalSearch(LeastSquaresObjective& objective, const Eigen::VectorXd& start,
                                   const GlobalSearchOptions& options);

// A derivative-free local search from `start` (NLopt's LN_SBPLX, LN_BOBYQA, LN_COBYLA or
// LN_NELDERMEAD) on Cost within the bounds: the local stage's fallback where Ceres cannot
// evaluate residuals and a difference Jacobian around the start point. Deterministic (no RNG).
std::vector<std::string> LocalAlgorithmNames();
GlobalSearchResult RunDerivativeFreeLocal(LeastSquaresObjective& objective,
                                          const Eigen::VectorXd& start,
                                          const std::string& algorithm, long max_evaluations);

std::string NloptVersion();

}  // namespace smctune
