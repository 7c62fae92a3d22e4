#include "smctune/objective/robust_objective.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>

#include "smctune/core/config_error.h"
#include "smctune/core/parallel.h"
#include "smctune/core/same_bits.h"
#include "smctune/sim/simulate.h"

namespace smctune {

Violations FindViolations(const RobustObjectiveOptions& o) {
  Violations v;
  v.RequireInRange("tune.cvar_level", o.cvar_level, 0.0, 1.0, true, true);
  v.RequirePositive("tune.failure_penalty", o.failure_penalty);
  v.RequirePositive("tune.constraint_weight", o.constraint_weight);
  if (!(o.work_limit_factor == 0 || (o.work_limit_factor >= 1 && o.work_limit_factor <= 1e6))) {
    v.Add("tune.work_limit_factor", o.work_limit_factor,
          "0 (no work limit beyond simulation.max_num_steps) or 1 <= factor <= 1e6 (a multiple "
          "of the start gains' integrator steps on each member)");
  }
  if (!(o.limit_tolerance >= 0 && std::isfinite(o.limit_tolerance))) {
    v.Add("constraints.tolerance", o.limit_tolerance, "constraints.tolerance >= 0");
  }
  return v;
}

std::vector<std::string> EffortLimitNames() {
  return {"max_abs", "rms", "total_variation_per_s", "saturated_fraction", "command_range"};
}

namespace {

// The limits and the effort values they bound, in EffortLimitNames() order. The last one, the
// command range, is penalised on every member (a command the input cannot follow is
// infeasible wherever it happens); the others on the constrained members.
constexpr int kLimits = 5, kCommandRange = 4;
std::vector<double> EffortLimits::*const kLimitField[kLimits] = {
    &EffortLimits::max_abs, &EffortLimits::rms, &EffortLimits::total_variation_per_s,
    &EffortLimits::saturated_fraction, &EffortLimits::command_range};
double InputEffort::*const kEffortField[kLimits] = {
    &InputEffort::max_abs, &InputEffort::rms, &InputEffort::total_variation_per_s,
    &InputEffort::saturated_fraction, &InputEffort::command_excess_fraction};

}  // namespace

std::vector<double> EffortLimits::*LimitMember(int which) { return kLimitField[which]; }
double InputEffort::*EffortMember(int which) { return kEffortField[which]; }

namespace {

// The limit `which` of input j (NaN: none).
double LimitOf(const EffortLimits& limits, int which, std::size_t j) {
  const auto& v = limits.*kLimitField[which];
  return j < v.size() ? v[j] : std::nan("");
}

// The scale of limit `which`: the limit itself; saturated fraction: 1 % of the time; command
// range: its value is already relative to the range's scale, so 1 (a break is then an excess
// beyond limit_tolerance = 1 % of that scale). Zero limits are usable for both. Shared by the
// penalty and the break tolerance.
double LimitScale(int which, double limit) {
  return which == 3 ? 0.01 : which == kCommandRange ? 1.0 : limit;
}

}  // namespace

double CappedPenalty(double raw, double failure_penalty) {
  const double cap = 0.5 * failure_penalty;
  return raw > 0 ? raw / (1.0 + raw / cap) : 0.0;  // strictly increasing, unlike tanh in doubles
}

std::vector<bool> FeasibleMembers(const GainEvaluation& e) {
  std::vector<bool> feasible(e.effort.size());
  for (std::size_t s = 0; s < e.effort.size(); ++s) feasible[s] = !e.effort[s].empty();
  for (const auto& b : e.breaks) {
    if (b.member >= 0 && static_cast<std::size_t>(b.member) < feasible.size()) {
      feasible[static_cast<std::size_t>(b.member)] = false;
    }
  }
  return feasible;
}

struct RobustObjective::ScenarioRun {
  bool ok = false;
  // Not run to its end because it could not change the cost (RunAll with may_abandon): another
  // member failed, at a larger fraction of its horizon lost than this one could still lose.
  bool abandoned = false;
  double fraction_reached = 0;  // t_fail / T
  std::string message;
  Eigen::MatrixXd errors;       // samples x channels, e_y inside the window (if kept)
  std::vector<double> rmse;     // per channel
  std::vector<double> measure;  // per channel
  std::vector<ResponseMetrics> response;  // per channel
  std::vector<InputEffort> effort;
};

struct RobustObjective::PrefetchedPoint {
  Eigen::VectorXd x;
  std::vector<ScenarioRun> runs;
};

RobustObjective::~RobustObjective() = default;

RobustObjective::RobustObjective(const Controller& controller,
                                 const std::vector<TuningScenario>& scenarios,
                                 std::vector<SearchDimension> space,
                                 SimulationOptions simulation, RobustObjectiveOptions options)
    : controller_(controller),
      scenarios_(scenarios),
      space_(std::move(space)),
      simulation_(simulation),
      options_(options) {
  SMCTUNE_CHECK(!scenarios_.empty() && static_cast<int>(space_.size()) == controller.num_gains());
  for (const auto& s : scenarios_) {
    const double dt = simulation_.output_interval_s;
    long count = 0;
    const long last = OutputRows(s.scenario.horizon_s, simulation_) - 1;
    for (long k = 0; k <= last; ++k) {
      const double t = static_cast<double>(k) * dt;
      if (t >= s.window.start_s - 1e-9 && t <= s.window.end_s + 1e-9) ++count;
    }
    samples_.push_back(count);
    const int channels = s.plants.truth->num_channels();
    num_residuals_ += options_.measure == ErrorMeasure::kRmse ? static_cast<int>(count) * channels
                                                              : channels;
    num_residuals_ += (s.constrained ? kLimits : 1) * s.plants.truth->num_inputs();
    if (s.requirements.any()) num_residuals_ += 4 * channels;
  }
  frozen_weights_.assign(scenarios_.size(), 1.0 / static_cast<double>(scenarios_.size()));
  TabulateReferences();
  member_ns_ = std::make_unique<std::atomic<long long>[]>(scenarios_.size());
  for (std::size_t i = 0; i < scenarios_.size(); ++i) member_ns_[i].store(0);
}

void RobustObjective::TabulateReferences() {
  // At most this much memory in distinct tables per objective; a member whose table would
  // exceed it evaluates its reference directly (a held-out set of members with different
  // references, say). Each table is computed once to compare it with the others.
  constexpr std::size_t kMaxTableBytes = std::size_t{64} << 20;
  std::size_t bytes = 0;
  std::vector<std::shared_ptr<const TabulatedReference>> distinct;
  member_scenarios_.clear();
  const double dt = simulation_.output_interval_s;
  for (const auto& s : scenarios_) {
    member_scenarios_.push_back(s.scenario);
    if (s.scenario.reference == nullptr) continue;
    auto table = std::make_shared<const TabulatedReference>(
        s.scenario.reference, dt, OutputRows(s.scenario.horizon_s, simulation_),
        s.plants.truth->chain_order());
    const auto same = std::find_if(distinct.begin(), distinct.end(),
                                   [&table](const auto& d) { return d->SameValues(*table); });
    if (same != distinct.end()) {
      table = std::make_shared<const TabulatedReference>(s.scenario.reference, **same);
    } else if (bytes + table->table_bytes() <= kMaxTableBytes) {
      bytes += table->table_bytes();
      distinct.push_back(table);
    } else {
      continue;  // over the cap: this member evaluates its reference directly
    }
    member_scenarios_.back().reference = std::move(table);
  }
}

Eigen::VectorXd RobustObjective::Bounds(bool upper) const {
  Eigen::VectorXd v(num_parameters());
  for (int i = 0; i < num_parameters(); ++i) {
    const auto& d = space_[static_cast<std::size_t>(i)];
    const double g = upper ? d.upper : d.lower;
    v[i] = d.Coordinate(g);
  }
  return v;
}

Gains RobustObjective::Decode(const Eigen::VectorXd& x) const {
  Gains g(num_parameters());
  for (int i = 0; i < num_parameters(); ++i) {
    const auto& d = space_[static_cast<std::size_t>(i)];
    // Clamp in gain units: exp(log(upper)) may exceed upper by an ulp.
    g[i] = std::clamp(d.Gain(x[i]), d.lower, d.upper);
  }
  return g;
}

Eigen::VectorXd RobustObjective::Encode(const Gains& gains) const {
  Eigen::VectorXd x(num_parameters());
  for (int i = 0; i < num_parameters(); ++i) {
    const auto& d = space_[static_cast<std::size_t>(i)];
    const double g = std::clamp(gains[i], d.lower, d.upper);
    x[i] = d.Coordinate(g);
  }
  return x;
}

namespace {

// A member's run as the objective reads it: the output samples inside the window, of the
// tracked errors, and of the reference and the input only where a metric needs them. The
// samples live in this thread's buffers, which only grow, so that an evaluation allocates
// nothing per run (a stored 20 s robot trajectory is 2.6 MB, first touched on every run).
class WindowRecorder final : public OutputSink {
 public:
  // worst_lost (may be null): the largest fraction of its horizon that a failed member of the
  // same evaluation lost so far (-1: none); the run is no longer wanted once it cannot lose more.
  WindowRecorder(const TimeWindow& window, int channels, int order, long rows, bool effort,
                 bool reference, double horizon_s, const std::atomic<double>* worst_lost)
      : window_(window), channels_(channels), order_(order), effort_(effort),
        reference_(reference), horizon_s_(horizon_s), worst_lost_(worst_lost), b_(Buffers()) {
    Reserve(b_.errors, rows, channels);
    if (reference_) Reserve(b_.reference, rows, channels);
    if (effort_) {
      Reserve(b_.inputs, rows, channels);
      Reserve(b_.command_min, rows, channels);
      Reserve(b_.command_max, rows, channels);
    }
    if (b_.time.size() < rows) b_.time.resize(rows);
    capacity_ = rows;
  }
  bool ReadsLaw() const override { return effort_; }
  void Record(const OutputSample& s) override {
    in_window_ = s.t >= window_.start_s - 1e-9 && s.t <= window_.end_s + 1e-9;
    if (!in_window_) return;
    SMCTUNE_CHECK(rows_ < capacity_);
    b_.time[rows_] = s.t;
    for (int c = 0; c < channels_; ++c) {
      b_.errors(rows_, c) = s.errors[c * order_];
      if (reference_) b_.reference(rows_, c) = s.reference[c];
      if (effort_) {
        b_.inputs(rows_, c) = s.inputs[c];
        b_.command_min(rows_, c) = s.commands[c];
        b_.command_max(rows_, c) = s.commands[c];
      }
    }
    ++rows_;
  }
  // Into the last sample's interval, if that sample is in the window.
  void RecordBetween(const BetweenSample& s) override {
    if (!in_window_ || !effort_) return;
    for (int c = 0; c < channels_; ++c) {
      b_.command_min(rows_ - 1, c) = std::min(b_.command_min(rows_ - 1, c), s.commands[c]);
      b_.command_max(rows_ - 1, c) = std::max(b_.command_max(rows_ - 1, c), s.commands[c]);
    }
  }
  // A failure at or after t loses at most 1 - t / T of the horizon (the same arithmetic as the
  // cost's 1 - t_fail / T): once that is no more than a failure already lost, nothing this run
  // does can raise the cost, failure_penalty * (1 + the largest fraction lost).
  bool Wanted(double t) const override {
    return worst_lost_ == nullptr ||
           1.0 - t / horizon_s_ > worst_lost_->load(std::memory_order_relaxed);
  }
  long rows() const { return rows_; }
  auto time() const { return b_.time.head(rows_); }
  auto errors(int c) const { return b_.errors.col(c).head(rows_); }
  auto reference(int c) const { return b_.reference.col(c).head(rows_); }
  auto input(int j) const { return b_.inputs.col(j).head(rows_); }
  auto command_min(int j) const { return b_.command_min.col(j).head(rows_); }
  auto command_max(int j) const { return b_.command_max.col(j).head(rows_); }
  Eigen::MatrixXd Errors() const { return b_.errors.topLeftCorner(rows_, channels_); }

 private:
  struct Storage {
    Eigen::VectorXd time;
    // samples x channels; command_min/max: u_cmd's extremes over [t_k, t_k+1)
    Eigen::MatrixXd errors, reference, inputs, command_min, command_max;
  };
  static Storage& Buffers() {
    thread_local Storage storage;
    return storage;
  }
  static void Reserve(Eigen::MatrixXd& m, long rows, int cols) {
    if (m.rows() < rows || m.cols() != cols) m.resize(std::max<Eigen::Index>(rows, m.rows()), cols);
  }

  TimeWindow window_;
  int channels_, order_;
  bool effort_, reference_;
  double horizon_s_;
  const std::atomic<double>* worst_lost_;
  Storage& b_;
  long capacity_ = 0, rows_ = 0;
  bool in_window_ = false;  // the last Record's sample
};

}  // namespace

bool RobustObjective::CostNeedsEffort(const TuningScenario& s) const {
  if (s.constrained) return true;
  for (std::size_t j = 0; j < s.limits.command_range.size(); ++j) {
    if (std::isfinite(LimitOf(s.limits, kCommandRange, j))) return true;
  }
  return false;
}

std::vector<RobustObjective::ScenarioRun> RobustObjective::RunAll(const Gains& gains,
                                                                  bool keep_errors,
                                                                  bool all_effort,
                                                                  bool may_abandon) const {
  std::vector<ScenarioRun> runs(scenarios_.size());
  const std::vector<std::size_t> order = CostliestFirst();
  std::atomic<double> worst_lost{-1.0};  // of the failed members so far
  ParallelFor(static_cast<int>(scenarios_.size()), options_.threads, [&](int k) {
    const std::size_t i = order[static_cast<std::size_t>(k)];
    runs[i] = RunMember(gains, i, keep_errors, all_effort, may_abandon ? &worst_lost : nullptr);
    if (runs[i].ok || runs[i].abandoned) return;
    const double lost = 1.0 - runs[i].fraction_reached;
    double seen = worst_lost.load();
    while (lost > seen && !worst_lost.compare_exchange_weak(seen, lost)) {
    }
  });
  return runs;
}

std::vector<std::size_t> RobustObjective::CostliestFirst() const {
  std::vector<std::size_t> order(scenarios_.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::vector<long long> ns(order.size());
  for (std::size_t i = 0; i < ns.size(); ++i) ns[i] = member_ns_[i].load(std::memory_order_relaxed);
  std::stable_sort(order.begin(), order.end(),
                   [&ns](std::size_t a, std::size_t b) { return ns[a] > ns[b]; });
  return order;
}

RobustObjective::ScenarioRun RobustObjective::RunMember(
    const Gains& gains, std::size_t i, bool keep_errors, bool all_effort,
    const std::atomic<double>* worst_lost) const {
  ScenarioRun run;
  const auto start = std::chrono::steady_clock::now();
  struct Timed {  // the run's wall time and outcome, whichever way it returns
    const RobustObjective& objective;
    std::atomic<long long>& ns;
    std::chrono::steady_clock::time_point start;
    const ScenarioRun& run;
    ~Timed() {
      const auto elapsed = std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::steady_clock::now() - start)
                               .count();
      ns.store(elapsed, std::memory_order_relaxed);
      objective.RecordRun(run.ok, run.abandoned, 1e-9 * static_cast<double>(elapsed));
    }
  } timed{*this, member_ns_[i], start, run};
  member_runs_->fetch_add(1, std::memory_order_relaxed);
  const TuningScenario& s = scenarios_[i];
  const Plant& truth = *s.plants.truth;
  const int channels = truth.num_channels();
  const bool effort = all_effort || CostNeedsEffort(s);
  std::optional<WindowRecorder> recorder;
  const auto simulate = [&](IntegrationMethod method) {
    recorder.emplace(s.window, channels, truth.chain_order(), samples_[i], effort,
                     s.requirements.any(), s.scenario.horizon_s, worst_lost);
    SimulationOptions options = simulation_;
    options.method = method;
    options.max_num_steps = work_limit(i, method);
    SimulationResult r = Simulate(truth, *s.plants.nominal, controller_, gains,
                                  member_scenarios_[i], options, *recorder);
    return r;
  };
  SimulationResult result = simulate(simulation_.method);
  const IntegrationMethod retry = RetryMethod();
  if (result.status == SimulationStatus::kTooMuchWork && retry != IntegrationMethod::kAuto) {
    SimulationResult first = std::move(result);
    result = simulate(retry);
    if (!result.ok()) {
      // Both failed: the point failed where the run that got further did (its cost must not
      // rise because a second method was tried).
      const std::string both = std::string(ToString(simulation_.method)) + ": " + first.message +
                               "; " + std::string(ToString(retry)) + ": " + result.message;
      if (first.t_reached > result.t_reached) result = std::move(first);
      result.message = both;
    }
  }
  run.ok = result.ok();
  run.abandoned = result.status == SimulationStatus::kAbandoned;
  run.message = result.message;
  run.fraction_reached = result.t_reached / s.scenario.horizon_s;
  if (!run.ok) return run;
  const long rows = recorder->rows();
  SMCTUNE_CHECK(rows == samples_[i]);
  if (keep_errors) run.errors = recorder->Errors();
  for (int c = 0; c < channels; ++c) {
    const auto e = recorder->errors(c);
    run.rmse.push_back(std::sqrt(e.squaredNorm() / static_cast<double>(rows)));
    run.measure.push_back(options_.measure == ErrorMeasure::kRmse
                              ? run.rmse.back()
                              : MeasureError(options_.measure, recorder->time(), e, s.window));
    if (s.requirements.any()) {
      const Eigen::VectorXd y = recorder->reference(c) + e;
      run.response.push_back(ComputeResponse(recorder->time(), y, recorder->reference(c), s.window,
                                             s.requirements.settling_band,
                                             s.requirements.max_error_after_s));
    }
  }
  if (!effort) return run;
  const auto& shape = truth.shape();
  for (int j = 0; j < truth.num_inputs(); ++j) {
    run.effort.push_back(ComputeInputEffort(recorder->time(), recorder->input(j),
                                            recorder->command_min(j), recorder->command_max(j),
                                            shape.input_lower[j],
                                            shape.input_upper[j], s.window));
  }
  return run;
}

std::vector<double> RobustObjective::AggregateWeights(const std::vector<double>& scores) const {
  const std::size_t count = scores.size();
  std::vector<double> w(count, 0.0);
  if (options_.aggregation == Aggregation::kMean) {
    std::fill(w.begin(), w.end(), 1.0 / static_cast<double>(count));
    return w;
  }
  // Indices by decreasing score; ties broken by index, so the weights are deterministic.
  std::vector<std::size_t> order(count);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return scores[a] > scores[b]; });
  const std::size_t tail =
      options_.aggregation == Aggregation::kWorst
          ? 1
          : std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(
                                         (1.0 - options_.cvar_level) * static_cast<double>(count) - 1e-12)));
  for (std::size_t i = 0; i < tail; ++i) w[order[i]] = 1.0 / static_cast<double>(tail);
  return w;
}

template <typename F>
void RobustObjective::VisitPenalisedLimits(const std::vector<std::vector<InputEffort>>& effort,
                                           F visit) const {
  for (std::size_t s = 0; s < scenarios_.size(); ++s) {
    for (std::size_t j = 0; j < effort[s].size(); ++j) {
      for (int which = scenarios_[s].constrained ? 0 : kCommandRange; which < kLimits; ++which) {
        const double limit = LimitOf(scenarios_[s].limits, which, j);
        visit(effort[s][j].*kEffortField[which], limit, LimitScale(which, limit));
      }
    }
  }
}

template <typename F>
void RobustObjective::VisitRequirements(const std::vector<std::vector<ResponseMetrics>>& response,
                                        F visit) const {
  for (std::size_t s = 0; s < scenarios_.size(); ++s) {
    const Requirements& q = scenarios_[s].requirements;
    if (!q.any()) continue;
    const double limit[4] = {q.overshoot, q.settling_time_s, q.max_error, q.final_error};
    for (std::size_t c = 0; c < response[s].size(); ++c) {
      const ResponseMetrics& m = response[s][c];
      const double value[4] = {m.overshoot, m.settling_time_s, m.max_error, m.final_error};
      for (int k = 0; k < 4; ++k) {
        // Scale: the limit itself (a zero limit: 1 % of the step for overshoot, else 1 unit).
        const double scale = limit[k] > 0 ? limit[k] : k == 0 ? 0.01 : 1.0;
        const bool active = std::isfinite(limit[k]) && std::isfinite(value[k]);
        visit(s, c, k, value[k], limit[k], scale, active);
      }
    }
  }
}

std::vector<double> RobustObjective::PenaltyResiduals(
    const std::vector<std::vector<InputEffort>>& effort) const {
  // p = weight * max(0, value - limit) / LimitScale; no limit (NaN) gives 0.
  std::vector<double> p;
  VisitPenalisedLimits(effort, [&](double value, double limit, double scale) {
    p.push_back(std::isfinite(limit) ? options_.constraint_weight * std::max(0.0, value - limit) / scale
                                     : 0.0);
  });
  return p;
}

std::vector<LimitBreak> RobustObjective::Breaks(
    const std::vector<std::vector<InputEffort>>& effort) const {
  std::vector<LimitBreak> breaks;
  const auto names = EffortLimitNames();
  for (std::size_t s = 0; s < scenarios_.size(); ++s) {
    for (std::size_t j = 0; j < effort[s].size(); ++j) {
      for (int which = 0; which < kLimits; ++which) {
        const double limit = LimitOf(scenarios_[s].limits, which, j);
        const double value = effort[s][j].*kEffortField[which];
        const double scale = LimitScale(which, limit);
        if (std::isfinite(limit) && value > limit + options_.limit_tolerance * scale) {
          LimitBreak b{static_cast<int>(s), static_cast<int>(j),
                       names[static_cast<std::size_t>(which)], value, limit};
          if (which == kCommandRange) b.excess = effort[s][j].command_excess;
          breaks.push_back(b);
        }
      }
    }
  }
  return breaks;
}

void RobustObjective::RequirementTerms(const std::vector<std::vector<ResponseMetrics>>& response,
                                       std::vector<double>* p,
                                       std::vector<LimitBreak>* breaks) const {
  const auto names = RequirementNames();
  VisitRequirements(response, [&](std::size_t s, std::size_t c, int k, double value, double limit,
                                  double scale, bool active) {
    p->push_back(active ? options_.constraint_weight * std::max(0.0, value - limit) / scale : 0.0);
    if (active && value > limit + options_.limit_tolerance * scale) {
      breaks->push_back({static_cast<int>(s), static_cast<int>(c),
                         names[static_cast<std::size_t>(k)], value, limit});
    }
  });
}

GainEvaluation RobustObjective::Summarise(const std::vector<ScenarioRun>& runs) const {
  // Per-member scores and RMSE are reported for every member (NaN where a run failed), so that
  // a report can show where a gain set fails; the cost is the failure penalty then.
  GainEvaluation e;
  double worst_failure = -1;
  std::vector<double> squared;
  const double nan = std::nan("");
  for (std::size_t s = 0; s < runs.size(); ++s) {
    if (!runs[s].ok) {
      // An abandoned member is no failure: it was stopped because another one failed.
      if (!runs[s].abandoned) e.failures.push_back(scenarios_[s].label + ": " + runs[s].message);
      squared.push_back(nan);
      e.scenario_score.push_back(nan);
      e.rmse.emplace_back(scenarios_[s].normalisation.size(), nan);
      if (runs[s].abandoned) continue;
      worst_failure = std::max(worst_failure, 1.0 - runs[s].fraction_reached);
      continue;
    }
    double mean_sq = 0;
    const auto& norm = scenarios_[s].normalisation;
    for (std::size_t c = 0; c < runs[s].measure.size(); ++c) {
      mean_sq += std::pow(runs[s].measure[c] / norm[c], 2);
    }
    mean_sq /= static_cast<double>(runs[s].measure.size());
    squared.push_back(mean_sq);
    e.scenario_score.push_back(std::sqrt(mean_sq));
    e.rmse.push_back(runs[s].rmse);
  }
  for (const auto& run : runs) {
    e.effort.push_back(run.effort);
    e.measure.push_back(run.measure);
    e.response.push_back(run.response);
  }
  e.breaks = Breaks(e.effort);
  // Requirements on every member that ran (a failed one has no response), also where another
  // member failed, so that a report lists what the members that ran miss.
  std::vector<double> requirement_terms;
  RequirementTerms(e.response, &requirement_terms, &e.requirement_breaks);
  const bool abandoned =
      std::any_of(runs.begin(), runs.end(), [](const ScenarioRun& r) { return r.abandoned; });
  SMCTUNE_CHECK(!abandoned || !e.failures.empty());  // only a failure abandons
  if (!e.failures.empty()) {
    e.ok = false;
    e.cost = options_.failure_penalty * (1.0 + worst_failure);
    return e;
  }
  e.weights = AggregateWeights(squared);
  for (std::size_t s = 0; s < squared.size(); ++s) e.aggregate += e.weights[s] * squared[s];
  e.penalty_residuals = PenaltyResiduals(e.effort);
  e.penalty_residuals.insert(e.penalty_residuals.end(), requirement_terms.begin(),
                             requirement_terms.end());
  double raw = 0;
  for (double p : e.penalty_residuals) raw += 0.5 * p * p;
  e.penalty = CappedPenalty(raw, options_.failure_penalty);
  if (raw > 0) {  // the residuals carry the capped penalty: 0.5 ||p||^2 = e.penalty
    const double scale = std::sqrt(e.penalty / raw);
    for (double& p : e.penalty_residuals) p *= scale;
  }
  e.ok = true;
  e.cost = 0.5 * e.aggregate + e.penalty;
  return e;
}

GainEvaluation RobustObjective::Evaluate(const Gains& gains) const {
  return Summarise(RunAll(gains, false, true));
}

void RobustObjective::Count(const Eigen::VectorXd& x, double cost) {
  ++evaluations_;
  if (cost < best_cost_) {
    best_cost_ = cost;
    best_x_ = x;
  }
  if (progress_) progress_(evaluations_, best_cost_);
}

void RobustObjective::CountReplayed(long evaluations, double best_cost) {
  evaluations_ += evaluations;
  if (best_cost < best_cost_) {
    best_cost_ = best_cost;
    best_x_.resize(0);  // not recorded
  }
  if (progress_) progress_(evaluations_, best_cost_);
}

void RobustObjective::Track(const Eigen::VectorXd& x, bool ok, double cost) {
  if (frozen_ && ok && cost < lowest_cost_) {
    lowest_cost_ = cost;
    lowest_x_ = x;
  }
}

std::string RobustObjective::MemoContext() const {
  // FormatNumber is the shortest exact decimal: two different settings never print alike.
  std::string context = memo_context_ + ", " + std::string(ToString(simulation_.method)) +
                        " rel_tol " + FormatNumber(simulation_.rel_tol) + " abs_tol " +
                        FormatNumber(simulation_.abs_tol) + " newton_coef " +
                        FormatNumber(simulation_.newton_coef);
  if (simulation_.method == IntegrationMethod::kErk && simulation_.stiff_switch_steps > 0) {
    context += " stiff_switch_steps " + std::to_string(simulation_.stiff_switch_steps);
  }
  if (work_limited_ && options_.work_limit_factor > 0) {
    // The reference gains are not named: within one tuning each controller's objective on a
    // tuning set has one (its start; the adversarial and Pareto re-tunings build objectives of
    // their own, with memos only where their contexts differ by the set's size).
    context += " work_limit_factor " + FormatNumber(options_.work_limit_factor);
  }
  if (RetryMethod() != IntegrationMethod::kAuto) {
    context += " retry " + std::string(ToString(RetryMethod()));
  }
  return context;
}

double RobustObjective::Cost(const Eigen::VectorXd& x) {
  if (memo_ != nullptr) {
    MemoCost known;
    if (memo_->FindCost(MemoContext(), x, &known)) {
      Count(x, known.cost);
      Track(x, known.ok, known.cost);
      return known.cost;
    }
  }
  // The members whose effort the cost does not penalise are run without it (their breaks are
  // reported by Evaluate); the cost is the same.
  // Beside a failed member the others' runs are abandoned once they cannot change the failure
  // penalty (RunAll: may_abandon), which is the cost there.
  const GainEvaluation e = Summarise(RunAll(Decode(x), false, false, true));
  if (memo_ != nullptr) memo_->RecordCost(MemoContext(), x, e);  // (a stop never cuts one short)
  Count(x, e.cost);
  Track(x, e.ok, e.cost);
  return e.cost;
}

bool RobustObjective::ConstrainedForm(const Eigen::VectorXd& x, std::vector<double>* terms,
                                      std::vector<double>* constraints, double* cost) {
  const GainEvaluation e = Summarise(RunAll(Decode(x), false, false, true));
  Count(x, e.cost);
  Track(x, e.ok, e.cost);
  *cost = e.cost;
  if (!e.ok) return false;
  // cost = 0.5 A + penalty, with A = max_s J_s^2 (worst) or the mean / CVaR of the J_s^2 (one
  // term: their epigraph is not a plain maximum).
  terms->clear();
  if (options_.aggregation == Aggregation::kWorst) {
    for (const double j : e.scenario_score) terms->push_back(j * j);
  } else {
    terms->push_back(e.aggregate);
  }
  // Every limit the penalty hinges on, as (value - limit) / scale (<= 0: met), one slot per
  // finite limit whatever the point (COBYLA needs a fixed count). Where the penalty counts a
  // value as met (NaN effort, a requirement whose value is undefined, e.g. the overshoot of a
  // zero step), the slot says met (-1); an infinite excess is capped at 1e3.
  constraints->clear();
  const auto slot = [](double c) { return std::isnan(c) ? -1.0 : std::min(c, 1e3); };
  VisitPenalisedLimits(e.effort, [&](double value, double limit, double scale) {
    if (std::isfinite(limit)) constraints->push_back(slot((value - limit) / scale));
  });
  VisitRequirements(e.response, [&](std::size_t, std::size_t, int, double value, double limit,
                                    double scale, bool active) {
    if (std::isfinite(limit)) constraints->push_back(active ? slot((value - limit) / scale) : -1.0);
  });
  return true;
}

double RobustObjective::FreezeWeights(const Eigen::VectorXd& x) {
  const GainEvaluation e = Evaluate(Decode(x));
  Count(x, e.cost);
  if (e.ok) frozen_weights_ = e.weights;
  frozen_ = true;
  lowest_cost_ = HUGE_VAL;
  Track(x, e.ok, e.cost);
  return e.cost;
}

bool RobustObjective::LowestSinceFreeze(Eigen::VectorXd* x, double* cost) const {
  if (!(lowest_cost_ < HUGE_VAL)) return false;
  *x = lowest_x_;
  *cost = lowest_cost_;
  return true;
}

void RobustObjective::set_simulation(const SimulationOptions& simulation) {
  const bool same_grid = simulation.output_interval_s == simulation_.output_interval_s;
  simulation_ = simulation;
  if (!same_grid) TabulateReferences();
  prefetched_.clear();  // simulated at the previous settings
  last_residuals_.reset();
  if (work_limited_) MeasureWorkLimits(simulation_);
}

void RobustObjective::set_work_reference(const Gains& reference) {
  SMCTUNE_CHECK(reference.size() == num_parameters());
  work_limited_ = true;
  work_reference_ = reference;
  work_limits_.clear();
  MeasureWorkLimits(simulation_);
}

IntegrationMethod RobustObjective::RetryMethod() const {
  if (!work_limited_ || !options_.retry_other_method) return IntegrationMethod::kAuto;
  if (simulation_.method == IntegrationMethod::kAdams) return IntegrationMethod::kBdf;
  if (simulation_.method == IntegrationMethod::kBdf) return IntegrationMethod::kAdams;
  return IntegrationMethod::kAuto;
}

void RobustObjective::RecordRun(bool ok, bool abandoned, double seconds) const {
  const std::string settings =
      std::string(ToString(simulation_.method)) + " at rel_tol " + FormatNumber(simulation_.rel_tol);
  std::lock_guard<std::mutex> lock(runs_->mutex);
  auto& table = runs_->settings;
  auto it = std::find_if(table.begin(), table.end(),
                         [&](const RunStatistics& r) { return r.settings == settings; });
  if (it == table.end()) it = table.insert(table.end(), RunStatistics{settings});
  if (ok) {
    ++it->ok;
    it->ok_s += seconds;
  } else if (abandoned) {
    ++it->abandoned;
    it->abandoned_s += seconds;
  } else {
    ++it->failed;
    it->failed_s += seconds;
    it->failed_max_s = std::max(it->failed_max_s, seconds);
  }
}

std::vector<RunStatistics> RobustObjective::run_statistics() const {
  std::lock_guard<std::mutex> lock(runs_->mutex);
  return runs_->settings;
}

std::string RobustObjective::WorkKey(const SimulationOptions& o) const {
  // Everything a run's step count depends on besides the gains and the member.
  return std::string(ToString(o.method)) + " " + FormatNumber(o.rel_tol) + " " +
         FormatNumber(o.abs_tol) + " " + FormatNumber(o.newton_coef) + " " +
         FormatNumber(o.max_step_s) + " " + std::to_string(o.max_num_steps) + " " +
         std::to_string(o.stiff_switch_steps) + " " + FormatNumber(o.control_period_s) + " " +
         FormatNumber(o.output_interval_s) + " " + FormatNumber(o.divergence_bound);
}

namespace {
class NoSink final : public OutputSink {
 public:
  bool ReadsLaw() const override { return false; }
  void Record(const OutputSample&) override {}
};
}  // namespace

void RobustObjective::MeasureWorkLimits(const SimulationOptions& options) {
  std::vector<IntegrationMethod> methods = {options.method};
  if (RetryMethod() != IntegrationMethod::kAuto) methods.push_back(RetryMethod());
  for (const IntegrationMethod method : methods) {
    SimulationOptions o = options;
    o.method = method;
    const std::string key = WorkKey(o);
    if (work_limits_.count(key) > 0) continue;
    std::vector<long> limits(scenarios_.size(), o.max_num_steps);
    if (options_.work_limit_factor > 0) {
      // The reference's runs take as many steps whether or not a sink reads the law (simulate.h).
      ParallelFor(static_cast<int>(scenarios_.size()), options_.threads, [&](int k) {
        const auto i = static_cast<std::size_t>(k);
        const TuningScenario& s = scenarios_[i];
        NoSink sink;
        const SimulationResult r = Simulate(*s.plants.truth, *s.plants.nominal, controller_,
                                            work_reference_, member_scenarios_[i], o, sink);
        if (!r.ok()) return;  // nothing to measure against: max_num_steps
        const double limit =
            std::ceil(options_.work_limit_factor * static_cast<double>(r.stats.steps));
        limits[i] = static_cast<long>(std::min(std::max(limit, static_cast<double>(kMinWorkLimit)),
                                               static_cast<double>(o.max_num_steps)));
      });
    }
    work_limits_[key] = std::move(limits);
  }
  // The current settings' limits, looked up once here rather than at every run (map nodes stay
  // where they are).
  SimulationOptions o = options;
  limits_ = &work_limits_.at(WorkKey(o));
  o.method = RetryMethod();
  retry_limits_ = RetryMethod() != IntegrationMethod::kAuto ? &work_limits_.at(WorkKey(o)) : nullptr;
}

long RobustObjective::work_limit(std::size_t member) const {
  return work_limit(member, simulation_.method);
}

long RobustObjective::work_limit(std::size_t member, IntegrationMethod method) const {
  if (!work_limited_) return simulation_.max_num_steps;
  const std::vector<long>* limits = method == simulation_.method ? limits_ : retry_limits_;
  SMCTUNE_CHECK(limits != nullptr && (method == simulation_.method || method == RetryMethod()));
  return (*limits)[member];
}

std::size_t RobustObjective::prefetched() const { return prefetched_.size(); }

namespace {

// The same x to the bit (a point's runs are a function of it alone).
bool SamePoint(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() && SameBits(a.data(), b.data(), static_cast<std::size_t>(a.size()));
}

}  // namespace

void RobustObjective::PrefetchResiduals(const std::vector<Eigen::VectorXd>& xs) {
  prefetched_.clear();
  if (options_.threads <= 1 || xs.empty()) return;
  const std::size_t members = scenarios_.size();
  std::vector<Gains> gains;
  std::vector<std::size_t> to_run;  // the points whose runs are not at hand
  for (const auto& x : xs) {
    if (last_residuals_ && SamePoint(last_residuals_->x, x)) {
      prefetched_.push_back(std::move(*last_residuals_));
      last_residuals_.reset();
      continue;
    }
    to_run.push_back(prefetched_.size());
    gains.push_back(Decode(x));
    prefetched_.push_back({x, std::vector<ScenarioRun>(members)});
  }
  // Every point's run of the costliest member first, then the next member's.
  const std::vector<std::size_t> order = CostliestFirst();
  const std::size_t points = to_run.size();
  if (points == 0) return;
  try {
    ParallelFor(static_cast<int>(points * members), options_.threads, [&](int k) {
      const std::size_t point = static_cast<std::size_t>(k) % points;
      const std::size_t member = order[static_cast<std::size_t>(k) / points];
      prefetched_[to_run[point]].runs[member] = RunMember(gains[point], member, true, true);
    });
  } catch (...) {
    prefetched_.clear();  // runs left unmade must never be read as results
    throw;
  }
}

bool RobustObjective::Residuals(const Eigen::VectorXd& x, Eigen::VectorXd* r) {
  // A prefetched point, or the last call's, is the same x to the bit.
  std::vector<ScenarioRun> runs;
  const auto found = std::find_if(prefetched_.begin(), prefetched_.end(),
                                  [&x](const PrefetchedPoint& p) { return SamePoint(p.x, x); });
  if (found != prefetched_.end()) {
    runs = std::move(found->runs);
    prefetched_.erase(found);
  } else if (last_residuals_ && SamePoint(last_residuals_->x, x)) {
    runs = std::move(last_residuals_->runs);
  } else {
    runs = RunAll(Decode(x), true, true);
  }
  // Kept for the next call, whichever way this one returns (moved, not copied).
  const auto keep = [&] {
    last_residuals_ = std::make_unique<PrefetchedPoint>(PrefetchedPoint{x, std::move(runs)});
  };
  const GainEvaluation e = Summarise(runs);
  Count(x, e.cost);
  Track(x, e.ok, e.cost);
  if (!e.ok) {
    keep();
    return false;
  }
  r->resize(num_residuals_);
  Eigen::Index at = 0;
  for (std::size_t s = 0; s < runs.size(); ++s) {
    const auto& errors = runs[s].errors;
    const auto& norm = scenarios_[s].normalisation;
    if (options_.measure != ErrorMeasure::kRmse) {
      const double scale = std::sqrt(frozen_weights_[s] / static_cast<double>(errors.cols()));
      for (std::size_t c = 0; c < runs[s].measure.size(); ++c) {
        (*r)[at++] = scale * runs[s].measure[c] / norm[c];
      }
      continue;
    }
    const double scale =
        std::sqrt(frozen_weights_[s] / static_cast<double>(errors.rows() * errors.cols()));
    for (Eigen::Index c = 0; c < errors.cols(); ++c) {
      r->segment(at, errors.rows()) = errors.col(c) * (scale / norm[static_cast<std::size_t>(c)]);
      at += errors.rows();
    }
  }
  for (double p : e.penalty_residuals) (*r)[at++] = p;
  SMCTUNE_CHECK(at == num_residuals_);
  keep();
  return true;
}

bool RobustObjective::StopRequested() const { return stop_ != nullptr && stop_->load(); }

}  // namespace smctune
