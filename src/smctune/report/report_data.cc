#include "smctune/report/report_data.h"

#include <algorithm>
#include <iterator>
#include <cmath>
#include <map>

#include "smctune/core/config_error.h"
#include "smctune/core/parallel.h"
#include "smctune/report/figures.h"
#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/search_space.h"

namespace smctune {
namespace {

std::string Sig(double v, int digits = 4) {
  return std::isfinite(v) ? FormatSignificant(v, digits) : std::string("—");
}

// Line styles: a controller has one colour (the INTSMC blue, the NTSMC red, the others the rest
// of the Tableau 10 palette in the order they first appear), published sets are dashed, tuned
// ones solid. `others` is the list of those other controllers seen so far.
void AssignStyle(ReportGainSet* run, std::vector<std::string>* others) {
  static const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                         "#ff7f0e", "#8c564b", "#e377c2", "#7f7f7f",
                                         "#bcbd22", "#17becf"};
  constexpr std::size_t kOthers = std::size(kPalette) - 2;
  const std::string& c = run->result->controller;
  if (c == "intsmc" || c == "ntsmc") {
    run->color = kPalette[c == "intsmc" ? 0 : 1];
  } else {
    auto it = std::find(others->begin(), others->end(), c);
    if (it == others->end()) it = others->insert(others->end(), c);
    run->color = kPalette[2 + static_cast<std::size_t>(it - others->begin()) % kOthers];
  }
  // An imported set (report --gains) dotted.
  run->dash = run->result->tuned ? 1 : run->result->name.rfind("imported_", 0) == 0 ? 3 : 2;
}

std::vector<ReportGainSet> RebuildGainSets(const TuningProblem& problem,
                                           const TuningResult& tuned) {
  std::vector<ReportGainSet> runs;
  std::vector<std::string> other_controllers;
  for (const auto& g : tuned.gain_sets) {
    ReportGainSet r;
    r.result = &g;
    r.controller = MakeTuningController(problem, g.controller);
    r.space = SearchSpace(*r.controller, problem);
    const auto& specs = r.controller->gain_specs();
    bool same = specs.size() == g.gain_names.size();
    for (std::size_t i = 0; same && i < specs.size(); ++i) same = specs[i].name == g.gain_names[i];
    if (!same) {
      throw ConfigError("gains.json: gain set " + g.name + " does not list the gains of " +
                        g.controller + " in their order (" + JoinNames(g.gain_names) + ")");
    }
    AssignStyle(&r, &other_controllers);
    runs.push_back(std::move(r));
  }
  return runs;
}

// Every gain set on the nominal (first) member of each problem scenario, in parallel.
std::vector<NominalRuns> RunNominal(const TuningProblem& problem,
                                    const std::vector<TuningScenario>& tuning,
                                    const std::vector<ReportGainSet>& sets, int threads) {
  std::vector<NominalRuns> nominal;
  for (const auto& name : problem.scenario_names) {
    NominalRuns r;
    for (const auto& m : tuning) {
      if (m.scenario.name == name) {
        r.member = &m;
        break;
      }
    }
    r.results.resize(sets.size());
    r.metrics.resize(sets.size());
    nominal.push_back(std::move(r));
  }
  ParallelFor(static_cast<int>(nominal.size() * sets.size()), threads, [&](int job) {
    auto& r = nominal[static_cast<std::size_t>(job) / sets.size()];
    const auto g = static_cast<std::size_t>(job) % sets.size();
    const auto& m = *r.member;
    r.results[g] = Simulate(*m.plants.truth, *m.plants.nominal, *sets[g].controller,
                            sets[g].result->gains, m.scenario, problem.simulation);
    r.metrics[g] = ComputeMetrics(r.results[g].trajectory, *m.plants.truth, m.window);
  });
  return nominal;
}

// The accuracy guard of the nominal tables: every gain set's run on each nominal member again at
// the reference settings, every number of its tables compared.
void CheckNominal(const TuningProblem& problem, const TuningOptions& options,
                  const std::vector<ReportGainSet>& sets, std::vector<NominalRuns>* nominal) {
  const auto references = AccuracyReferences(problem.simulation, options.accuracy_factor);
  for (auto& r : *nominal) r.accuracy.assign(sets.size(), AccuracyCheck{});
  ParallelFor(static_cast<int>(nominal->size() * sets.size()), options.threads, [&](int job) {
    auto& r = (*nominal)[static_cast<std::size_t>(job) / sets.size()];
    const auto g = static_cast<std::size_t>(job) % sets.size();
    const TuningScenario& m = *r.member;
    const Plant& plant = *m.plants.truth;
    AccuracyCheck& check = r.accuracy[g];
    check.bound = options.accuracy_bound;
    const std::string on = " on " + m.label;
    for (const auto& [label, simulation] : references) {
      const SimulationResult run = Simulate(plant, *m.plants.nominal, *sets[g].controller,
                                            sets[g].result->gains, m.scenario, simulation);
      CompareOutcome(r.results[g].ok(), run.ok(), "the run" + on, label, &check,
                     run.ok() ? r.results[g].message : run.message);
      if (!r.results[g].ok() || !run.ok()) continue;
      const TrackingMetrics reference = ComputeMetrics(run.trajectory, plant, m.window);
      const TrackingMetrics& metrics = r.metrics[g];
      for (std::size_t k = 0; k < metrics.error_rmse.size(); ++k) {
        CompareNumber(metrics.error_rmse[k], reference.error_rmse[k],
                      "RMSE of " + ErrorSignalOfColumn(plant, static_cast<int>(k)).name + on,
                      label, &check);
      }
      const auto& inputs = plant.shape().inputs;
      for (std::size_t j = 0; j < metrics.effort.size(); ++j) {
        const InputEffort &e = metrics.effort[j], &f = reference.effort[j];
        const std::string& u = inputs[j].name;
        CompareNumber(e.max_abs, f.max_abs, "max |" + u + "|" + on, label, &check);
        CompareNumber(e.rms, f.rms, "RMS " + u + on, label, &check);
        CompareNumber(e.total_variation_per_s, f.total_variation_per_s, "TV/s of " + u + on, label,
                      &check);
      }
    }
    FinishAccuracyCheck(&check);
  });
}

// The normalisation of each tuned scenario's nominal member (the published INTSMC's RMSEs).
std::map<std::string, std::vector<double>> NominalNormalisation(const TuningResult& tuned) {
  std::map<std::string, std::vector<double>> normalisation;
  for (const auto& m : tuned.members) {
    if (m.nominal) normalisation.emplace(m.scenario, m.normalisation);
  }
  return normalisation;
}

// Every gain set's evaluation on `members` (scores, limits), with the accuracy guard of each if
// it is on; `step` names the report step told to `progress` as each set finishes.
void EvaluateEverySet(const TuningProblem& problem, const TuningOptions& tuning_options,
                      const std::vector<ReportGainSet>& sets,
                      const std::vector<TuningScenario>& members, const std::string& step,
                      const ReportProgress& progress, std::vector<GainEvaluation>* evaluations,
                      std::vector<AccuracyCheck>* accuracy) {
  RobustObjectiveOptions options = problem.objective;
  options.threads = tuning_options.threads;
  for (const auto& g : sets) {
    RobustObjective objective(*g.controller, members, g.space, problem.simulation, options);
    evaluations->push_back(objective.Evaluate(g.result->gains));
    if (tuning_options.accuracy_check) {
      accuracy->push_back(CheckEvaluationAccuracy(problem, tuning_options, *g.controller, members,
                                                  g.result->gains, evaluations->back()));
    }
    progress(step, static_cast<int>(evaluations->size()), static_cast<int>(sets.size()));
  }
}

// The held-out set, normalised by the published INTSMC RMSE of each scenario's nominal member,
// and every gain set's evaluation on it (no effort limits: scores only).
HeldOutResult EvaluateHeldOut(const TuningProblem& problem, const TuningOptions& tuning_options,
                              const TuningResult& tuned, const std::vector<ReportGainSet>& sets,
                              const ReportProgress& progress) {
  HeldOutResult held_out;
  held_out.members = BuildHeldOutSet(problem, NominalNormalisation(tuned));
  EvaluateEverySet(problem, tuning_options, sets, held_out.members, "held-out members", progress,
                   &held_out.evaluations, &held_out.accuracy);
  return held_out;
}

// The last adversarial round's worst cases, every gain set scored on each.
AdversarialCases EvaluateAdversarialCases(const TuningProblem& problem,
                                          const TuningOptions& tuning_options,
                                          const TuningResult& tuned,
                                          const std::vector<ReportGainSet>& sets,
                                          const ReportProgress& progress) {
  AdversarialCases cases;
  if (tuned.adversarial.empty()) return cases;
  const auto normalisation = NominalNormalisation(tuned);
  for (const auto& f : tuned.adversarial.back().findings) {
    if (normalisation.count(f.scenario) == 0) continue;  // not a tuned scenario of this result
    cases.findings.push_back(&f);
  }
  cases.members.resize(cases.findings.size());
  ParallelFor(static_cast<int>(cases.findings.size()), tuning_options.threads, [&](int k) {
    const AdversaryFinding& f = *cases.findings[static_cast<std::size_t>(k)];
    cases.members[static_cast<std::size_t>(k)] =
        WorstCaseMember(problem, f, normalisation.at(f.scenario));
  });
  EvaluateEverySet(problem, tuning_options, sets, cases.members, "adversarial cases", progress,
                   &cases.evaluations, &cases.accuracy);
  return cases;
}

}  // namespace

std::vector<std::string> WorseThanPublished(const HeldOutResult& h,
                                            const std::vector<ReportGainSet>& sets,
                                            double tolerance) {
  std::vector<std::string> flags;
  const auto worse_than = [tolerance](double a, double b) { return !(a <= b * (1 + tolerance)); };
  const std::string by =
      tolerance > 0 ? " by more than " + FormatSignificant(100 * tolerance, 2) + " %" : "";
  for (std::size_t t = 0; t < sets.size(); ++t) {
    const GainSetResult& tuned_set = *sets[t].result;
    if (!tuned_set.tuned) continue;
    for (std::size_t p = 0; p < sets.size(); ++p) {
      const GainSetResult& published = *sets[p].result;
      if (published.tuned) continue;
      // Tuning set (scores of gains.json).
      int worse = 0;
      for (std::size_t s = 0; s < tuned_set.evaluation.scenario_score.size(); ++s) {
        const double a = tuned_set.evaluation.scenario_score[s];
        const double b = published.evaluation.scenario_score[s];
        if (worse_than(a, b) && !std::isnan(b)) ++worse;
      }
      if (worse > 0) {
        flags.push_back("**" + tuned_set.name + " is worse than " + published.name + by + " on " +
                        std::to_string(worse) + " of " +
                        std::to_string(tuned_set.evaluation.scenario_score.size()) +
                        " tuning-set members.**");
      }
      // Held-out set.
      worse = 0;
      double worst_ratio = 0;
      std::string worst_case;
      for (std::size_t m = 0; m < h.members.size(); ++m) {
        const double a = h.evaluations[t].scenario_score[m];
        const double b = h.evaluations[p].scenario_score[m];
        if (std::isnan(b)) continue;  // the published set failed here
        if (worse_than(a, b)) {
          ++worse;
          const double ratio = std::isnan(a) ? HUGE_VAL : a / b;
          if (ratio > worst_ratio) {
            worst_ratio = ratio;
            worst_case = h.members[m].label;
          }
        }
      }
      if (worse > 0) {
        flags.push_back("**" + tuned_set.name + " is worse than " + published.name + by + " on " +
                        std::to_string(worse) + " of " + std::to_string(h.members.size()) +
                        " held-out cases** (largest ratio " +
                        (std::isfinite(worst_ratio) ? Sig(worst_ratio, 4) : std::string("failed")) +
                        " on " + worst_case + ", see held_out.csv).");
      }
    }
  }
  return flags;
}

Statistics Summarise(const std::vector<double>& values) {
  Statistics s;
  std::vector<double> finite;
  for (double v : values) {
    ++s.cases;
    if (std::isfinite(v)) {
      finite.push_back(v);
    } else {
      ++s.failures;
    }
  }
  if (finite.empty()) return s;
  double sum = 0;
  for (double v : finite) sum += v;
  s.mean = sum / static_cast<double>(finite.size());
  s.p95 = Quantile(finite, 0.95);
  s.worst = *std::max_element(finite.begin(), finite.end());
  return s;
}

double Quantile(std::vector<double> values, double q) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }),
               values.end());
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const double h = (static_cast<double>(values.size()) - 1) * q;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (h - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

bool ReportData::all_nominal_ok() const {
  for (const auto& r : nominal) {
    for (const auto& result : r.results) {
      if (!result.ok()) return false;
    }
  }
  return true;
}

std::vector<GuardedNumbers> ReportGuards(const ReportData& data) {
  std::vector<GuardedNumbers> groups = TuningGuards(*data.tuning);
  for (std::size_t g = 0; g < data.sets.size(); ++g) {
    const std::string& name = data.sets[g].result->name;
    AccuracyCheck tables;
    for (const auto& r : data.nominal) {
      if (g < r.accuracy.size()) MergeAccuracyCheck(r.accuracy[g], &tables);
    }
    if (tables.run) groups.push_back({name, "nominal tables", tables});
    if (g < data.held_out.accuracy.size()) {
      groups.push_back({name, "held-out RMSEs", data.held_out.accuracy[g]});
    }
    if (g < data.adversarial.accuracy.size()) {
      groups.push_back({name, "RMSEs on the adversarial cases", data.adversarial.accuracy[g]});
    }
  }
  return groups;
}

ReportData BuildReport(const TuningProblem& problem, const TuningOptions& options,
                       const TuningResult& result, const ReportProgress& given) {
  const ReportProgress progress = given ? given : [](const std::string&, int, int) {};
  ReportData data;
  data.problem = &problem;
  data.tuning = &result;
  data.sets = RebuildGainSets(problem, result);
  TuningOptions o = options;
  o.threads = std::max(1, o.threads);
  data.tuning_set = BuildTuningSet(problem);
  progress("nominal runs", 0, 1);
  data.nominal = RunNominal(problem, data.tuning_set, data.sets, o.threads);
  if (o.accuracy_check) {
    progress("accuracy guard of the nominal runs", 0, 1);
    CheckNominal(problem, o, data.sets, &data.nominal);
    for (const auto& r : AccuracyReferences(problem.simulation, o.accuracy_factor)) {
      data.accuracy_references.push_back(r.first);
    }
  }
  progress("held-out members", 0, static_cast<int>(data.sets.size()));
  data.held_out = EvaluateHeldOut(problem, o, result, data.sets, progress);
  if (!result.adversarial.empty()) {
    progress("adversarial cases", 0, static_cast<int>(data.sets.size()));
    data.adversarial = EvaluateAdversarialCases(problem, o, result, data.sets, progress);
  }
  const bool confirmed = o.accuracy_check && problem.objective.measure == ErrorMeasure::kRmse;
  data.score_tolerance = confirmed ? o.accuracy_bound : 0;
  data.flags = WorseThanPublished(data.held_out, data.sets, data.score_tolerance);
  for (const auto& r : data.nominal) {
    for (auto& f : ScenarioFigures(result.plant, r, data.sets)) data.figures.push_back(std::move(f));
  }
  data.figures.push_back(ConvergenceFigure(result, data.sets));
  if (!result.pareto.points.empty()) data.figures.push_back(ParetoFigure(result, data.sets));
  data.figures.push_back(HeldOutFigure(problem.scenario_names, data.held_out, data.sets));
  return data;
}

}  // namespace smctune
