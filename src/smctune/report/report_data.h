#pragma once
// The comparison report of a tuning, as a value: every gain set re-simulated on the nominal
// member of each tuned scenario (trajectories, RMSE per error state, effort), evaluated on the
// held-out set, with the statistics and the figure data. Writers (report_markdown.h) turn it
// into report.md, held_out.csv and the figures.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "smctune/objective/metrics.h"
#include "smctune/report/findings.h"
#include "smctune/report/gnuplot.h"
#include "smctune/sim/simulate.h"
#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/seed_study.h"
#include "smctune/tuning/tune.h"

namespace smctune {

// One gain set of the result, rebuilt for simulation, with its line style.
struct ReportGainSet {
  const GainSetResult* result = nullptr;  // into ReportData::tuning
  std::unique_ptr<Controller> controller;
  std::vector<SearchDimension> space;
  std::string color;
  int dash = 1;  // published sets dashed, tuned ones solid
};

// Every gain set on the nominal member of one tuned scenario.
struct NominalRuns {
  const TuningScenario* member = nullptr;  // into ReportData::tuning_set
  std::vector<SimulationResult> results;   // per gain set
  std::vector<TrackingMetrics> metrics;
  // The accuracy guard of the tables' numbers (every error state's RMSE, max |u|, RMS u and
  // TV/s of every input), per gain set; empty if TuningOptions::accuracy_check is off.
  std::vector<AccuracyCheck> accuracy;
};

struct HeldOutResult {
  std::vector<TuningScenario> members;
  std::vector<GainEvaluation> evaluations;  // per gain set
  std::vector<AccuracyCheck> accuracy;      // per gain set (empty: TuningOptions::accuracy_check off)
};

// Every gain set on every worst case of the last adversarial round (one per gain set and named
// scenario), scored as on the tuning set (normalised by the scenario's nominal member, every
// effort limit applied), so that the sets compare with each other on each case.
struct AdversarialCases {
  std::vector<const AdversaryFinding*> findings;  // into the tuning result's last round
  std::vector<TuningScenario> members;            // per finding, at its point
  std::vector<GainEvaluation> evaluations;        // per gain set
  std::vector<AccuracyCheck> accuracy;            // per gain set (empty: the guard is off)
  bool empty() const { return findings.empty(); }
};

// One bold line per tuned set and published set (of `sets`) where the tuned one scores worse on
// a tuning member or held-out case by more than `tolerance` (relative: ReportData::
// score_tolerance; a smaller difference is not resolved by the confirmed scores), e.g.
// "**tuned_ntsmc is worse than published_ntsmc by more than 0.1 % on 3 of 32 held-out cases**
// (largest ratio ...)". A case where the published set fails is not compared.
std::vector<std::string> WorseThanPublished(const HeldOutResult& h,
                                            const std::vector<ReportGainSet>& sets,
                                            double tolerance);

// Mean, 95th percentile (type 7) and worst of the finite values, and how many were not.
struct Statistics {
  int cases = 0, failures = 0;
  double mean = NAN, p95 = NAN, worst = NAN;
};
Statistics Summarise(const std::vector<double>& values);

// The q-quantile of finite values by linear interpolation between order statistics
// (Hyndman-Fan type 7, the default of R and NumPy); NaN if there are none.
double Quantile(std::vector<double> values, double q);

struct ReportData {
  const TuningProblem* problem = nullptr;
  const TuningResult* tuning = nullptr;
  std::vector<ReportGainSet> sets;
  std::vector<TuningScenario> tuning_set;
  std::vector<NominalRuns> nominal;  // per problem scenario
  HeldOutResult held_out;
  AdversarialCases adversarial;
  // The accuracy guard's reference settings (AccuracyReferences' labels; empty if it is off).
  std::vector<std::string> accuracy_references;
  // The relative difference below which a tuned set's score is not called worse than a published
  // one: TuningOptions::accuracy_bound where the accuracy guard confirms the scores to it (guard
  // on, RMSE scores: it compares RMSEs), else 0.
  double score_tolerance = 0;
  // "**tuned_ntsmc is worse than published_ntsmc by more than 0.1 % on 3 of 32 held-out
  // cases** (...)".
  std::vector<std::string> flags;
  std::vector<Figure> figures;
  // DIR/seed_study.json (`smctune seed-study`) when it was run on this tuning's config; else
  // `seed_study_note` says why it is not shown ("" when there is none).
  bool has_seed_study = false;
  SeedStudyResult seed_study;
  std::string seed_study_note;
  // True if every gain set finished every nominal run.
  bool all_nominal_ok() const;
};

// The accuracy guard's groups of the report: the tuning result's (TuningGuards), then per gain
// set its nominal tables (merged over the scenarios), its held-out RMSEs and its RMSEs on the
// adversarial cases.
std::vector<GuardedNumbers> ReportGuards(const ReportData& data);

// Re-simulates and evaluates everything (members in parallel on options.threads threads), and
// with options.accuracy_check the accuracy guard of the nominal tables and the held-out set. The
// problem and the result must outlive the data. Throws ConfigError if a gain set of the result
// does not list its controller's gains in their order.
// `progress` (may be empty) is told each step as it starts and as its parts finish: (step,
// parts done, parts in all), e.g. ("held-out members", 1, 4) after the first of four gain sets.
using ReportProgress = std::function<void(const std::string& step, int done, int total)>;
ReportData BuildReport(const TuningProblem& problem, const TuningOptions& options,
                       const TuningResult& result, const ReportProgress& progress = {});

}  // namespace smctune
