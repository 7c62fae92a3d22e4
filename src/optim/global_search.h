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
  // Wall-clock budget, > 0. A day by default: the evaluation budget decides, not the machine's
  // speed (a time limit makes results depend on the load).
  double max_time_s = 86400;
  // Stop when the step is below this fraction of the parameters; 0 (default): never, the
  // evaluation budget is spent (CRS2 and ESCH would otherwise stop at different points on
  // different seeds).
  double xtol_rel = 0;
  unsigned seed = 1;           // nlopt::srand before the run (the RNG is process-global)
  long population = 0;         // 0: NLopt's default population for CRS2/ISRES/ESCH
  // GlobalSearchResult::candidates: the best `candidates` (>= 1) evaluated points that are
  // pairwise at least `candidate_separation` apart (max-norm of the difference divided by the
  // box's widths, in (0, 1]): starts for local refinement in different basins.
  int candidates = 1;
  double candidate_separation = 0.1;
  // NLopt's first step per parameter (nlopt::opt::set_initial_step); empty: NLopt's default
  // (a fraction of the box). Set by RunDerivativeFreeLocal, not a config key.
  std::vector<double> initial_step;
};

Violations FindViolations(const GlobalSearchOptions& options, const std::string& section);
// The algorithms smctune accepts: NLopt's global derivative-free ones that need no local
// optimiser (valid choices in messages).
std::vector<std::string> GlobalAlgorithmNames();

struct SearchTrace {
  std::vector<double> best_cost;  // best cost after each evaluation
};

struct SearchCandidate {
  Eigen::VectorXd x;
  double cost = 0;
};

struct GlobalSearchResult {
  Eigen::VectorXd x;       // best point found
  double cost = 0;         // Cost(x)
  // The best distinct points evaluated (GlobalSearchOptions::candidates), best first; the first
  // is (x, cost). Empty if nothing was evaluated.
  std::vector<SearchCandidate> candidates;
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
// `initial_step` (empty: NLopt's default) is the first step per parameter.
GlobalSearchResult RunDerivativeFreeLocal(LeastSquaresObjective& objective,
                                          const Eigen::VectorXd& start,
                                          const std::string& algorithm, long max_evaluations,
                                          const Eigen::VectorXd& initial_step = {});

std::string NloptVersion();

}  // namespace smctune
