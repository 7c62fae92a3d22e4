#pragma once
// Robust tuning, the library entry point:
//
//   TuningResult result = Tune(problem, options, &observer, &stop_flag);
//
// For every controller of the problem, in order: the published gains (if the plant has a
// "paper" preset) are evaluated, NLopt searches the box globally from them (or from the box's
// centre), Ceres refines the best point with the integrator tightened and the aggregate's
// weights frozen (kept only if the true robust objective improves), and the sensitivity at the
// optimum is analysed. Everything comes back as a value; progress goes to the observer, and a
// stop request ends the run early with the best gains so far (result.interrupted). Writing files
// and printing are the caller's.

#include <atomic>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "smctune/core/config_entry.h"
#include "smctune/optim/sensitivity.h"
#include "smctune/tuning/accuracy_guard.h"
#include "smctune/tuning/adversary.h"
#include "smctune/tuning/journal.h"
#include "smctune/tuning/pareto.h"
#include "smctune/tuning/tuning_problem.h"

namespace smctune {

// One gain set and its evaluation on the tuning set (published or tuned).
// One start of the local stage (TuningOptions::local_starts).
struct LocalStart {
  double start_cost = 0;  // Cost at the global candidate (the local stage's tolerances)
  double final_cost = 0;  // after refinement (= start_cost when not accepted) and its polish
  long evaluations = 0;   // the polish's included
  bool accepted = false;  // Ceres' result (or the fallback's) was kept
};

// The polish after the local starts (TuningOptions::polish_evaluations), or of every start's end
// (polish_every_start): start_cost is the lowest end before the polish, final_cost the lowest
// after it, evaluations the total, status that of the polish that reached final_cost.
struct PolishResult {
  bool run = false;
  std::string algorithm;
  double start_cost = 0;  // the local stage's best, at its tolerances
  double final_cost = 0;  // the polish's best (= start_cost when not accepted)
  long evaluations = 0;
  bool accepted = false;
  std::string status;     // NLopt's
};

// One of the independent searches of a controller (TuningOptions::searches).
struct SearchRecord {
  unsigned seed = 0;       // the global stage's (SearchSeed)
  long budget = 0;         // the global stage's evaluation budget (SearchBudget); 0: not recorded
  long evaluations = 0;    // the objective evaluations of this search (both stages)
  double global_cost = 0;  // where its global stage ended
  double cost = 0;         // the lowest it reached, at the local stage's tolerances where it ran
};

// Whether the searches agree: the lowest `agreeing` costs within `tolerance` of the lowest,
// relative; spread = (the agreeing-th lowest - the lowest) / the lowest (NaN: fewer searches).
struct SearchAgreement {
  bool reached = false;
  int agreeing = 2;
  double tolerance = 0.005;
  double spread = std::numeric_limits<double>::quiet_NaN();
};
SearchAgreement Agreement(const std::vector<SearchRecord>& searches, int agreeing,
                          double tolerance);
// The seed of search k (0, 1, ...) of a tuning seeded `seed`: `seed` itself for k = 0, so one
// search is the single search of before; the others a prime stride apart (7919 k), so that the
// searches of a seed study's seeds 1..N stay distinct for N < 7919.
unsigned SearchSeed(unsigned seed, int k);

struct GainSetResult {
  std::string name;        // published_intsmc, tuned_ntsmc, ...
  std::string controller;
  std::vector<std::string> gain_names;
  std::vector<std::string> gain_units;
  Gains gains;
  GainEvaluation evaluation;  // at the problem's simulation settings
  bool tuned = false;
  GlobalSearchResult global;
  LocalRefineResult local;   // the start that reached the lowest cost (evaluations: all starts)
  std::vector<LocalStart> local_starts;  // every start, the best global candidate first
  bool local_run = false;
  PolishResult polish;
  SensitivityResult sensitivity;  // at the tuned gains (local-stage tolerances)
  bool sensitivity_run = false;
  long evaluations = 0;       // objective evaluations of both stages (of every search)
  // TuningOptions::searches > 1: every search in order, the one whose point this is, and
  // whether they agreed (empty, 0 and not reached with one search).
  std::vector<SearchRecord> searches;
  int chosen_search = 0;
  SearchAgreement agreement;
  double wall_time_s = 0;
  AccuracyCheck accuracy;     // of `evaluation`, after tuning (TuningOptions::accuracy_check)
  // Tuned sets: what the member runs of its tuning cost, by outcome and integrator setting
  // (written under gains.json's timing: a resumed tuning replays what it can, so it runs less).
  std::vector<RunStatistics> runs;
};

// One member of the tuning set, as gains.json records it.
struct MemberRecord {
  std::string label;
  std::string scenario;                     // the named scenario
  std::map<std::string, double> truth;      // truth deviations
  std::map<std::string, double> settings;   // scenario settings (absent: the scenario's defaults)
  std::pair<double, double> window_s;
  std::vector<double> normalisation;        // per channel
  bool nominal = false;
  bool constrained = false;
  EffortLimits limits;                      // per input (NaN: none)
  std::string origin;                       // "sampled" or "adversarial round k (gain set)"
};

// The result of Tune (what gains.json holds).
struct TuningResult {
  std::string plant;
  std::string config_source;  // the tune config file (or "--set"); set by the caller
  bool interrupted = false;
  std::vector<MemberRecord> members;  // the final tuning set (adversarial members included)
  std::vector<std::string> input_names, input_units, output_names, output_units;
  // Published sets first (in controller order), then the tuned ones.
  std::vector<GainSetResult> gain_sets;
  // The adversarial checks (tune.adversarial != off): one round per check, refinements between.
  std::vector<AdversarialRound> adversarial;
  ParetoFront pareto;  // TuningOptions::pareto.enabled (points empty otherwise)
  std::vector<ConfigEntry> effective_config;  // set by the caller (the config layer's)
  // The integrator of every simulation of the tuning (TuningProblem::simulation.method, or the
  // choice of simulation.method = auto, whose reason is method_choice; "" otherwise).
  IntegrationMethod simulation_method = IntegrationMethod::kAdams;
  std::string method_choice;
  unsigned seed = 0;
  double wall_time_s = 0;  // of Tune, the phases below included (not reproducible)
  // Wall time of each phase of Tune (not reproducible): the searches of every controller, the
  // adversarial loop (its re-tunings included), the accuracy guard, the Pareto sweep.
  struct PhaseTimes {
    double tuning_s = 0;
    double adversarial_s = 0;
    double accuracy_s = 0;
    double pareto_s = 0;
  } phase_wall_time;
};

// kPareto: one point of the accuracy-effort sweep (its Ceres refinement); kAdversarial: the
// worst-case searches of a check, counted in searches, not evaluations.
enum class TuningStage { kGlobal, kLocal, kPareto, kAdversarial };

// Progress of a tuning. Called on the tuning thread; the default does nothing.
class TuningObserver {
 public:
  virtual ~TuningObserver() = default;
  // A stage begins: `budget` is the evaluation count the stage may reach (for the local stage:
  // the evaluations before it plus its worst case).
  virtual void OnStageStart(const std::string& /*controller*/, TuningStage /*stage*/,
                            const std::string& /*method*/, long /*budget*/) {}
  // After every objective evaluation: evaluations so far and the best cost seen.
  virtual void OnEvaluation(long /*evaluations*/, double /*best_cost*/) {}
  // After an evaluation that lowered the best cost seen (before its OnEvaluation): the gains
  // there and that cost. Not called where the best came from a journal (costs, not points).
  virtual void OnBestGains(const Gains& /*gains*/, double /*best_cost*/) {}
  virtual void OnStageEnd() {}
};

// A member of the tuning set as gains.json records it, and back: the member rebuilt from its
// record (truth deviations, settings, window, normalisation, limits) simulates as the original.
// MemberFromRecord throws ConfigError for values the plant rejects.
MemberRecord Record(const TuningScenario& member);
TuningScenario MemberFromRecord(const TuningProblem& problem, const MemberRecord& record);

// Every sampled and adversarial member's label derived again from its values (SampledLabel,
// AdversarialLabel; a listed member keeps its name): the report of a gains.json written before a
// label's form changed shows today's, units included.
void RelabelMembers(const TuningProblem& problem, TuningResult* result);

// The accuracy guard of one gain set on `members` (the set its evaluation was made on): see
// AccuracyCheck and TuningOptions::accuracy_*.
AccuracyCheck CheckAccuracy(const TuningProblem& problem, const TuningOptions& options,
                            const std::vector<TuningScenario>& members, const GainSetResult& set);

// simulation.method = auto for a tuning: ChooseMethod on the first member of the tuning set with
// the first controller's start gains (its published gains, else the centre of the box). Only
// `method` and `reason` are set (the right-hand side counts are in the reason).
MethodChoice ChooseTuningMethod(const TuningProblem& problem);

// Validates the options and the problem (ValidateTuningOptions, ValidateTuningProblem) and
// tunes. A tuned set is never worse than the published set it started from: if the search ends
// no lower, the tuned set has its gains. `stop` (may be null) is polled between simulations.
// `journal` (may be null) records the work as it goes and supplies what an earlier run of the
// same problem and options recorded (journal.h): with it, a run that was interrupted resumes and
// ends with the result of an uninterrupted one.
// Errors: invalid input of any field throws ConfigError (the one exception type of bad input,
// its message naming the field's config key, the value and the rule; nothing has run yet); the
// published INTSMC gains failing on the tuning set throws std::runtime_error.
TuningResult Tune(const TuningProblem& problem, const TuningOptions& options,
                  TuningObserver* observer = nullptr, const std::atomic<bool>* stop = nullptr,
                  TuningJournal* journal = nullptr);

}  // namespace smctune
