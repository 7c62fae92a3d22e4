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
  unsigned seed = 1;           // nlopt::srand before the run (NLopt's RNG is per thread)
  // Independent runs of `algorithm` that share max_evaluations less the exploration's (the
  // first ones take the remainder), each from `start` (with an exploration: from its best
  // point), with seeds RestartSeed(seed, r): the first is `seed` itself,
  // so restarts = 1 is one run. Their evaluated points are pooled for the best point and the
  // candidates. A converged run ends in one basin; several shorter ones sample several (on the
  // robot's INTSMC, seeds end in basins 1.2 % apart: README, Seed robustness).
  int restarts = 1;
  // An exploration before the search (none if empty): `explore_algorithm` spends
  // ExploreEvaluations() of max_evaluations, its first evaluation at `start`, and the search's
  // runs then begin at the best point it found. GN_DIRECT_L, which divides the box
  // deterministically from its centre, samples every region before any run converges, so the
  // basin the search refines does not depend on the seed (on the robot's INTSMC, CRS2 from the
  // published gains stays in their basin on 4 of 5 seeds, 1.2 % above another: README, Seed
  // robustness). Its points are pooled with the runs' for the candidates.
  std::string explore_algorithm;
  double explore_fraction = 0.2;  // of max_evaluations, in (0, 1)
  // round(explore_fraction x max_evaluations), at least 1 and leaving every restart one
  // evaluation; 0 without an exploration, or where the budget leaves none for it.
  long ExploreEvaluations() const;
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

// One run of a search: its exploration or one of its restarts (GlobalSearchOptions).
struct SearchRun {
  std::string algorithm;
  unsigned seed = 0;
  long evaluations = 0;
  double cost = 0;         // the run's best
  std::string status;
};

struct GlobalSearchResult {
  Eigen::VectorXd x;       // best point found
  double cost = 0;         // Cost(x)
  // The best distinct points evaluated (GlobalSearchOptions::candidates), best first; the first
  // is (x, cost). Empty if nothing was evaluated.
  std::vector<SearchCandidate> candidates;
  long evaluations = 0;
  std::string status;      // NLopt's result name (of the last run), or "interrupted"
  bool interrupted = false;
  SearchTrace trace;       // over all runs, in order
  std::vector<SearchRun> runs;  // the exploration, then one per restart that began, in order
};

// The seed of restart r (>= 0) of a search seeded `seed`: `seed` for r = 0, else a hash of both,
// so that the restarts of seeds 1 and 2 do not share runs (a seed study stays independent).
unsigned RestartSeed(unsigned seed, int r);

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

// NLopt's LN_COBYLA on the objective's constrained form (LeastSquaresObjective::ConstrainedForm):
// over (x, t), minimise t subject to every term <= t and every constraint <= 0, from (start,
// the largest term at start), within the bounds, `initial_step` the first step in x (t's is 5 %
// of its start). A penalised minimax bends at every switch of the worst term and every limit it
// presses against; this form sees both as constraints, so it can slide along a limit and a tie
// of terms at once. The result is the evaluated point of lowest Cost(), as for the other runs;
// evaluations count every x simulated (one ConstrainedForm call each; a point that differs from
// an earlier one only in t reuses it). Status "no_constrained_form"
// (no evaluation, cost inf) if the objective has none, "start_failed" if a run at the start
// fails.
GlobalSearchResult RunConstrainedLocal(LeastSquaresObjective& objective,
                                       const Eigen::VectorXd& start, long max_evaluations,
                                       const Eigen::VectorXd& initial_step);

std::string NloptVersion();

}  // namespace smctune
