#pragma once
// The adversarial worst-case check of a gain set. A tuning set samples the uncertainty box at a
// few points (corners, a grid, random draws); the adversary searches the whole continuous box
// between them. For one gain set and one named scenario it maximises, with an NLopt global
// algorithm (its own budget and seed),
//
//   f(p) = score(p)^2 + sum_j,l pen_{j,l}(p)^2,
//   score(p) = sqrt(mean_c (RMSE_c(p) / norm_c)^2),
//
// over the box p of every truth deviation and scenario setting with a range (the hull of the
// tuning uncertainty range and the held-out range of each, AdversarialBox). norm_c is the
// normalisation of the scenario's nominal tuning member (the published INTSMC RMSE there, or 1),
// so the score is the tracking RMSE in units of one fixed reference and is comparable across the
// box; pen are the effort-limit hinge residuals of the objective against the absolute limits
// (a limit relative to the published gains needs their run at the same point: the point found is
// checked against those too, but the search does not chase them).
// A run that fails scores the objective's failure penalty (the worst). The search starts from
// the gain set's worst tuning member of the scenario, so what it finds is never better than the
// tuning set's worst.
//
// A finding is flagged if the simulation failed there, if it breaks an effort limit, or if its
// score exceeds the gain set's worst score over the tuning members of that scenario (same
// normalisation) by more than `tolerance`.

#include <atomic>
#include <map>
#include <functional>
#include <string>
#include <vector>

#include "smctune/core/enum_names.h"
#include "smctune/model/controller.h"
#include "smctune/objective/robust_objective.h"
#include "smctune/optim/global_search.h"
#include "smctune/tuning/accuracy_guard.h"

namespace smctune {

struct TuningProblem;

enum class AdversarialMode {
  kOff,
  kCheck,   // search every gain set's worst case after tuning, and report it
  kRefine,  // also add flagged worst cases to the tuning set and re-tune, warm-started
};
template <>
struct EnumTable<AdversarialMode> {
  static constexpr EnumName<AdversarialMode> kNames[] = {
      {AdversarialMode::kOff, "off"}, {AdversarialMode::kCheck, "check"},
      {AdversarialMode::kRefine, "refine"}};
};

struct AdversarialOptions {
  AdversarialMode mode = AdversarialMode::kCheck;
  // NLopt's maximisation per gain set and named scenario: CRS2 includes the start point in its
  // population, so the search is never worse than the tuning set's worst member.
  GlobalSearchOptions search = [] {  // named fields: a positional list breaks when one is added
    GlobalSearchOptions o;
    o.algorithm = "GN_CRS2_LM";
    o.max_evaluations = 80;
    o.max_time_s = 600;
    o.xtol_rel = 1e-4;
    o.seed = 7;
    return o;
  }();
  double tolerance = 0.01;  // flag a score above (1 + tolerance) x the tuning set's worst, >= 0
  int max_rounds = 3;       // refine: re-tunings at most (a final check follows the last), >= 1
  // Refine: the global budget of each re-tuning from the current gains (the local stage follows
  // as in the first tuning); 0: half of the tuning's global.max_evaluations.
  long refine_evaluations = 0;
};

// One dimension of the adversary's box.
struct BoxDimension {
  std::string name;      // a truth deviation, or a setting of the scenario
  bool setting = false;  // true: a scenario setting
  double lower = 0, upper = 0;
};

// The box of a named scenario: every truth deviation whose tuning uncertainty range or held-out
// range is not a single value (the hull of both), and every setting of the scenario with a
// held-out range.
std::vector<BoxDimension> AdversarialBox(const TuningProblem& problem, const std::string& scenario);

// The worst case found for one gain set on one named scenario.
struct AdversaryFinding {
  std::string gain_set;
  std::string scenario;
  std::map<std::string, double> truth;     // the worst point: every truth deviation
  std::map<std::string, double> settings;  // and every varied scenario setting
  std::vector<std::string> box;            // the names of the box's dimensions, in order
  double score = 0;                        // as above; NaN if the run failed
  double objective = 0;                    // f at that point (the failure penalty if failed)
  std::vector<double> rmse;                // per channel (output unit), NaN if failed
  std::vector<LimitBreak> breaks;          // effort limits broken there (member = 0)
  std::string failure;                     // the simulation's message, if it failed
  double tuning_worst = 0;                 // the gain set's worst score over the tuning members
  std::string tuning_worst_member;         // ... of this scenario, and where
  long evaluations = 0;
  std::string status;                      // NLopt's
  bool flagged = false;
  // The accuracy guard of `rmse` and the outcome (set by Tune if TuningOptions::accuracy_check).
  AccuracyCheck accuracy;
};

// One round: the checks of every gain set on every named scenario; in refine mode, the members
// added to the tuning set after it and the re-tunings (robust objective on the enlarged set of
// the gains before and after).
struct AdversarialRound {
  int round = 1;
  double tolerance = 0;  // AdversarialOptions::tolerance of the flags
  std::vector<AdversaryFinding> findings;
  std::vector<std::string> added_members;  // labels
  struct Retune {
    std::string gain_set;
    double cost_before = 0, cost_after = 0;
    long evaluations = 0;
  };
  std::vector<Retune> retuned;
};

// The worst cases of gain sets on named scenarios, searched in parallel on `threads` threads
// (each search is sequential and seeded, NLopt's RNG is thread-local, so the findings do not
// depend on `threads`). `tuning` is the tuning set (normalised, with limits) and
// `evaluations[g]` gain set g's evaluation on it.
struct AdversaryJob {
  std::string gain_set;
  const Controller* controller = nullptr;
  Gains gains;
  const GainEvaluation* evaluation = nullptr;
};
std::vector<AdversaryFinding> FindWorstCases(const TuningProblem& problem,
                                             const AdversarialOptions& options,
                                             const std::vector<TuningScenario>& tuning,
                                             const std::vector<AdversaryJob>& jobs, int threads,
                                             const std::atomic<bool>* stop = nullptr,
                                             const std::function<void(long)>& searched = {});

// "delta = 42.16 kg, x0_position = 0.3 m": a point of the scenario's box (AdversarialBox), and
// the label of its member, "tracking, adversarial: delta = 42.16 kg, x0_position = 0.3 m".
std::string AdversarialPoint(const TuningProblem& problem, const std::string& scenario,
                             const ParamValues& truth, const ParamValues& settings);
std::string AdversarialLabel(const TuningProblem& problem, const std::string& scenario,
                             const ParamValues& truth, const ParamValues& settings);

// The member at a finding's point, normalised by `normalisation` (its scenario's nominal
// member's), with every effort limit (the published gains' effort there for "published" ones;
// one simulation), constrained: how every gain set is scored on the case (the report).
TuningScenario WorstCaseMember(const TuningProblem& problem, const AdversaryFinding& finding,
                               const std::vector<double>& normalisation);

// The tuning member at a finding's point (for refine): normalised like the scenario's nominal
// member, with its limits (the published gains' effort there for "published" ones); constrained if the problem constrains every member or the finding
// broke a limit.
TuningScenario AdversarialMember(const TuningProblem& problem,
                                 const std::vector<TuningScenario>& tuning,
                                 const AdversaryFinding& finding, int round);

}  // namespace smctune
