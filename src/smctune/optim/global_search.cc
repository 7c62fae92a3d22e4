// NLopt driver (the only unit that includes NLopt).

#include "smctune/optim/global_search.h"

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <map>
#include <stdexcept>

#include "smctune/core/config_error.h"
#include "smctune/core/param_spec.h"

namespace smctune {
namespace {

const std::map<std::string, nlopt::algorithm>& Algorithms() {
  static const std::map<std::string, nlopt::algorithm> table = {
      {"GN_CRS2_LM", nlopt::GN_CRS2_LM},   {"GN_DIRECT", nlopt::GN_DIRECT},
      {"GN_DIRECT_L", nlopt::GN_DIRECT_L}, {"GN_DIRECT_L_RAND", nlopt::GN_DIRECT_L_RAND},
      {"GN_ESCH", nlopt::GN_ESCH},         {"GN_ISRES", nlopt::GN_ISRES},
  };
  return table;
}

// What every NLopt run's callback keeps: the exact budget, the stop request, its best point, and
// how it ended the run (it throws nlopt::forced_stop, which NLopt passes on).
struct RunState {
  long evaluations = 0;
  long max_evaluations = 0;
  double best = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_x;
  SearchTrace* trace = nullptr;
  std::exception_ptr error;   // the callback's own exception (NLopt replaces its message)
  bool interrupted = false;   // StopRequested
  bool budget_spent = false;  // the exact evaluation budget

  // Before an evaluation. NLopt checks maxeval only between some steps (CRS2 evaluates a
  // trial's points, ISRES and ESCH a whole population, before looking): the budget is enforced
  // here, exactly.
  void CheckStop(const LeastSquaresObjective& objective) {
    if (objective.StopRequested()) {
      interrupted = true;
      throw nlopt::forced_stop();
    }
    if (evaluations >= max_evaluations) {
      budget_spent = true;
      throw nlopt::forced_stop();
    }
  }
  // After an evaluation of Cost() at x.
  void Record(const Eigen::VectorXd& x, double cost) {
    ++evaluations;
    if (cost < best) {
      best = cost;
      best_x = x;
    }
    trace->best_cost.push_back(best);
  }
};

struct CallbackData : RunState {
  LeastSquaresObjective* objective = nullptr;
  std::vector<SearchCandidate> evaluated;  // every point, for the candidates
};

// NLopt replaces an exception's message by "nlopt failure": keep our own and rethrow it later.
double Trampoline(unsigned n, const double* x, double* gradient, void* data_ptr) {
  auto* data = static_cast<CallbackData*>(data_ptr);
  (void)gradient;  // derivative-free algorithms only
  data->CheckStop(*data->objective);
  try {
    const Eigen::VectorXd point = Eigen::Map<const Eigen::VectorXd>(x, n);
    const double cost = data->objective->Cost(point);
    data->Record(point, cost);
    data->evaluated.push_back({point, cost});
    return std::isfinite(cost) ? cost : std::numeric_limits<double>::max();
  } catch (...) {
    data->error = std::current_exception();
    throw nlopt::forced_stop();
  }
}

// NLopt's derivative-free local algorithms: the local stage's fallback where Ceres cannot
// evaluate residuals (failed simulations around the start point).
const std::map<std::string, nlopt::algorithm>& LocalAlgorithms() {
  static const std::map<std::string, nlopt::algorithm> table = {
      {"LN_SBPLX", nlopt::LN_SBPLX}, {"LN_BOBYQA", nlopt::LN_BOBYQA},
      {"LN_COBYLA", nlopt::LN_COBYLA}, {"LN_NELDERMEAD", nlopt::LN_NELDERMEAD}};
  return table;
}

std::string ResultName(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "stopval_reached";
    case nlopt::FTOL_REACHED: return "ftol_reached";
    case nlopt::XTOL_REACHED: return "xtol_reached";
    case nlopt::MAXEVAL_REACHED: return "maxeval_reached";
    case nlopt::MAXTIME_REACHED: return "maxtime_reached";
    default: return "nlopt_result_" + std::to_string(static_cast<int>(r));
  }
}

// opt.optimize from *x: NLopt's result name, or "interrupted" / "maxeval_reached" /
// "forced_stop" where a callback stopped it; the callback's own exception is rethrown.
std::string Optimize(nlopt::opt& opt, std::vector<double>* x, const RunState& flags) {
  std::string status;
  double f = 0;
  try {
    status = ResultName(opt.optimize(*x, f));
  } catch (const nlopt::forced_stop&) {
    status = flags.interrupted ? "interrupted" : flags.budget_spent ? "maxeval_reached" : "forced_stop";
  } catch (const nlopt::roundoff_limited&) {
    status = "roundoff_limited";
  } catch (const std::exception& e) {
    if (!flags.error) throw std::runtime_error(std::string("NLopt failed: ") + e.what());
  }
  if (flags.error) std::rethrow_exception(flags.error);
  // NLopt may still end with its own status after a forced stop (CRS2 counts the calls that
  // threw towards maxeval, and returns MAXEVAL_REACHED): an interruption is one whatever it says.
  return flags.interrupted ? "interrupted" : status;
}

// The best points of `evaluated` that are pairwise `separation` apart in box-normalised
// max-norm, best first (ties: the earlier evaluation), at most `count`.
std::vector<SearchCandidate> DistinctBest(std::vector<SearchCandidate> evaluated, int count,
                                          double separation, const Eigen::VectorXd& width) {
  std::stable_sort(evaluated.begin(), evaluated.end(),
                   [](const SearchCandidate& a, const SearchCandidate& b) { return a.cost < b.cost; });
  std::vector<SearchCandidate> chosen;
  for (auto& c : evaluated) {
    if (static_cast<int>(chosen.size()) >= count) break;
    const bool distinct = std::all_of(chosen.begin(), chosen.end(), [&](const SearchCandidate& o) {
      return ((c.x - o.x).array().abs() / width.array()).maxCoeff() >= separation;
    });
    if (distinct) chosen.push_back(std::move(c));
  }
  return chosen;
}

}  // namespace

std::vector<std::string> GlobalAlgorithmNames() {
  std::vector<std::string> names;
  for (const auto& [name, algorithm] : Algorithms()) names.push_back(name);
  return names;
}

std::vector<std::string> LocalAlgorithmNames() {
  std::vector<std::string> names;
  for (const auto& [name, algorithm] : LocalAlgorithms()) names.push_back(name);
  return names;
}

Violations FindViolations(const GlobalSearchOptions& o, const std::string& section) {
  Violations v;
  if (Algorithms().count(o.algorithm) == 0) {
    v.Add(section + ".algorithm", o.algorithm,
          "valid choices are: " + JoinNames(GlobalAlgorithmNames()));
  }
  if (o.max_evaluations < 1) {
    v.Add(section + ".max_evaluations", static_cast<double>(o.max_evaluations),
          section + ".max_evaluations >= 1");
  }
  v.RequirePositive(section + ".max_time_s", o.max_time_s);
  v.RequireNonNegative(section + ".xtol_rel", o.xtol_rel);
  if (o.population < 0) {
    v.Add(section + ".population", static_cast<double>(o.population), section + ".population >= 0");
  }
  if (o.candidates < 1) {
    v.Add(section + ".candidates", static_cast<double>(o.candidates), section + ".candidates >= 1");
  }
  v.RequireInRange(section + ".candidate_separation", o.candidate_separation, 0.0, 1.0, true, false);
  const bool explore = !o.explore_algorithm.empty();
  if (explore && Algorithms().count(o.explore_algorithm) == 0) {
    v.Add(section + ".explore", o.explore_algorithm,
          "valid choices are: none, " + JoinNames(GlobalAlgorithmNames()));
  }
  v.RequireInRange(section + ".explore_fraction", o.explore_fraction, 0.0, 1.0, true, true);
  if (o.restarts < 1) {
    v.Add(section + ".restarts", static_cast<double>(o.restarts), section + ".restarts >= 1");
  } else if (o.max_evaluations >= 1 && o.max_evaluations < o.restarts) {
    v.Add(section + ".restarts", static_cast<double>(o.restarts),
          section + ".restarts <= " + section + ".max_evaluations (" +
              std::to_string(o.max_evaluations) + "): every run needs an evaluation");
  }
  return v;
}

namespace {

// One NLopt run; its evaluated points are appended to *evaluated unless it is null (candidates
// are left empty). With `evaluate_start`, `start` is evaluated first (an algorithm such as
// DIRECT never evaluates its start point).
GlobalSearchResult Run(LeastSquaresObjective& objective, const Eigen::VectorXd& start,
                       nlopt::algorithm algorithm, const GlobalSearchOptions& options,
                       std::vector<SearchCandidate>* evaluated, bool evaluate_start = false) {
  const int n = objective.num_parameters();
  const Eigen::VectorXd lower = objective.lower_bounds(), upper = objective.upper_bounds();
  SMCTUNE_CHECK(start.size() == n && (lower.array() < upper.array()).all());

  GlobalSearchResult result;
  CallbackData data;
  data.objective = &objective;
  data.max_evaluations = options.max_evaluations;
  data.trace = &result.trace;

  nlopt::opt opt(algorithm, static_cast<unsigned>(n));
  opt.set_lower_bounds(std::vector<double>(lower.data(), lower.data() + n));
  opt.set_upper_bounds(std::vector<double>(upper.data(), upper.data() + n));
  opt.set_min_objective(Trampoline, &data);
  opt.set_maxeval(static_cast<int>(options.max_evaluations));
  opt.set_maxtime(options.max_time_s);
  opt.set_xtol_rel(options.xtol_rel);
  if (options.population > 0) opt.set_population(static_cast<unsigned>(options.population));
  if (!options.initial_step.empty()) opt.set_initial_step(options.initial_step);
  std::vector<double> x(start.data(), start.data() + n);
  for (int i = 0; i < n; ++i) x[i] = std::clamp(x[i], lower[i], upper[i]);
  // NLopt's random numbers are per thread (thread-local state in its build), so searches on
  // other threads (configs tuned at once) neither draw from nor reseed this one's sequence
  // (tests/cli/concurrent_tune_test.cc: each ends as it does alone).
  nlopt::srand(options.seed);
  bool started = true;
  if (evaluate_start) {
    try {
      Trampoline(static_cast<unsigned>(n), x.data(), nullptr, &data);
    } catch (const nlopt::forced_stop&) {
      started = false;  // stopped (or the callback failed) at the start itself
    }
  }
  if (data.error) std::rethrow_exception(data.error);
  result.status = started ? Optimize(opt, &x, data)
                          : data.interrupted ? "interrupted" : "maxeval_reached";
  result.interrupted = data.interrupted;
  result.evaluations = data.evaluations;
  if (data.best_x.size() == n) {
    result.x = data.best_x;
    result.cost = data.best;
  } else {  // interrupted before the first evaluation
    result.x = Eigen::Map<const Eigen::VectorXd>(x.data(), n);
    result.cost = std::numeric_limits<double>::infinity();
  }
  if (evaluated != nullptr) {
    evaluated->insert(evaluated->end(), std::make_move_iterator(data.evaluated.begin()),
                      std::make_move_iterator(data.evaluated.end()));
  }
  return result;
}

}  // namespace

long GlobalSearchOptions::ExploreEvaluations() const {
  if (explore_algorithm.empty()) return 0;
  const long wanted = std::max(1L, std::lround(explore_fraction * static_cast<double>(max_evaluations)));
  return std::max(0L, std::min(wanted, max_evaluations - restarts));
}

unsigned RestartSeed(unsigned seed, int r) {
  SMCTUNE_CHECK(r >= 0);
  if (r == 0) return seed;
  // SplitMix64's finaliser of (seed, r): well mixed, so nearby seeds give unrelated restarts.
  std::uint64_t z = (static_cast<std::uint64_t>(seed) << 32) + static_cast<std::uint64_t>(r);
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return static_cast<unsigned>((z ^ (z >> 31)) & 0xFFFFFFFFULL);
}

GlobalSearchResult RunGlobalSearch(LeastSquaresObjective& objective, const Eigen::VectorXd& start,
                                   const GlobalSearchOptions& options) {
  SMCTUNE_CHECK(FindViolations(options, "global").empty());
  GlobalSearchResult total;
  total.cost = std::numeric_limits<double>::infinity();
  std::vector<SearchCandidate> evaluated;
  // Adds a run to the total: the lowest cost wins, a tie keeps the earlier run (so one run is
  // exactly the unrestarted search).
  const auto add = [&](GlobalSearchResult run, const GlobalSearchOptions& one) {
    total.runs.push_back({one.algorithm, one.seed, run.evaluations, run.cost, run.status});
    for (const double c : run.trace.best_cost) {
      const auto& trace = total.trace.best_cost;
      total.trace.best_cost.push_back(trace.empty() ? c : std::min(c, trace.back()));
    }
    total.evaluations += run.evaluations;
    total.status = run.status;
    total.interrupted = run.interrupted;
    if (total.runs.size() == 1 || run.cost < total.cost) {
      total.x = std::move(run.x);
      total.cost = run.cost;
    }
  };
  Eigen::VectorXd from = start;
  long budget = options.max_evaluations;
  if (options.ExploreEvaluations() > 0) {
    GlobalSearchOptions one = options;
    one.algorithm = options.explore_algorithm;
    one.max_evaluations = options.ExploreEvaluations();
    add(Run(objective, start, Algorithms().at(one.algorithm), one, &evaluated, true), one);
    budget -= total.evaluations;
    if (std::isfinite(total.cost)) from = total.x;
  }
  const long share = budget / options.restarts;
  const long remainder = budget % options.restarts;
  for (int r = 0; r < options.restarts && !total.interrupted; ++r) {
    GlobalSearchOptions one = options;
    one.seed = RestartSeed(options.seed, r);
    one.max_evaluations = share + (r < remainder ? 1 : 0);
    add(Run(objective, from, Algorithms().at(one.algorithm), one, &evaluated), one);
  }
  if (std::isfinite(total.cost)) {
    total.candidates = DistinctBest(std::move(evaluated), options.candidates,
                                    options.candidate_separation,
                                    objective.upper_bounds() - objective.lower_bounds());
  }
  return total;
}

GlobalSearchResult RunDerivativeFreeLocal(LeastSquaresObjective& objective,
                                          const Eigen::VectorXd& start,
                                          const std::string& algorithm, long max_evaluations,
                                          const Eigen::VectorXd& initial_step) {
  SMCTUNE_CHECK(LocalAlgorithms().count(algorithm) == 1 && max_evaluations >= 1);
  SMCTUNE_CHECK(initial_step.size() == 0 || initial_step.size() == start.size());
  GlobalSearchOptions options;
  options.algorithm = algorithm;
  options.max_evaluations = max_evaluations;
  options.max_time_s = std::numeric_limits<double>::max();
  options.xtol_rel = 1e-6;
  options.initial_step.assign(initial_step.data(), initial_step.data() + initial_step.size());
  return Run(objective, start, LocalAlgorithms().at(algorithm), options, nullptr);
}

namespace {

struct ConstrainedData : RunState {
  LeastSquaresObjective* objective = nullptr;
  int n = 0;                // gains; y = (x, t) has n + 1 coordinates
  std::size_t terms = 0;    // the first `terms` constraints are term - t
  std::size_t count = 0;    // terms + constraints
  // Every x evaluated (the start first): COBYLA also asks for points that differ from one only
  // in t (its first steps, and later ones), which need no simulation.
  struct Evaluated {
    bool ok = false;
    std::vector<double> terms, constraints;
  };
  std::map<std::vector<double>, Evaluated> evaluated;
};

double EpigraphObjective(unsigned /*n*/, const double* y, double* /*gradient*/, void* data_ptr) {
  return y[static_cast<ConstrainedData*>(data_ptr)->n];  // t
}

// One evaluation of the constrained form at y's x: term - t, then the constraints (a failed
// run: every one violated by 1e3, so COBYLA moves away from it).
void EpigraphConstraints(unsigned m, double* result, unsigned /*n*/, const double* y,
                         double* /*gradient*/, void* data_ptr) {
  auto* data = static_cast<ConstrainedData*>(data_ptr);
  SMCTUNE_CHECK(m == data->count);
  std::vector<double> key(y, y + data->n);
  auto known = data->evaluated.find(key);
  if (known == data->evaluated.end()) data->CheckStop(*data->objective);  // only a new x costs
  try {
    if (known == data->evaluated.end()) {
      const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(y, data->n);
      ConstrainedData::Evaluated e;
      double cost = 0;
      e.ok = data->objective->ConstrainedForm(x, &e.terms, &e.constraints, &cost);
      data->Record(x, cost);
      known = data->evaluated.emplace(std::move(key), std::move(e)).first;
    }
    const ConstrainedData::Evaluated& e = known->second;
    if (!e.ok || e.terms.size() != data->terms ||
        e.terms.size() + e.constraints.size() != data->count) {
      std::fill(result, result + m, 1e3);
      return;
    }
    const double t = y[data->n];
    for (std::size_t i = 0; i < data->terms; ++i) result[i] = e.terms[i] - t;
    std::copy(e.constraints.begin(), e.constraints.end(), result + data->terms);
  } catch (...) {
    data->error = std::current_exception();
    throw nlopt::forced_stop();
  }
}

}  // namespace

GlobalSearchResult RunConstrainedLocal(LeastSquaresObjective& objective,
                                       const Eigen::VectorXd& start, long max_evaluations,
                                       const Eigen::VectorXd& initial_step) {
  const int n = objective.num_parameters();
  SMCTUNE_CHECK(start.size() == n && initial_step.size() == n && max_evaluations >= 1);
  const Eigen::VectorXd lower = objective.lower_bounds(), upper = objective.upper_bounds();
  GlobalSearchResult result;
  if (objective.StopRequested()) {
    result.x = start;
    result.cost = std::numeric_limits<double>::infinity();
    result.status = "interrupted";
    result.interrupted = true;
    return result;
  }
  ConstrainedData data;
  data.objective = &objective;
  data.n = n;
  data.max_evaluations = max_evaluations;
  data.trace = &result.trace;
  Eigen::VectorXd x0 = start.cwiseMax(lower).cwiseMin(upper);
  std::vector<double> terms, constraints;
  double cost = std::nan("");  // stays NaN where the objective has no constrained form
  const bool ok = objective.ConstrainedForm(x0, &terms, &constraints, &cost);
  result.x = x0;
  if (std::isnan(cost)) {
    result.cost = std::numeric_limits<double>::infinity();
    result.status = "no_constrained_form";
    return result;
  }
  data.Record(x0, cost);
  result.cost = cost;
  result.evaluations = 1;
  if (!ok || terms.empty()) {
    result.status = "start_failed";
    return result;
  }
  data.terms = terms.size();
  data.count = terms.size() + constraints.size();
  const double t0 = *std::max_element(terms.begin(), terms.end());
  data.evaluated[std::vector<double>(x0.data(), x0.data() + n)] = {true, std::move(terms),
                                                                    std::move(constraints)};

  nlopt::opt opt(nlopt::LN_COBYLA, static_cast<unsigned>(n + 1));
  std::vector<double> lo(lower.data(), lower.data() + n), hi(upper.data(), upper.data() + n);
  lo.push_back(0.0);
  hi.push_back(std::max(2.0 * t0, t0 + 1.0));
  opt.set_lower_bounds(lo);
  opt.set_upper_bounds(hi);
  opt.set_min_objective(EpigraphObjective, &data);
  opt.add_inequality_mconstraint(EpigraphConstraints, &data, std::vector<double>(data.count, 0.0));
  // The callback enforces the budget of simulations exactly; NLopt's own count includes the
  // points taken from `evaluated`, so its limit is only a guard against an endless run.
  opt.set_maxeval(static_cast<int>(std::min<long>(10 * max_evaluations + 100, 1L << 30)));
  opt.set_xtol_rel(1e-6);
  std::vector<double> step(initial_step.data(), initial_step.data() + n);
  step.push_back(t0 > 0 ? 0.05 * t0 : 0.01);
  opt.set_initial_step(step);
  std::vector<double> y(x0.data(), x0.data() + n);
  y.push_back(t0);
  result.status = Optimize(opt, &y, data);
  result.interrupted = data.interrupted;
  result.evaluations = data.evaluations;
  if (data.best_x.size() == n) {
    result.x = data.best_x;
    result.cost = data.best;
  }
  return result;
}

std::string NloptVersion() {
  return "NLopt " + std::to_string(nlopt::version_major()) + "." +
         std::to_string(nlopt::version_minor()) + "." + std::to_string(nlopt::version_bugfix());
}

}  // namespace smctune
