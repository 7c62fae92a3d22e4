#pragma once
// `smctune tune`: robust NLopt -> Ceres tuning of INTSMC and NTSMC for one plant.

#include <atomic>
#include <iosfwd>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "problems/plant_table.h"
#include "src/controllers/controller_options.h"
#include "src/objective/robust_objective.h"
#include "src/optim/global_search.h"
#include "src/optim/local_refine.h"
#include "src/report/json_io.h"
#include "src/sim/simulation_options.h"

namespace smctune {

enum class Sampling { kCorners, kGrid, kRandom };

// One effort limit: the published INTSMC value on the nominal member, none, or a number in the
// input's unit (applied to every input).
struct LimitSetting {
  enum class Kind { kPublished, kNone, kValue } kind = Kind::kPublished;
  double value = 0;
};

// The held-out evaluation of `smctune report`: per named scenario, `members` draws of a Latin
// hypercube over every varying range (truth deviations and that scenario's settings), seeded.
struct HeldOutConfig {
  int members = 16;  // per named scenario
  unsigned seed = 2;
  std::map<std::string, std::pair<double, double>> truth;  // lower == upper: fixed
  std::map<std::string, std::map<std::string, std::pair<double, double>>> settings;  // by scenario
};

struct TuneConfig {
  std::string source;
  const PlantEntry* plant = nullptr;
  ParamValues plant_params;
  std::vector<std::string> scenario_names;  // named scenarios of the plant, all tuned together
  // Truth deviations: [lower, upper] sampled (lower == upper: fixed at that value).
  std::map<std::string, std::pair<double, double>> uncertainty;
  std::vector<std::string> controllers;  // tuned in this order; the first must have a preset
  Sampling sampling = Sampling::kCorners;
  int grid_points = 3;       // per uncertain dimension (grid)
  int random_samples = 8;    // members drawn uniformly (random), plus the nominal one
  unsigned seed = 1;         // NLopt and the random sampling
  RobustObjectiveOptions objective;
  bool normalise = true;     // by the published INTSMC RMSE per scenario member and channel
  LimitSetting max_abs_u, rms_u, total_variation_per_s, saturated_fraction;
  ControllerOptions controller_options;
  GlobalSearchOptions global;
  LocalRefineOptions local;
  bool local_enabled = true;
  double local_rel_tol = 1e-8;  // the local stage's tightened integrator tolerances
  double local_abs_tol = 1e-10;
  // Search ranges per controller and gain (narrowing the declared defaults).
  std::map<std::string, std::map<std::string, std::pair<double, double>>> bounds;
  SimulationOptions simulation;
  HeldOutConfig held_out;
  std::vector<ConfigEntry> effective;
};

// The scenario set of a config, normalised by the published INTSMC gains (per member and
// channel, when tune.normalisation = published), and the effort limits. Throws
// std::runtime_error if the published INTSMC gains fail on it.
struct ScenarioSet {
  std::vector<TuningScenario> members;
  EffortLimits limits;
  GainEvaluation published_intsmc;
};
ScenarioSet BuildNormalisedScenarioSet(const TuneConfig& config);
// The held-out scenario set of a config (see HeldOutConfig), for the scenarios of
// config.scenario_names. Each member is normalised like the tuning set's first member of the
// same scenario (`tuning_normalisation[name]`, per channel; 1 when absent), so a score of 1 means
// "as good as the published INTSMC gains on the nominal scenario". The first member is marked
// nominal (it carries the effort figures). Throws ConfigError for settings the plant rejects and
// if a member coincides with a member of the tuning set.
std::vector<TuningScenario> BuildHeldOutSet(
    const TuneConfig& config,
    const std::map<std::string, std::vector<double>>& tuning_normalisation = {});
// The tuning set's members (unnormalised), as tune builds them.
std::vector<TuningScenario> BuildTuningSet(const TuneConfig& config);
// True if two members are the same case: same scenario, truth deviations and settings.
bool SameCase(const TuningScenario& a, const TuningScenario& b);
std::unique_ptr<Controller> MakeTuningController(const TuneConfig& config, const std::string& name);
// The search box of a controller: its declared search ranges, narrowed by [bounds].
std::vector<SearchDimension> SearchSpace(const Controller& controller, const TuneConfig& config);
// The "paper" preset of a controller (the plant must have one).
Gains PresetGains(const PlantEntry& plant, const Controller& controller);

// Validates what needs the built objects (bounds inside admissible ranges, presets). Throws
// ConfigError.
void ValidateTuneConfig(const TuneConfig& config);

// Tunes every controller of the config, writes DIR/gains.json and prints the comparison table.
// Returns 0, 130 if interrupted (best-so-far written, marked "interrupted"), 1 on failure.
int RunTuneCommand(const TuneConfig& config, const std::string& dir, bool quiet,
                   const std::atomic<bool>* stop, std::ostream& out, std::ostream& err);

}  // namespace smctune
