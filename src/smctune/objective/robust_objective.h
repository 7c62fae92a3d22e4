#pragma once
// The tuning objective: gains -> closed-loop simulations over a scenario set -> one robust cost.
//
// Per scenario s (all channels c of the tracked output y = x1), on the scenario's window:
//   J_s^2 = mean_c (m_{s,c} / norm_{s,c})^2
// with m the error measure (RobustObjectiveOptions::measure: RMSE by default, IAE, ITAE or max
// |e|; metrics.h) and norm_{s,c} the published INTSMC gains' measure on that member and channel
// (so J_s = 1 means "as good as the paper's gains here", and scenarios of very different size
// weigh alike), or 1 when normalisation is off (J_s is then the measure in SI).
// Aggregate A over scenarios: worst = max_s J_s^2, mean = mean_s J_s^2, cvar(level) = mean of the
// ceil((1 - level) S) largest J_s^2.
// Effort constraints, on every constrained member (TuningScenario::constrained: each named
// scenario's nominal member, or every member) and per input j, against that member's limits, as
// smooth (quadratic hinge) penalties p = weight * max(0, value - limit) / scale: max |u|, RMS u,
// total variation per second, saturated fraction. Every member's effort is measured, and every
// limit exceeded on any member (constrained or not) is listed in GainEvaluation::breaks.
//   cost = 0.5 * A + 0.5 * sum p^2 = 0.5 * ||r||^2
// Requirements per member and channel (overshoot, settling time into a band, max |e| after a
// time, final error; metrics.h), as hinge penalties like the effort ones, on every member of a
// scenario that has them, with their breaks in GainEvaluation::requirement_breaks.
// Residuals r: for RMSE, for each scenario, each channel and each grid sample k of the window,
//   r = sqrt(w_s) e_{s,c}(t_k) / (norm_{s,c} sqrt(N_s C)),  so each block contributes w_s J_s^2;
// for the other measures one residual per scenario and channel, sqrt(w_s / C) m_{s,c}/norm_{s,c};
// with weights w reproducing the aggregate at the point (worst: 1 on the worst scenario; cvar:
// 1/k on the k worst; mean: 1/S), followed by the penalty residuals. For the local stage the
// weights are frozen at its start point (it refines the active scenarios), and its result is
// accepted only if the true cost improves.
// A failed simulation gives cost = failure_penalty * (1 + max_s (1 - t_fail,s / T_s)): finite,
// and larger the earlier it failed.

#include <Eigen/Core>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "smctune/core/enum_names.h"
#include "smctune/model/plant_entry.h"
#include "smctune/model/controller.h"
#include "smctune/objective/metrics.h"
#include "smctune/optim/least_squares_objective.h"
#include "smctune/sim/simulation_options.h"

namespace smctune {

enum class Aggregation { kWorst, kMean, kCvar };
template <>
struct EnumTable<Aggregation> {
  static constexpr EnumName<Aggregation> kNames[] = {
      {Aggregation::kWorst, "worst"}, {Aggregation::kMean, "mean"}, {Aggregation::kCvar, "cvar"}};
};

// Effort limits per input (NaN: no limit).
struct EffortLimits {
  std::vector<double> max_abs, rms, total_variation_per_s, saturated_fraction;
  // u_cmd within the input range: the largest excess over RangeScale (1); 0 when the constraint
  // is on, NaN or empty when off. Penalised on every member, constrained or not.
  std::vector<double> command_range;
};

// The names of the effort limits, in EffortLimits' order.
std::vector<std::string> EffortLimitNames();
// Limit `which` (0 <= which < 5, EffortLimitNames() order) as a member of EffortLimits, and the
// effort value it bounds as a member of InputEffort (the command range: its excess fraction).
std::vector<double> EffortLimits::*LimitMember(int which);
double InputEffort::*EffortMember(int which);

// One limit exceeded on one member by more than the tolerance:
//   value > limit + limit_tolerance * scale,
// scale = the limit (saturated fraction: 1 %, as the penalty's scale, so that a zero limit works).
struct LimitBreak {
  int member = 0;
  int input = 0;
  std::string limit;  // one of EffortLimitNames()
  double value = 0, bound = 0;
  // The command range's break in the input's unit (value is relative to RangeScale); NaN else.
  double excess = std::numeric_limits<double>::quiet_NaN();
};

// One member of the scenario set: a named scenario of the plant with one realisation of the
// true plant's deviations.
struct TuningScenario {
  std::string label;          // e.g. "tracking, delta = 0 kg"
  ParamValues truth;          // the deviations of this member
  ParamValues settings;       // the scenario's settings (initial state, reference, horizon)
  PlantPair plants;           // nominal (controller's model) and truth
  Scenario scenario;
  TimeWindow window;
  bool nominal = false;       // the first member of its named scenario (the report's case)
  bool constrained = false;   // its effort limits are penalised in the objective
  EffortLimits limits;        // per input (NaN or empty: no limit); breaks are reported
  Requirements requirements;  // on every channel (NaN: none)
  std::vector<double> normalisation;  // per channel, > 0
  std::string origin = "sampled";     // or "adversarial round k (gain set)"
};

// One gain of the search: its range and the coordinate the optimiser sees, x = g (linear) or
// x = ln(g - log_origin) (log scale; origin 0 for gains spanning decades, the admissible lower
// bound for an exponent whose distance from it spans decades, e.g. p/q - 1 in 1e-4 ... 0.9).
struct SearchDimension {
  std::string name;
  double lower = 0, upper = 0;  // in gain units
  bool log_scale = false;
  double log_origin = 0;  // in gain units, below lower (log_scale only)

  double Coordinate(double g) const { return log_scale ? std::log(g - log_origin) : g; }
  double Gain(double x) const { return log_scale ? std::exp(x) + log_origin : x; }
  // dx / d ln g at g (1 for x = ln g, g for x = g): turns dr/dx into dr/d ln g.
  double CoordinatePerLogGain(double g) const { return log_scale ? g / (g - log_origin) : g; }
};

struct RobustObjectiveOptions {
  Aggregation aggregation = Aggregation::kWorst;
  double cvar_level = 0.8;         // (0, 1)
  double constraint_weight = 100;  // penalty residual per unit of relative violation
  double failure_penalty = 1e4;    // cost of a run that fails at t = 0 is 2x this
  // A limit counts as broken (GainEvaluation::breaks) above limit + tolerance * scale. The smooth
  // hinge lets an optimum sit slightly above a limit it presses against (by ~ the objective's
  // slope / weight^2); 1 % is far above that at the default weight and below what a control
  // engineer would call a violation.
  double limit_tolerance = 0.01;
  ErrorMeasure measure = ErrorMeasure::kRmse;  // what J_s measures
  int threads = 1;                 // scenarios simulated in parallel; results are independent of it
  // The work limits of a search's objective (RobustObjective::set_work_reference; none without):
  // a member's run ends with too_much_work after work_limit_factor times the integrator steps
  // that the reference gains (the search's start) take on that member with the same integrator
  // and tolerances, never fewer than kMinWorkLimit nor more than SimulationOptions::
  // max_num_steps; 0: max_num_steps alone. A trial point that chatters or crawls through a stiff
  // corner then costs about this factor times the reference's run instead of max_num_steps.
  double work_limit_factor = 10;  // 0 or >= 1
  // With a work reference: a run that ends with too_much_work under Adams or BDF is run again
  // with the other of the two (under its own limit); only a point that fails under both has
  // failed. ERK hands a stiff stretch to BDF within the run (SimulationOptions::
  // stiff_switch_steps) and is not run again.
  bool retry_other_method = true;
};

// The fewest steps a work limit allows (a reference run of a short horizon takes few).
inline constexpr long kMinWorkLimit = 1000;

// Every rule on the options' fields, named by their config keys (tune.cvar_level,
// tune.constraint_weight, tune.failure_penalty, tune.work_limit_factor, constraints.tolerance;
// `threads` is the caller's: a tuning uses TuningOptions::threads).
Violations FindViolations(const RobustObjectiveOptions& options);

// The evaluation of one gain set, in full (for reports).
struct GainEvaluation {
  bool ok = false;
  double cost = 0;                            // the robust cost
  double aggregate = 0;                       // A
  double penalty = 0;                         // 0.5 sum p^2 (CappedPenalty of the hinges)
  std::vector<double> penalty_residuals;      // p: 5 per input per constrained member (1, the
                                              // command range, per other member), then 4 per
                                              // channel per member with requirements
  std::vector<double> scenario_score;         // J_s (normalised RMSE)
  std::vector<std::vector<double>> rmse;      // [s][c] RMSE of e_y (output unit)
  std::vector<std::vector<double>> measure;   // [s][c] the scored measure (= rmse for RMSE)
  std::vector<std::vector<ResponseMetrics>> response;  // [s][c] (empty where the run failed)
  std::vector<LimitBreak> requirement_breaks;  // input = channel, limit = a RequirementNames()
  std::vector<std::vector<InputEffort>> effort;  // [s][j] (empty where the run failed)
  std::vector<LimitBreak> breaks;             // every limit exceeded, on any member
  std::vector<std::string> failures;          // "label: message"
  std::vector<double> weights;                // w_s of the aggregate at this point
};

// The penalty of a run that succeeds, from its raw hinge sum 0.5 sum p^2: soft-capped at half the
// failure penalty, raw / (1 + raw / cap), so that no run that succeeds costs more than one that
// fails (else a search would prefer failing gains to ones that break a limit: seen on a plant
// whose preset commands 30 V beyond its pump range). Strictly increasing (a search still sees
// which violation is smaller); within raw^2 / cap of raw.
double CappedPenalty(double raw, double failure_penalty);

// Per member: its run succeeded and it breaks no effort limit (the command range included).
std::vector<bool> FeasibleMembers(const GainEvaluation& e);

// A record of Cost() values, so that an interrupted tuning can resume (tuning/journal.h): a cost
// found for exactly the same context and point (bit for bit) stands for the evaluation. The
// context names everything else the cost depends on within one tuning (controller, tuning set,
// integrator settings: RobustObjective::MemoContext).
struct MemoCost {
  double cost = 0;
  bool ok = false;  // every run succeeded
};
class CostMemo {
 public:
  virtual ~CostMemo() = default;
  virtual bool FindCost(const std::string& context, const Eigen::VectorXd& x, MemoCost* out) = 0;
  virtual void RecordCost(const std::string& context, const Eigen::VectorXd& x,
                          const GainEvaluation& e) = 0;
};

// What the member runs of an objective cost under one integrator setting, by outcome: the cost
// of failing trial points against successful ones (wall times in s).
struct RunStatistics {
  std::string settings;  // "erk at rel_tol 1e-06"
  long ok = 0, failed = 0, abandoned = 0;  // abandoned: cut short beside a failed member
  double ok_s = 0, failed_s = 0, abandoned_s = 0;  // total wall time of each kind
  double failed_max_s = 0;                          // the longest failed run
};

class RobustObjective final : public LeastSquaresObjective {
 public:
  RobustObjective(const Controller& controller, const std::vector<TuningScenario>& scenarios,
                  std::vector<SearchDimension> space, SimulationOptions simulation,
                  RobustObjectiveOptions options);
  ~RobustObjective() override;

  int num_parameters() const override { return static_cast<int>(space_.size()); }
  int num_residuals() const override { return num_residuals_; }
  Eigen::VectorXd lower_bounds() const override { return Bounds(false); }
  Eigen::VectorXd upper_bounds() const override { return Bounds(true); }
  double Cost(const Eigen::VectorXd& x) override;
  bool Residuals(const Eigen::VectorXd& x, Eigen::VectorXd* r) override;
  // With threads > 1: simulates every member at every point of `xs` in one parallel loop (a
  // Jacobian's 2n + 1 points x the members keep every thread busy, where one point's members
  // alone leave threads idle at its end); Residuals at those points then uses the runs.
  void PrefetchResiduals(const std::vector<Eigen::VectorXd>& xs) override;
  // Points hinted and not yet asked for (0 with threads = 1: nothing is simulated ahead).
  std::size_t prefetched() const;
  // Member runs simulated so far. Residuals keeps its last point's runs: a Jacobian asked at the
  // point a step has just been evaluated at (Ceres' next iteration after an accepted step) and
  // a point asked twice in a row are not simulated again.
  long member_runs() const { return member_runs_->load(); }
  double FreezeWeights(const Eigen::VectorXd& x) override;
  bool LowestSinceFreeze(Eigen::VectorXd* x, double* cost) const override;
  bool StopRequested() const override;
  // terms: J_s^2 per member (worst) or the aggregate (mean, CVaR); constraints: every effort
  // limit the cost penalises and every requirement, as (value - limit) / scale.
  bool ConstrainedForm(const Eigen::VectorXd& x, std::vector<double>* terms,
                       std::vector<double>* constraints, double* cost) override;

  Gains Decode(const Eigen::VectorXd& x) const;
  Eigen::VectorXd Encode(const Gains& gains) const;
  GainEvaluation Evaluate(const Gains& gains) const;

  // Also sets the work limits for the new settings (set_work_reference).
  void set_simulation(const SimulationOptions& simulation);
  // Turns the work limits on (RobustObjectiveOptions::work_limit_factor, retry_other_method),
  // measured on `reference` (the search's start): each member is simulated with the reference
  // gains under every integrator setting the objective is given (here and at each later
  // set_simulation; not counted as evaluations). Deterministic: the same reference and settings
  // give the same limits, so a resumed tuning costs what the first run did.
  void set_work_reference(const Gains& reference);
  // The step limit of member i's runs at the current settings (max_num_steps without a work
  // reference), and of a retry with `method` (the current method or RetryMethod()'s).
  long work_limit(std::size_t member) const;
  long work_limit(std::size_t member, IntegrationMethod method) const;
  const SimulationOptions& simulation() const { return simulation_; }
  long evaluations() const { return evaluations_; }
  void set_stop_flag(const std::atomic<bool>* flag) { stop_ = flag; }
  // Called after every Cost() with (evaluations, best cost so far): progress reporting.
  void set_progress(std::function<void(long, double)> progress) { progress_ = std::move(progress); }
  // Cost() looks every point up in `memo` first and records what it evaluates (null: off).
  // `context` names the controller and the tuning set; MemoContext adds the integrator settings.
  void set_memo(CostMemo* memo, std::string context) {
    memo_ = memo;
    memo_context_ = std::move(context);
  }
  std::string MemoContext() const;
  // Counts evaluations made elsewhere (a local start replayed from a journal) as if made here.
  void CountReplayed(long evaluations, double best_cost);
  double best_cost() const { return best_cost_; }
  // The member runs of the evaluations so far (work-limit references not included), one entry
  // per integrator setting in the order first used.
  std::vector<RunStatistics> run_statistics() const;
  // Where best_cost() was evaluated (search coordinates); empty before the first evaluation and
  // where the best came from CountReplayed (a journal records costs, not the points).
  const Eigen::VectorXd& best_point() const { return best_x_; }

 private:
  // Simulates every scenario (in parallel); fills per-scenario metrics and, with `keep_errors`
  // (the residuals need them), the error samples.
  struct ScenarioRun;
  // Simulates every member. keep_errors: ScenarioRun::errors (the residuals); all_effort: every
  // member's effort (for breaks), else only where the cost penalises it (CostNeedsEffort).
  // may_abandon: once a member fails, the runs of the others end where they can no longer lose
  // a larger fraction of their horizon (ScenarioRun::abandoned): the cost, the failure penalty,
  // is the same to the bit, the other members' scores are not computed (Cost, ConstrainedForm).
  std::vector<ScenarioRun> RunAll(const Gains& gains, bool keep_errors, bool all_effort,
                                  bool may_abandon = false) const;
  ScenarioRun RunMember(const Gains& gains, std::size_t member, bool keep_errors,
                        bool all_effort, const std::atomic<double>* worst_lost = nullptr) const;
  bool CostNeedsEffort(const TuningScenario& s) const;
  GainEvaluation Summarise(const std::vector<ScenarioRun>& runs) const;
  Eigen::VectorXd Bounds(bool upper) const;  // in search coordinates
  std::vector<double> AggregateWeights(const std::vector<double>& scores) const;
  // Penalty residuals of the constrained members' effort; the breaks of every member.
  std::vector<double> PenaltyResiduals(const std::vector<std::vector<InputEffort>>& effort) const;
  std::vector<LimitBreak> Breaks(const std::vector<std::vector<InputEffort>>& effort) const;
  // visit(value, limit, scale) for each limit slot the cost penalises, in residual order: every
  // limit of a constrained member, the command range of the others, per input (NaN: no limit).
  template <typename F>
  void VisitPenalisedLimits(const std::vector<std::vector<InputEffort>>& effort, F visit) const;
  // visit(member, channel, k, value, limit, scale, active) for each requirement slot.
  template <typename F>
  void VisitRequirements(const std::vector<std::vector<ResponseMetrics>>& response, F visit) const;
  // Requirement penalty residuals (appended to `p`) and breaks.
  void RequirementTerms(const std::vector<std::vector<ResponseMetrics>>& response,
                        std::vector<double>* p, std::vector<LimitBreak>* breaks) const;
  // Counts one evaluation at x, keeps the best cost and its point and reports progress.
  void Count(const Eigen::VectorXd& x, double cost);

  const Controller& controller_;
  const std::vector<TuningScenario>& scenarios_;
  // The members' scenarios as simulated: each reference tabulated on the output grid
  // (TabulatedReference: the same values, computed once instead of in every run).
  std::vector<Scenario> member_scenarios_;
  void TabulateReferences();
  std::vector<SearchDimension> space_;
  SimulationOptions simulation_;
  RobustObjectiveOptions options_;
  int num_residuals_ = 0;
  std::vector<long> samples_;  // grid samples inside each scenario's window
  std::vector<double> frozen_weights_;
  long evaluations_ = 0;
  double best_cost_ = HUGE_VAL;
  Eigen::VectorXd best_x_;
  // LowestSinceFreeze: successful evaluations since FreezeWeights (cost HUGE_VAL: none yet).
  Eigen::VectorXd lowest_x_;
  double lowest_cost_ = HUGE_VAL;
  bool frozen_ = false;
  void Track(const Eigen::VectorXd& x, bool ok, double cost);
  const std::atomic<bool>* stop_ = nullptr;
  CostMemo* memo_ = nullptr;
  std::string memo_context_;
  std::function<void(long, double)> progress_;
  // PrefetchResiduals: the runs of each point not yet asked for (keep_errors, all_effort).
  struct PrefetchedPoint;
  std::vector<PrefetchedPoint> prefetched_;
  std::unique_ptr<PrefetchedPoint> last_residuals_;  // the last Residuals call's point and runs
  std::unique_ptr<std::atomic<long>> member_runs_ = std::make_unique<std::atomic<long>>(0);
  struct RunTable {
    std::mutex mutex;
    std::vector<RunStatistics> settings;
  };
  std::unique_ptr<RunTable> runs_ = std::make_unique<RunTable>();
  void RecordRun(bool ok, bool abandoned, double seconds) const;
  // The wall time of each member's last run (ns). RunAll and PrefetchResiduals hand the members
  // out costliest first, so that a long run does not start last while the other threads idle
  // (members differ by up to several times in cost). The results do not depend on the order.
  std::unique_ptr<std::atomic<long long>[]> member_ns_;
  std::vector<std::size_t> CostliestFirst() const;
  // Work limits (set_work_reference): per integrator setting (WorkKey), the step limit of each
  // member, measured once.
  bool work_limited_ = false;
  Gains work_reference_;
  std::map<std::string, std::vector<long>> work_limits_;
  // The entries of work_limits_ for the current settings and for the retry method (or null).
  const std::vector<long>* limits_ = nullptr;
  const std::vector<long>* retry_limits_ = nullptr;
  std::string WorkKey(const SimulationOptions& options) const;
  void MeasureWorkLimits(const SimulationOptions& options);
  // The method a too_much_work run is run again with (kAuto: none).
  IntegrationMethod RetryMethod() const;
};

}  // namespace smctune
