// Ceres driver (the only unit that includes Ceres).
//
// The Jacobian is taken by central differences inside our own CostFunction rather than by
// ceres::NumericDiffCostFunction, because Ceres' differences ignore parameter bounds (upstream
// issues #657, #203) and a simulation outside its admissible gain range is meaningless: at a
// bound the difference becomes one-sided.

#include "smctune/optim/local_refine.h"
#include "smctune/optim/sensitivity.h"

#include <ceres/ceres.h>
#include <ceres/version.h>
#include <glog/logging.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include "smctune/core/config_error.h"

namespace smctune {
namespace {

class BoundedDifferenceCost final : public ceres::CostFunction {
 public:
  static constexpr int kShrinks = 3;

  BoundedDifferenceCost(LeastSquaresObjective* objective, double relative_step, long* evaluations)
      : objective_(objective),
        relative_step_(relative_step),
        lower_(objective->lower_bounds()),
        upper_(objective->upper_bounds()),
        evaluations_(evaluations) {
    mutable_parameter_block_sizes()->push_back(objective->num_parameters());
    set_num_residuals(objective->num_residuals());
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int n = objective_->num_parameters(), m = objective_->num_residuals();
    const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(parameters[0], n);
    const bool jacobian = jacobians != nullptr && jacobians[0] != nullptr;
    // With a Jacobian: x and every first-try neighbour (Column's, shrink 0) at once; the calls
    // below then read their results (a shrunk retry is simulated when it is asked for).
    struct DropPrefetched {
      explicit DropPrefetched(LeastSquaresObjective* o) : objective(o) {}
      DropPrefetched(const DropPrefetched&) = delete;
      DropPrefetched& operator=(const DropPrefetched&) = delete;
      ~DropPrefetched() { objective->PrefetchResiduals({}); }
      LeastSquaresObjective* objective;
    };
    // (If x itself fails, its neighbours' runs were made for nothing: rare, at a start point that
    // cannot be evaluated, which then goes to the fallback search.)
    std::optional<DropPrefetched> drop;
    if (jacobian) {
      std::vector<Eigen::VectorXd> points = {x};
      for (int j = 0; j < n; ++j) {
        const auto [xp, xm] = Neighbours(x, j, FirstStep(x, j));
        if (xp[j] > x[j]) points.push_back(xp);
        if (xm[j] < x[j]) points.push_back(xm);
      }
      drop.emplace(objective_);  // first: the hint is dropped however this call ends
      objective_->PrefetchResiduals(points);
    }
    Eigen::VectorXd r(m);
    ++*evaluations_;
    if (!objective_->Residuals(x, &r)) return false;  // Ceres rejects the step
    Eigen::Map<Eigen::VectorXd>(residuals, m) = r;
    if (!jacobian) return true;
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jac(
        jacobians[0], m, n);
    for (int j = 0; j < n; ++j) {
      if (!Column(x, r, j, jac.col(j))) return false;
    }
    return true;
  }

 private:
  // Column j of the Jacobian. A neighbour whose simulation fails is treated like a bound: the
  // difference becomes one-sided towards the other neighbour, and if both fail the step is
  // quartered (up to kShrinks times) before the column, and with it the step, is given up.
  template <typename ColumnRef>
  bool Column(const Eigen::VectorXd& x, const Eigen::VectorXd& r, int j, ColumnRef&& column) const {
    const int m = objective_->num_residuals();
    Eigen::VectorXd r_plus(m), r_minus(m);
    double h = FirstStep(x, j);
    for (int shrink = 0; shrink <= kShrinks; ++shrink, h *= 0.25) {
      const auto [xp, xm] = Neighbours(x, j, h);
      *evaluations_ += 2;
      const bool plus = xp[j] > x[j] && objective_->Residuals(xp, &r_plus);
      const bool minus = xm[j] < x[j] && objective_->Residuals(xm, &r_minus);
      if (plus && minus) {
        column = (r_plus - r_minus) / (xp[j] - xm[j]);
      } else if (plus) {
        column = (r_plus - r) / (xp[j] - x[j]);
      } else if (minus) {
        column = (r - r_minus) / (x[j] - xm[j]);
      } else {
        continue;
      }
      return true;
    }
    return false;
  }

  double FirstStep(const Eigen::VectorXd& x, int j) const {
    return relative_step_ * std::max(std::abs(x[j]), 1.0);
  }

  // x moved by +h and -h along coordinate j, each clipped to its bound.
  std::pair<Eigen::VectorXd, Eigen::VectorXd> Neighbours(const Eigen::VectorXd& x, int j,
                                                          double h) const {
    std::pair<Eigen::VectorXd, Eigen::VectorXd> n = {x, x};
    n.first[j] = std::min(x[j] + h, upper_[j]);
    n.second[j] = std::max(x[j] - h, lower_[j]);
    return n;
  }

  LeastSquaresObjective* objective_;
  double relative_step_;
  Eigen::VectorXd lower_, upper_;
  long* evaluations_;
};

// Ceres logs through glog; uninitialised, glog prints "WARNING: Logging before
// InitGoogleLogging()" and every warning of a rejected step. Initialised once and silent unless
// SetOptimiserLogging(true): Ceres' errors (e.g. "Residual and Jacobian evaluation failed")
// reach the user as LocalRefineResult::message, in the tuner's own words.
// The level is written here and by SetOptimiserLogging only, not by every refinement: local
// stages of configs tuned at once run on several threads, which glog's flags do not guard.
std::atomic<bool> g_verbose_logging{false};

int LogLevel() { return g_verbose_logging ? google::GLOG_INFO : google::GLOG_FATAL; }

void InitialiseLogging() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (!google::IsGoogleLoggingInitialized()) google::InitGoogleLogging("smctune");
    FLAGS_logtostderr = true;
    FLAGS_minloglevel = LogLevel();
  });
}

// Records the cost trace and stops the solver cleanly when the objective asks to (Ctrl-C).
class IterationRecorder final : public ceres::IterationCallback {
 public:
  IterationRecorder(const LeastSquaresObjective& objective, LocalRefineResult* result)
      : objective_(objective), result_(result) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    // Unsuccessful iterations report the rejected trial's cost; the trace follows the iterate.
    if (summary.iteration == 0 || summary.step_is_successful) {
      result_->trace.emplace_back(result_->evaluations, summary.cost);
    }
    return objective_.StopRequested() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }

 private:
  const LeastSquaresObjective& objective_;
  LocalRefineResult* result_;
};

}  // namespace

Violations FindViolations(const LocalRefineOptions& o, const std::string& section) {
  Violations v;
  if (o.max_iterations < 1) {
    v.Add(section + ".max_iterations", o.max_iterations, section + ".max_iterations >= 1");
  }
  v.RequirePositive(section + ".function_tolerance", o.function_tolerance);
  v.RequireInRange(section + ".relative_step", o.relative_step, 0.0, 0.1, true, false);
  return v;
}

// Ceres' line search: at most this many step sizes per iteration, plus its first trial point.
constexpr int kLineSearchSteps = 8;

bool ResidualJacobian(LeastSquaresObjective& objective, const Eigen::VectorXd& x,
                      double relative_step, Eigen::VectorXd* residuals, Eigen::MatrixXd* jacobian) {
  long evaluations = 0;
  const BoundedDifferenceCost cost(&objective, relative_step, &evaluations);
  const int n = objective.num_parameters(), m = objective.num_residuals();
  residuals->resize(m);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> row_major(m, n);
  const double* parameters[] = {x.data()};
  double* jacobians[] = {row_major.data()};
  if (!cost.Evaluate(parameters, residuals->data(), jacobians)) return false;
  *jacobian = row_major;
  return true;
}

long LocalRefineEvaluationBound(int n, const LocalRefineOptions& options) {
  const long jacobian = 2L * n + 1, per_iteration = jacobian + kLineSearchSteps + 1;
  return 1 + jacobian + static_cast<long>(options.max_iterations) * per_iteration + 1;
}

LocalRefineResult RunLocalRefine(LeastSquaresObjective& objective, const Eigen::VectorXd& start,
                                 const LocalRefineOptions& options) {
  SMCTUNE_CHECK(FindViolations(options, "local").empty());
  InitialiseLogging();
  const int n = objective.num_parameters();
  const Eigen::VectorXd lower = objective.lower_bounds(), upper = objective.upper_bounds();
  LocalRefineResult result;
  result.x = start;
  result.start_cost = objective.FreezeWeights(start);
  result.final_cost = result.start_cost;

  std::vector<double> x(start.data(), start.data() + n);
  ceres::Problem problem;
  problem.AddResidualBlock(new BoundedDifferenceCost(&objective, options.relative_step,
                                                     &result.evaluations),
                           nullptr, x.data());
  for (int i = 0; i < n; ++i) {
    problem.SetParameterLowerBound(x.data(), i, lower[i]);
    problem.SetParameterUpperBound(x.data(), i, upper[i]);
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = options.function_tolerance;
  solver.logging_type = ceres::SILENT;
  solver.minimizer_progress_to_stdout = false;
  solver.num_threads = 1;  // the objective parallelises its scenarios itself
  // With bounds, Ceres projects the trust-region step and runs an Armijo line search along it;
  // its default cubic interpolation asks for the gradient, i.e. a full finite-difference
  // Jacobian, at every trial step. Bisection needs only residual values.
  solver.line_search_interpolation_type = ceres::BISECTION;
  solver.max_num_line_search_step_size_iterations = kLineSearchSteps;
  IterationRecorder recorder(objective, &result);
  solver.callbacks.push_back(&recorder);
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  result.iterations = static_cast<int>(summary.iterations.size());
  result.message = summary.message;
  // Ceres ends with FAILURE when the residuals or the Jacobian cannot be evaluated at the start
  // point (every other failed evaluation only rejects a step).
  result.evaluation_failed = summary.termination_type == ceres::FAILURE;
  if (summary.IsSolutionUsable()) {
    const Eigen::VectorXd candidate = Eigen::Map<const Eigen::VectorXd>(x.data(), n);
    const double cost = objective.Cost(candidate);
    ++result.evaluations;
    // Accept only if the true robust objective improves (the frozen weights are a surrogate).
    if (cost < result.start_cost) {
      result.x = candidate;
      result.final_cost = cost;
      result.accepted = true;
    }
  }
  // A point evaluated on the way (a trial step, a difference neighbour) may be lower still.
  Eigen::VectorXd lowest;
  double lowest_cost = 0;
  if (objective.LowestSinceFreeze(&lowest, &lowest_cost) && lowest_cost < result.final_cost) {
    result.x = lowest;
    result.final_cost = lowest_cost;
    result.accepted = true;
    result.message += "; kept the lowest point evaluated, below Ceres' end point";
  }
  return result;
}

void SetOptimiserLogging(bool verbose) {
  g_verbose_logging = verbose;
  FLAGS_minloglevel = LogLevel();
}

std::string CeresVersion() { return std::string("Ceres ") + CERES_VERSION_STRING; }

}  // namespace smctune
