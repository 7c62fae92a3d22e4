#pragma once
// What is tuned, and how: the model half (TuningProblem) and the solver half (TuningOptions) of
// a robust tuning, kept apart in the Ceres manner (Problem / Solver::Options / Summary). The
// config layer builds both from a tune config; C++ users build them directly.

#include <algorithm>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "smctune/core/enum_names.h"
#include "smctune/controllers/controller_options.h"
#include "smctune/model/plant_entry.h"
#include "smctune/objective/robust_objective.h"
#include "smctune/optim/global_search.h"
#include "smctune/optim/local_refine.h"
#include "smctune/sim/simulation_options.h"
#include "smctune/tuning/adversary.h"

namespace smctune {

// How the uncertainty box becomes scenario-set members (besides the nominal point).
enum class Sampling {
  kCorners,  // every corner of the box of varying deviations (2^d members)
  kGrid,     // a full grid with `grid_points` per varying deviation
  kRandom,   // `random_samples` seeded uniform draws
  kList,     // the members of TuningProblem::listed, as given
};

// One member of an explicit scenario list: its label and the truth deviations it sets (the
// others at the nominal point's values). Any admissible values, inside the uncertainty box or
// not.
struct ListedMember {
  std::string label;
  ParamValues truth;
};

template <>
struct EnumTable<Sampling> {
  static constexpr EnumName<Sampling> kNames[] = {
      {Sampling::kCorners, "corners"}, {Sampling::kGrid, "grid"}, {Sampling::kRandom, "random"},
      {Sampling::kList, "list"}};
};

// One effort limit: the published INTSMC gains' value on the nominal member of the same named
// scenario, none, or numbers in the input's unit (one for every input, or one per input).
struct LimitSetting {
  enum class Kind { kPublished, kNone, kValue } kind = Kind::kPublished;
  std::vector<double> values;  // kValue: 1 or num_inputs values, >= 0
};

// Which members the effort limits are penalised on (every member's breaks are reported).
enum class ConstraintScope {
  kNominal,  // the nominal member of every named scenario
  kAll,      // every member
};
template <>
struct EnumTable<ConstraintScope> {
  static constexpr EnumName<ConstraintScope> kNames[] = {
      {ConstraintScope::kNominal, "nominal"}, {ConstraintScope::kAll, "all"}};
};

// The coordinate a gain is searched in (SearchDimension): g itself, ln g, or ln(g - lower) with
// `lower` the gain's admissible lower bound (an exponent near 1: p/q - 1 spans 1e-4 ... 0.9).
enum class GainScale {
  kLinear,
  kLog,
  kLogExcess,
};
template <>
struct EnumTable<GainScale> {
  static constexpr EnumName<GainScale> kNames[] = {
      {GainScale::kLinear, "linear"}, {GainScale::kLog, "log"},
      {GainScale::kLogExcess, "log_excess"}};
};

// The held-out evaluation of a tuning (the report's): per named scenario, `members` draws of a
// Latin hypercube over every varying range (truth deviations and that scenario's settings),
// seeded, disjoint from the tuning set.
struct HeldOutOptions {
  int members = 16;  // per named scenario, >= 2
  unsigned seed = 2;
  // Ranges per truth deviation and per scenario setting (lower == upper: fixed at that value).
  std::map<std::string, std::pair<double, double>> truth;
  std::map<std::string, std::map<std::string, std::pair<double, double>>> settings;
};

struct TuningProblem {
  // The plant (compiled: PlantTable(); plant file: LoadPlantFile). Not owned; must outlive the
  // problem.
  const PlantEntry* plant = nullptr;
  // Nominal physical parameters (the controller's model), SI units as in plant->params.
  ParamValues plant_params;
  // Named scenarios of the plant tuned together (each gets the whole uncertainty sample).
  std::vector<std::string> scenario_names;
  // Truth deviations: [lower, upper] sampled (lower == upper: fixed at that value). A deviation
  // absent here stays at its nominal value.
  std::map<std::string, std::pair<double, double>> uncertainty;
  Sampling sampling = Sampling::kCorners;
  int grid_points = 3;       // per uncertain dimension (kGrid), >= 2
  int random_samples = 8;    // members drawn uniformly (kRandom), plus the nominal one, >= 1
  unsigned sampling_seed = 1;  // of kRandom (the CLI sets it to tune.seed)
  std::vector<ListedMember> listed;  // kList: after the nominal point, in this order, >= 1
  // Controllers tuned, in this order. With normalise or a "published" limit, the plant must have
  // a published "paper" intsmc preset: it normalises the scores and sets those limits.
  std::vector<std::string> controllers = {"intsmc", "ntsmc"};
  ControllerOptions controller_options;
  // Search ranges per controller and gain, narrowing the controller's declared search ranges;
  // each must lie inside the gain's admissible range.
  std::map<std::string, std::map<std::string, std::pair<double, double>>> bounds;
  // Per controller and gain, the search coordinate (config scale.<controller>.<gain>); absent,
  // the controller's declared one (GainSpec::log_scale).
  std::map<std::string, std::map<std::string, GainScale>> scales;
  // Per controller, where its search starts (config start.<controller>; tune --start-from):
  // absent, its published gains, else the centre of its box. Inside the bounds.
  std::map<std::string, Gains> start;
  // Aggregation, CVaR level, constraint weight and failure penalty (its `threads` is ignored:
  // TuningOptions::threads is used).
  RobustObjectiveOptions objective;
  // Scores relative to the published INTSMC's error measure per member and channel (else the
  // measure in SI: tune.normalisation = none, which needs no preset).
  bool normalise = true;
  LimitSetting max_abs_u, rms_u, total_variation_per_s, saturated_fraction;
  ConstraintScope constraints_on = ConstraintScope::kNominal;
  // The law's command u_cmd must stay within every input's range on every member (penalised
  // smoothly, breaks reported beyond limit_tolerance of the range's scale). Inputs with an
  // unbounded range have nothing to check.
  bool command_in_range = true;
  // Time-domain requirements per named scenario, on every channel of every member of it (the
  // objective's hinge penalties; breaks reported). Absent: none.
  std::map<std::string, Requirements> requirements;
  // The integrator of the global stage, the final evaluations and the report.
  SimulationOptions simulation;
  HeldOutOptions held_out;
};

// The accuracy-effort front (pareto.h).
// In EffortLimitNames() order (robust_objective.h): the measure k is limit k.
enum class EffortMeasure { kMaxAbs, kRms, kTotalVariation };
template <>
struct EnumTable<EffortMeasure> {
  static constexpr EnumName<EffortMeasure> kNames[] = {
      {EffortMeasure::kMaxAbs, "max_abs"}, {EffortMeasure::kRms, "rms"},
      {EffortMeasure::kTotalVariation, "total_variation_per_s"}};
};

struct ParetoOptions {
  bool enabled = false;
  EffortMeasure measure = EffortMeasure::kRms;
  // Limit / reference value, each > 0 (swept outwards from the tuned set's own effort).
  std::vector<double> factors = {0.7, 0.8, 0.9, 1.1, 1.25, 1.5};
  int max_iterations = 8;  // Ceres iterations per point, >= 1
  // true: the branch of tighter limits ends at its first point whose effort stays above its
  // limit (the rest are listed as skipped), trading the points below it for time. The next point
  // would start there under a tighter limit still; it may get lower (robot INTSMC: 0.8 ended at
  // effort 0.859, 0.7 at 0.765) or not (robot NTSMC: 0.817 at both, its 0.7 point 100-190 s of
  // a 170-270 s sweep in the stiff regime of p/q 1.62). false (the default) runs every factor.
  bool stop_at_unreached = false;
};

// The search stages of one controller's tuning: the global stage, the local starts and the
// polish. TuningOptions holds the default ones and, per controller, replacements (config
// [search.<controller>]: on the hydraulic axis the NTSMC needs restarts and polished starts that
// the INTSMC, whose global stage ends at its published set on every seed, does not).
struct SearchStages {
  // NLopt stage: algorithm, evaluation and time budgets, seed (nlopt::srand; a controller's
  // stages always take TuningOptions::global.seed, the tuning's seed).
  GlobalSearchOptions global;
  // Ceres stage. Its result is kept only if the true robust objective improves.
  LocalRefineOptions local;
  bool local_enabled = true;
  // Where Ceres cannot evaluate the residuals at the start point (failed simulations at the
  // local stage's tolerances), the stage runs this NLopt derivative-free local algorithm from
  // the same start with the same budget; "none" keeps the start.
  std::string local_fallback = "LN_SBPLX";
  // The polish after the local starts: `polish_evaluations` (0: none) evaluations of this NLopt
  // derivative-free local algorithm on the true robust cost from the best point the starts
  // reached, first step polish_step x the box's width per parameter, at the local stage's
  // tolerances; kept only if it lowers the cost. Ceres minimises the aggregate with its weights
  // frozen at each start (a smooth surrogate); with aggregation = worst the worst member
  // switches near the optimum, the surrogate's minimum is not the aggregate's, and single
  // starts stop at different kinks: the polish works on the kinked function itself.
  long polish_evaluations = 0;
  std::string polish_algorithm = "LN_SBPLX";
  double polish_step = 0.02;
  // false: the polish runs once, from the lowest point of the starts; true: from every start's
  // end (polish_evaluations each), the lowest polished end wins. A start that Ceres left at a
  // kink may polish to below another start's end (hydraulic NTSMC, README Seed robustness).
  bool polish_every_start = false;
  // true: the polish runs LN_COBYLA on the constrained form (RunConstrainedLocal: minimise t
  // subject to every member's J_s^2 <= t and every effort limit and requirement met) instead of
  // polish_algorithm on the penalised cost; config local.polish_form = constrained | penalty.
  bool polish_constrained = false;
  // The local stage's tightened integrator tolerances: central differences of an adaptive
  // integrator are noisy at its tolerance, so the stage needs rel_tol well below its relative
  // step (1e-3): 1e-8 / 1e-10 keep the noise 1e-5 of the step (build notes, Ceres pitfalls).
  // Not replaced per controller: the tuned and published sets are compared at these.
  double local_rel_tol = 1e-8;
  double local_abs_tol = 1e-10;
  // `simulation` with the local stage's tolerances.
  SimulationOptions LocalSimulation(const SimulationOptions& simulation) const {
    SimulationOptions tight = simulation;
    tight.rel_tol = local_rel_tol;
    tight.abs_tol = local_abs_tol;
    return tight;
  }
};

struct TuningOptions : SearchStages {
  // Per controller, the search stages that replace the default ones (the base SearchStages)
  // for its tuning and its adversarial re-tunings; absent: the default ones.
  std::map<std::string, SearchStages> controller_stages;
  // These options with controller `name`'s stages (its entry of controller_stages, if any, with
  // the tuning's seed and local tolerances).
  TuningOptions For(const std::string& name) const {
    TuningOptions options = *this;
    const auto it = controller_stages.find(name);
    if (it != controller_stages.end()) {
      static_cast<SearchStages&>(options) = it->second;
      options.global.seed = global.seed;  // not replaced per controller (see above)
      options.local_rel_tol = local_rel_tol;
      options.local_abs_tol = local_abs_tol;
    }
    return options;
  }
  // The controllers whose global stage runs global.explore_algorithm (empty: every one); the
  // others search without it. On the robot the exploration finds the INTSMC's better basin on
  // every seed, but leads the NTSMC's CRS2 into stiff corners where BDF needs ~5x the steps
  // (README, Seed robustness).
  std::vector<std::string> explore_controllers;
  // `global` as controller `name`'s global stage runs it: without the exploration unless
  // explore_controllers is empty or names it.
  GlobalSearchOptions GlobalSearchFor(const std::string& name) const {
    GlobalSearchOptions search = global;
    const auto& explorers = explore_controllers;
    if (!explorers.empty() && std::find(explorers.begin(), explorers.end(), name) == explorers.end()) {
      search.explore_algorithm.clear();
    }
    return search;
  }
  // Independent searches per controller (each a global and a local stage, with the seeds
  // SearchSeed(global.seed, k) and the global budgets SearchBudget(global.max_evaluations,
  // budget_growth, k)), run until the lowest `agreeing` of them reach costs within `agreement`
  // (relative) of the lowest, or `searches` have run; the lowest wins. A plant whose first two
  // searches agree stops there; one where they do not gets searches of growing budget, a pair
  // per level (B, B, gB, gB, g^2 B, ...): a search that ends in another basin than the optimum's
  // is less likely the longer it runs. A result that still depends on the seed shows as
  // searches that do not agree (a finding of the report). 1: one search, as before. Config
  // tune.searches, tune.agreeing, tune.agreement, tune.budget_growth.
  int searches = 6;           // >= 1
  int agreeing = 2;           // 2 <= agreeing <= searches (with searches > 1)
  double agreement = 0.005;   // in (0, 1)
  double budget_growth = 2;   // in [1, 16]; 1: every search gets global.max_evaluations
  // The adversarial worst-case check after tuning (and, in refine mode, the robust loop).
  AdversarialOptions adversarial;
  // The accuracy guard (AccuracyCheck): every gain set's final evaluation simulated again at
  // accuracy_factor times the tolerances (and with Adams where the problem uses BDF); a relative
  // RMSE difference above accuracy_bound is flagged in the result and the report.
  bool accuracy_check = true;
  double accuracy_factor = 0.01;  // (0, 1)
  double accuracy_bound = 1e-3;   // > 0
  // Scenario-set members simulated in parallel, >= 1; results are independent of it.
  int threads = 1;
  // After tuning (and the adversarial loop): the accuracy-effort front (pareto.h).
  ParetoOptions pareto;
};

// The global stage's evaluation budget of search k (0, 1, ...): `budget` x growth^floor(k / 2),
// rounded, so the searches come in pairs of equal budget (B, B, gB, gB, ...); growth 1 keeps
// `budget` for all. Unbounded (a double): ValidateTuningOptions keeps the last search's at most
// kMaxSearchBudget.
double SearchBudget(long budget, double growth, int k);
inline constexpr double kMaxSearchBudget = 1e8;

// Every rule on the fields of a set of search stages, each named by its config key with `prefix`
// ("" or "search.<controller>."): global.*, local.starts and local.start_separation (the global
// stage's candidates), local.* (the Ceres stage, its fallback and polish).
Violations FindViolations(const SearchStages& stages, const std::string& prefix);
// Every rule on the fields of TuningOptions that are not search stages: the local tolerances,
// the searches until agreement, the adversarial check, the accuracy guard, threads, Pareto.
Violations FindOwnViolations(const TuningOptions& options);
// FindViolations(options, "") and FindOwnViolations(options), with the per-controller stages
// (controller_stages, named search.<controller>.*).
Violations FindViolations(const TuningOptions& options);
// Throws ConfigError with one line per violated rule of FindViolations(options).
void ValidateTuningOptions(const TuningOptions& options);

// The range a held-out set draws a truth deviation or scenario setting from when
// HeldOutOptions does not give one: its declared held-out range, else its uncertainty range,
// else its (fixed) default value.
std::pair<double, double> DefaultHeldOutRange(const ParamSpec& spec);

// Validates the problem field by field first (a null plant, unknown or missing names, empty
// sets, non-finite numbers, ranges upside down or outside the admissible ones, sizes that do not
// match, the option structs' rules), then what needs the built objects: the plant's intsmc
// preset, every controller buildable for the plant's chain order, bounds inside the admissible
// ranges, scenario values the plant accepts (tuning and held-out sets), a held-out set disjoint
// from the tuning set. Throws ConfigError with one line per violated rule; no input reaches an
// internal check.
// `threads`: members simulated at once (TuningOptions::threads), for the memory estimate.
void ValidateTuningProblem(const TuningProblem& problem, int threads = 1);

// The most members a tuning set may have: every objective evaluation simulates each of them.
inline constexpr double kMaxTuningMembers = 10000;
// The number of members the sampling gives (the nominal one included), from the problem alone:
// 1 + 2^d corners, 1 + g^d grid points, 1 + random_samples, 1 + listed members (an upper bound
// where points coincide). A double, as 2^d and g^d overflow integers.
double TuningSetSize(const TuningProblem& problem);

}  // namespace smctune
