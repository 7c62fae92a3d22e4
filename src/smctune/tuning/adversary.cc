#include "smctune/tuning/adversary.h"

#include <algorithm>
#include <cmath>
#include <mutex>

#include "smctune/core/parallel.h"
#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/search_space.h"
#include "smctune/tuning/tuning_problem.h"

namespace smctune {
namespace {

// The score of a member's error measures against a fixed normalisation.
double ScoreAgainst(const std::vector<double>& measure, const std::vector<double>& norm) {
  if (measure.empty()) return std::nan("");
  double mean_sq = 0;
  for (std::size_t c = 0; c < measure.size(); ++c) mean_sq += std::pow(measure[c] / norm[c], 2);
  return std::sqrt(mean_sq / static_cast<double>(measure.size()));
}


// The member of `scenario` at (truth, settings), normalised by `normalisation` (the scenario's
// nominal member's), with the absolute effort limits and, if `published_limits`, also those
// relative to the published INTSMC gains (one more simulation: their effort on this member),
// constrained.
TuningScenario MemberAt(const TuningProblem& problem, const std::string& scenario,
                        const std::vector<double>& normalisation, const ParamValues& truth,
                        const ParamValues& settings, bool published_limits) {
  TuningScenario m = MakeTuningMember(problem, scenario,
                                      AdversarialLabel(problem, scenario, truth, settings), truth,
                                      settings);
  m.normalisation = normalisation;
  m.constrained = true;
  const int inputs = m.plants.truth->num_inputs();
  m.limits = MemberLimits(problem, inputs, nullptr);
  if (published_limits && HasPublishedLimits(problem)) {
    const auto intsmc = MakeTuningController(problem, "intsmc");
    RobustObjectiveOptions options = problem.objective;
    options.threads = 1;
    std::vector<TuningScenario> one;
    one.push_back(MakeTuningMember(problem, scenario, m.label, truth, settings));
    const GainEvaluation published =
        RobustObjective(*intsmc, one, SearchSpace(*intsmc, problem), problem.simulation, options)
            .Evaluate(PresetGains(*problem.plant, *intsmc));
    if (published.ok) m.limits = MemberLimits(problem, inputs, &published.effort.front());
  }
  return m;
}

// f(p) over the box of one scenario for one gain set; NLopt minimises -f. The probes carry the
// absolute effort limits only (a limit relative to the published gains would need their run at
// every probe); the point found is then checked against every limit.
class AdversaryObjective final : public LeastSquaresObjective {
 public:
  struct Probe {
    ParamValues truth, settings;
    GainEvaluation evaluation;
    double objective = 0;
  };

  AdversaryObjective(const TuningProblem& problem, const TuningScenario& nominal,
                     std::vector<BoxDimension> box, const Controller& controller,
                     const Gains& gains, const std::atomic<bool>* stop)
      : problem_(problem),
        nominal_(nominal),
        box_(std::move(box)),
        controller_(controller),
        gains_(gains),
        base_truth_(NominalTruth(problem)),
        base_settings_(
            DefaultValues(problem.plant->FindScenario(nominal.scenario.name, "scenario.names").params)),
        stop_(stop) {
    options_ = problem.objective;
    options_.threads = 1;
  }

  int num_parameters() const override { return static_cast<int>(box_.size()); }
  int num_residuals() const override { return 1; }
  Eigen::VectorXd lower_bounds() const override { return Bound(false); }
  Eigen::VectorXd upper_bounds() const override { return Bound(true); }
  double Cost(const Eigen::VectorXd& x) override { return -Evaluate(x).objective; }
  bool Residuals(const Eigen::VectorXd&, Eigen::VectorXd*) override { return false; }
  bool StopRequested() const override { return stop_ != nullptr && stop_->load(); }

  Probe Evaluate(const Eigen::VectorXd& x, bool published_limits = false) const {
    Probe p;
    p.truth = base_truth_;
    p.settings = base_settings_;
    for (std::size_t i = 0; i < box_.size(); ++i) {
      const double v = std::clamp(x[static_cast<Eigen::Index>(i)], box_[i].lower, box_[i].upper);
      (box_[i].setting ? p.settings : p.truth)[box_[i].name] = v;
    }
    std::vector<TuningScenario> one;
    one.push_back(MemberAt(problem_, nominal_.scenario.name, nominal_.normalisation, p.truth,
                           p.settings, published_limits));
    RobustObjective objective(controller_, one, SearchSpace(controller_, problem_),
                              problem_.simulation, options_);
    p.evaluation = objective.Evaluate(gains_);
    // cost = 0.5 f where the run succeeded, the failure penalty (larger than any f) where not.
    p.objective = p.evaluation.ok ? 2 * p.evaluation.cost : p.evaluation.cost;
    return p;
  }

  // A tuning member's point in box coordinates (clamped into the box).
  Eigen::VectorXd PointOf(const TuningScenario& m) const {
    Eigen::VectorXd x(num_parameters());
    for (std::size_t i = 0; i < box_.size(); ++i) {
      const auto& values = box_[i].setting ? m.settings : m.truth;
      const auto it = values.find(box_[i].name);
      const double v = it != values.end() ? it->second : 0.5 * (box_[i].lower + box_[i].upper);
      x[static_cast<Eigen::Index>(i)] = std::clamp(v, box_[i].lower, box_[i].upper);
    }
    return x;
  }

 private:
  Eigen::VectorXd Bound(bool upper) const {
    Eigen::VectorXd v(num_parameters());
    for (std::size_t i = 0; i < box_.size(); ++i) {
      v[static_cast<Eigen::Index>(i)] = upper ? box_[i].upper : box_[i].lower;
    }
    return v;
  }

  const TuningProblem& problem_;
  const TuningScenario& nominal_;
  std::vector<BoxDimension> box_;
  const Controller& controller_;
  const Gains& gains_;
  ParamValues base_truth_;
  ParamValues base_settings_;  // the scenario's own values
  RobustObjectiveOptions options_;
  const std::atomic<bool>* stop_;
};

AdversaryFinding SearchOne(const TuningProblem& problem, const AdversarialOptions& options,
                           const std::vector<TuningScenario>& tuning, const AdversaryJob& job,
                           const std::string& scenario, const std::atomic<bool>* stop) {
  AdversaryFinding f;
  f.gain_set = job.gain_set;
  f.scenario = scenario;
  const auto members = MembersOf(tuning, scenario);
  const TuningScenario* nominal = nullptr;
  for (std::size_t m : members) {
    if (tuning[m].nominal) nominal = &tuning[m];
  }
  SMCTUNE_CHECK(nominal != nullptr);
  // The gain set's worst tuning member of the scenario, in the adversary's score.
  std::size_t worst = members.front();
  f.tuning_worst = -1;
  for (std::size_t m : members) {
    double s = ScoreAgainst(job.evaluation->measure[m], nominal->normalisation);
    if (std::isnan(s)) s = HUGE_VAL;  // failed there
    if (s > f.tuning_worst) {
      f.tuning_worst = s;
      worst = m;
    }
  }
  f.tuning_worst_member = tuning[worst].label;
  const auto box = AdversarialBox(problem, scenario);
  for (const auto& d : box) f.box.push_back(d.name);
  AdversaryObjective objective(problem, *nominal, box, *job.controller, job.gains, stop);
  const Eigen::VectorXd start = objective.PointOf(tuning[worst]);
  AdversaryObjective::Probe best = objective.Evaluate(start);
  f.evaluations = 1;
  f.status = "box has no dimension";
  if (!box.empty()) {
    const GlobalSearchResult search = RunGlobalSearch(objective, start, options.search);
    f.evaluations += search.evaluations;
    f.status = search.status;
    AdversaryObjective::Probe found = objective.Evaluate(search.x);
    ++f.evaluations;
    if (found.objective > best.objective) best = std::move(found);
  }
  // The point found, against every limit (the published gains' effort there included).
  Eigen::VectorXd point(static_cast<Eigen::Index>(box.size()));
  for (std::size_t i = 0; i < box.size(); ++i) {
    point[static_cast<Eigen::Index>(i)] = box[i].setting ? best.settings.at(box[i].name)
                                                         : best.truth.at(box[i].name);
  }
  best = objective.Evaluate(point, true);
  ++f.evaluations;
  f.truth = best.truth;
  f.settings = best.settings;
  f.objective = best.objective;
  const GainEvaluation& e = best.evaluation;
  if (e.ok) {
    f.rmse = e.rmse.front();
    f.score = e.scenario_score.front();
    f.breaks = e.breaks;
  } else {
    f.rmse.assign(nominal->normalisation.size(), std::nan(""));
    f.score = std::nan("");
    f.failure = e.failures.front();
  }
  f.flagged = !e.ok || !f.breaks.empty() ||
              (std::isfinite(f.tuning_worst) && f.score > f.tuning_worst * (1 + options.tolerance));
  return f;
}

}  // namespace

std::vector<BoxDimension> AdversarialBox(const TuningProblem& problem, const std::string& scenario) {
  std::vector<BoxDimension> box;
  std::map<std::string, std::pair<double, double>> truth = problem.uncertainty;
  for (const auto& [name, range] : problem.held_out.truth) {
    auto it = truth.find(name);
    if (it == truth.end()) {
      truth.emplace(name, range);
    } else {
      it->second = {std::min(it->second.first, range.first), std::max(it->second.second, range.second)};
    }
  }
  for (const auto& [name, range] : truth) {
    if (range.first < range.second) box.push_back({name, false, range.first, range.second});
  }
  const auto settings = problem.held_out.settings.find(scenario);
  if (settings != problem.held_out.settings.end()) {
    for (const auto& [name, range] : settings->second) {
      if (range.first < range.second) box.push_back({name, true, range.first, range.second});
    }
  }
  return box;
}

std::string AdversarialPoint(const TuningProblem& problem, const std::string& scenario,
                             const ParamValues& truth, const ParamValues& settings) {
  std::string point;
  for (const auto& d : AdversarialBox(problem, scenario)) {
    const ParamValues& values = d.setting ? settings : truth;
    const auto it = values.find(d.name);
    const double v = it != values.end()
                         ? it->second
                         : Get(DefaultValues(d.setting ? problem.plant->FindScenario(
                                                             scenario, "scenario.names").params
                                                       : problem.plant->truth),
                               d.name);
    point += (point.empty() ? "" : ", ") + ValueText(problem, scenario, d.name, v);
  }
  return point;
}

std::string AdversarialLabel(const TuningProblem& problem, const std::string& scenario,
                             const ParamValues& truth, const ParamValues& settings) {
  const std::string point = AdversarialPoint(problem, scenario, truth, settings);
  return scenario + ", adversarial" + (point.empty() ? "" : ": " + point);
}

TuningScenario WorstCaseMember(const TuningProblem& problem, const AdversaryFinding& finding,
                               const std::vector<double>& normalisation) {
  return MemberAt(problem, finding.scenario, normalisation, finding.truth, finding.settings, true);
}

std::vector<AdversaryFinding> FindWorstCases(const TuningProblem& problem,
                                             const AdversarialOptions& options,
                                             const std::vector<TuningScenario>& tuning,
                                             const std::vector<AdversaryJob>& jobs, int threads,
                                             const std::atomic<bool>* stop,
                                             const std::function<void(long)>& searched) {
  const auto& names = problem.scenario_names;
  std::vector<AdversaryFinding> findings(jobs.size() * names.size());
  std::vector<std::string> errors(findings.size());
  std::mutex progress;
  long done = 0;
  ParallelFor(static_cast<int>(findings.size()), threads, [&](int k) {
    const auto i = static_cast<std::size_t>(k);
    try {
      findings[i] = SearchOne(problem, options, tuning, jobs[i / names.size()],
                              names[i % names.size()], stop);
    } catch (const std::exception& e) {
      errors[i] = e.what();
    }
    if (searched) {
      std::lock_guard<std::mutex> lock(progress);
      searched(++done);
    }
  });
  for (const auto& e : errors) {
    if (!e.empty()) throw std::runtime_error("adversarial check: " + e);
  }
  return findings;
}

TuningScenario AdversarialMember(const TuningProblem& problem,
                                 const std::vector<TuningScenario>& tuning,
                                 const AdversaryFinding& finding, int round) {
  const TuningScenario* nominal = nullptr;
  for (const auto& m : tuning) {
    if (m.nominal && m.scenario.name == finding.scenario) nominal = &m;
  }
  SMCTUNE_CHECK(nominal != nullptr);
  TuningScenario m = WorstCaseMember(problem, finding, nominal->normalisation);
  m.constrained = problem.constraints_on == ConstraintScope::kAll || !finding.breaks.empty();
  m.origin = "adversarial round " + std::to_string(round) + " (" + finding.gain_set + ")";
  return m;
}

}  // namespace smctune
