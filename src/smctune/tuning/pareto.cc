#include "smctune/tuning/pareto.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "smctune/optim/local_refine.h"
#include "smctune/tuning/search_space.h"
#include "smctune/tuning/tune.h"

namespace smctune {

namespace {

// The measures are the first three effort limits (EffortLimitNames() order, as the enum).
double InputEffort::*EffortField(EffortMeasure m) { return EffortMember(static_cast<int>(m)); }
std::vector<double> EffortLimits::*LimitField(EffortMeasure m) {
  return LimitMember(static_cast<int>(m));
}

// Reference values [member][input] of the measure (NaN where not positive: no limit there).
using EffortReference = std::vector<std::vector<double>>;
EffortReference ReferenceOf(const GainEvaluation& e, EffortMeasure measure) {
  EffortReference r(e.effort.size());
  for (std::size_t s = 0; s < e.effort.size(); ++s) {
    for (const auto& u : e.effort[s]) {
      const double v = u.*EffortField(measure);
      r[s].push_back(v > 0 ? v : std::nan(""));
    }
  }
  return r;
}

// max over members and inputs of measure / reference (NaN if no member has both).
double EffortRatio(const GainEvaluation& e, const EffortReference& reference, EffortMeasure measure) {
  double worst = std::nan("");
  for (std::size_t s = 0; s < e.effort.size() && s < reference.size(); ++s) {
    for (std::size_t j = 0; j < e.effort[s].size() && j < reference[s].size(); ++j) {
      const double ratio = e.effort[s][j].*EffortField(measure) / reference[s][j];
      if (std::isfinite(ratio) && !(ratio <= worst)) worst = ratio;
    }
  }
  return worst;
}

// The sweep's limits on the members, and the problem's back when it ends.
class SweepLimits {
 public:
  explicit SweepLimits(std::vector<TuningScenario>& members) : members_(members) {
    for (const auto& m : members) saved_.push_back({m.limits, m.constrained});
  }
  ~SweepLimits() {
    for (std::size_t s = 0; s < members_.size(); ++s) {
      members_[s].limits = saved_[s].first;
      members_[s].constrained = saved_[s].second;
    }
  }
  SweepLimits(const SweepLimits&) = delete;
  SweepLimits& operator=(const SweepLimits&) = delete;

  // On every member: the measure at factor x reference, the command range as configured.
  void Set(EffortMeasure measure, double factor, const EffortReference& reference) {
    for (std::size_t s = 0; s < members_.size(); ++s) {
      EffortLimits limits;
      limits.command_range = saved_[s].first.command_range;
      auto& bound = limits.*LimitField(measure);
      for (double r : s < reference.size() ? reference[s] : std::vector<double>{}) {
        bound.push_back(factor * r);
      }
      members_[s].limits = std::move(limits);
      members_[s].constrained = true;
    }
  }

 private:
  std::vector<TuningScenario>& members_;
  std::vector<std::pair<EffortLimits, bool>> saved_;
};

ParetoPoint Point(const std::string& controller, const Gains& gains, const GainEvaluation& e,
                  const EffortReference& reference, EffortMeasure measure) {
  ParetoPoint p;
  p.controller = controller;
  p.gains = gains;
  p.ok = e.ok;
  p.cost = e.cost;
  p.effort = EffortRatio(e, reference, measure);
  p.worst_score = e.scenario_score.empty()
                      ? std::nan("")
                      : *std::max_element(e.scenario_score.begin(), e.scenario_score.end());
  for (const auto& member : e.rmse) {
    p.worst_rmse.resize(std::max(p.worst_rmse.size(), member.size()), 0.0);
    for (std::size_t c = 0; c < member.size(); ++c) {
      p.worst_rmse[c] = std::max(p.worst_rmse[c], member[c]);
    }
  }
  return p;
}

// A point is dominated by another of the same controller that is within its limit, has no more
// effort and no higher worst score, one of them strictly lower.
void MarkDominated(ParetoFront* front) {
  for (auto& p : front->points) {
    p.dominated = false;
    for (const auto& q : front->points) {
      if (&p == &q || q.controller != p.controller || !q.ok || !q.within_limit) continue;
      const bool no_worse = q.effort <= p.effort && q.worst_score <= p.worst_score;
      const bool better = q.effort < p.effort || q.worst_score < p.worst_score;
      if (no_worse && better) p.dominated = true;
    }
  }
}

}  // namespace


ParetoFront TraceParetoFront(const TuningProblem& problem, const TuningOptions& options,
                             std::vector<TuningScenario>& members,
                             const GainEvaluation& published_intsmc,
                             const std::vector<GainSetResult>& sets,
                             const std::atomic<bool>* stop, TuningObserver* observer) {
  const ParetoOptions& po = options.pareto;
  ParetoFront front;
  front.measure = po.measure;
  front.reference = published_intsmc.ok ? "published_intsmc" : "the tuned set of each controller";
  RobustObjectiveOptions objective_options = problem.objective;
  objective_options.threads = options.threads;
  const SimulationOptions tight = options.LocalSimulation(problem.simulation);
  std::vector<double> factors = po.factors;
  std::sort(factors.begin(), factors.end(), std::greater<double>());
  const auto stopped = [&] { return stop != nullptr && stop->load(); };
  SweepLimits limits(members);
  for (const auto& tuned : sets) {
    if (!tuned.tuned || stopped()) continue;
    // The controller's own local stage (its [search.<controller>] keys), with the sweep's
    // iterations.
    LocalRefineOptions local = options.For(tuned.controller).local;
    local.max_iterations = po.max_iterations;
    const auto controller = MakeTuningController(problem, tuned.controller);
    const auto space = SearchSpace(*controller, problem);
    const EffortReference reference =
        ReferenceOf(published_intsmc.ok ? published_intsmc : tuned.evaluation, po.measure);
    // The published set of this controller: a point without a limit.
    for (const auto& g : sets) {
      if (g.tuned || g.controller != tuned.controller) continue;
      ParetoPoint p = Point(g.controller, g.gains, g.evaluation, reference, po.measure);
      p.gain_set = g.name;
      p.cost = 0;
      p.within_limit = true;
      p.accuracy = g.accuracy;
      front.points.push_back(std::move(p));
    }
    // The tuned set is a point of the front at its own effort (its limits include this one).
    ParetoPoint at_tuned =
        Point(tuned.controller, tuned.gains, tuned.evaluation, reference, po.measure);
    at_tuned.gain_set = tuned.name;
    at_tuned.factor = at_tuned.effort;
    at_tuned.within_limit = true;
    at_tuned.accuracy = tuned.accuracy;
    const double tuned_effort = at_tuned.effort;
    front.points.push_back(std::move(at_tuned));
    // Two branches from the tuned set, each point warm-started from its neighbour: looser limits
    // ascending, tighter ones descending. A point starts from its neighbour's gains or the tuned
    // ones, whichever costs less under its own limit.
    std::vector<double> looser, tighter;
    for (double f : factors) (f >= tuned_effort ? looser : tighter).push_back(f);
    std::reverse(looser.begin(), looser.end());
    const std::size_t num_points = looser.size() + tighter.size();
    std::size_t point = 0;
    for (const auto* branch : {&looser, &tighter}) {
      Eigen::VectorXd neighbour;
      for (std::size_t k = 0; k < branch->size(); ++k) {
        const double factor = (*branch)[k];
        if (stopped()) break;
        limits.Set(po.measure, factor, reference);
        RobustObjective objective(*controller, members, space, tight, objective_options);
        objective.set_stop_flag(stop);
        objective.set_work_reference(tuned.gains);
        if (observer != nullptr) {
          // Its evaluations: the two starts compared, Ceres' worst case, the final evaluation.
          observer->OnStageStart(tuned.controller, TuningStage::kPareto,
                                 "point " + std::to_string(++point) + " of " +
                                     std::to_string(num_points) + ", " +
                                     std::string(ToString(po.measure)) + " <= " +
                                     FormatNumber(factor) + " x " + front.reference,
                                 3 + LocalRefineEvaluationBound(objective.num_parameters(), local));
          objective.set_progress(
              [observer](long done, double best) { observer->OnEvaluation(done, best); });
        }
        Eigen::VectorXd x = objective.Encode(tuned.gains);
        if (neighbour.size() > 0) {
          const double from_tuned = objective.Cost(x);
          if (objective.Cost(neighbour) < from_tuned) x = neighbour;
        }
        const LocalRefineResult refined = RunLocalRefine(objective, x, local);
        if (refined.accepted) x = refined.x;
        neighbour = x;
        objective.set_simulation(problem.simulation);
        const Gains gains = objective.Decode(x);
        const GainEvaluation e = objective.Evaluate(gains);
        ParetoPoint p = Point(tuned.controller, gains, e, reference, po.measure);
        p.factor = factor;
        p.evaluations = objective.evaluations() + 1;
        p.within_limit = e.ok && p.effort <= factor * (1 + problem.objective.limit_tolerance);
        if (options.accuracy_check) {
          p.accuracy = CheckEvaluationAccuracy(problem, options, *controller, members, gains, e);
        }
        if (observer != nullptr) observer->OnStageEnd();
        const bool unreached = !p.within_limit;
        const double effort = e.ok ? p.effort : std::nan("");
        front.points.push_back(std::move(p));
        // Only tighter limits: a looser one than an unreached limit is a different question. A
        // stop request is not an unreached limit (the loop ends on it without skipping).
        if (unreached && po.stop_at_unreached && branch == &tighter && !stopped()) {
          for (std::size_t rest = k + 1; rest < branch->size(); ++rest) {
            front.skipped.push_back({tuned.controller, (*branch)[rest], factor, effort});
          }
          break;
        }
      }
    }
  }
  MarkDominated(&front);
  return front;
}

}  // namespace smctune
