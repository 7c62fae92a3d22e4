#include "smctune/config/tune_config.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <thread>

#include "smctune/config/data_files.h"
#include "smctune/config/key_reader.h"
#include "smctune/controllers/controller_table.h"

namespace smctune {
namespace {

// Time-domain requirements per scenario of the plant ("none" or a number).
const char* const kRequirementKeys[] = {"overshoot", "settling_time_s", "settling_band",
                                        "max_error", "max_error_after_s", "final_error"};

// The unit of a requirement key (the plant's output unit for the errors).
std::string RequirementUnit(const std::string& key, const std::string& y_unit) {
  if (key == "overshoot") return "1";
  if (key == "settling_time_s" || key == "max_error_after_s") return "s";
  return y_unit;
}

std::string JoinWords(const std::vector<std::string>& words) {
  std::string s;
  for (const auto& w : words) s += (s.empty() ? "" : " ") + w;
  return s;
}

// The config of `smctune tune`.
class TuneLoader : public KeyReader {
 public:
  TuneLoader(const std::string& path, const std::vector<std::string>& overrides)
      : KeyReader(path, overrides, Sections()) {}
  TuneLoader(const std::vector<ConfigEntry>& stored, const std::string& source)
      : KeyReader(stored, Sections(), source) {}
  TuneConfig Load();

 private:
  static std::vector<std::string> ScenarioNames(const PlantEntry& plant) {
    std::vector<std::string> names;
    for (const auto& sc : plant.scenarios) names.push_back(sc.name);
    return names;
  }
  void DeclarePlantAndScenarios(const PlantEntry& plant);
  void DeclareTuning(const PlantEntry& plant);
  void DeclareStages();
  void DeclareBounds(const PlantEntry& plant);
  void DeclareSimulationAndHeldOut(const PlantEntry& plant);
  void ReadPlantAndScenarios(const PlantEntry& plant);
  void ReadTuning();
  void ReadStages();
  void DeclareControllerStages();
  std::string UnknownKeyHint(const std::string& key) const override;
  void ReadSearchStages(const std::string& prefix, SearchStages* stages);
  void ReadSimulationAndHeldOut(const PlantEntry& plant);
  void ReadScenarioList();
  void ReadStart(const std::string& name, const Controller& law);

  TuneConfig* config_ = nullptr;  // being loaded
  // The laws that can drive the plant's chain order (their gains are [bounds] keys).
  std::map<std::string, std::unique_ptr<Controller>> laws_;
  // The names of laws_, in order (valid choices in messages).
  std::vector<std::string> LawNames() const {
    std::vector<std::string> names;
    for (const auto& [name, law] : laws_) names.push_back(name);
    return names;
  }
  static std::vector<std::string> Sections() {
    return {"plant",      "scenario", "uncertainty", "tune",   "constraints", "requirements",
            "adversarial", "controller", "global", "local",  "bounds",      "scale", "simulation",
            "held_out",   "scenario_set", "start", "pareto", "search"};
  }
  std::vector<std::string> Words(const std::string& key) const { return smctune::Words(Text(key)); }
  // "lo hi" (or one number for a fixed value).
  std::pair<double, double> Range(const std::string& key, bool allow_single) {
    const auto words = Words(key);
    double lo = 0, hi = 0;
    const bool ok = (words.size() == 2 && ParseNumber(words[0], &lo) && ParseNumber(words[1], &hi)) ||
                    (allow_single && words.size() == 1 && ParseNumber(words[0], &lo) && (hi = lo, true));
    if (!ok) {
      violations_.AddMessage(Where(key) + ": " + key + " = " + ShownValue(Text(key)) + " violates: " +
                             (allow_single ? "one number, or two (lower upper)"
                                           : "two numbers (lower upper)"));
      return {std::nan(""), std::nan("")};
    }
    if (!(lo <= hi)) {
      violations_.AddMessage(Where(key) + ": " + key + " = " + ShownValue(Text(key)) +
                             " violates: lower <= upper");
    }
    return {lo, hi};
  }
  // published | none | one number >= 0 for every input | one per input.
  LimitSetting Limit(const std::string& key, int inputs) {
    const std::string text = Text(key);
    if (text == "published") return {LimitSetting::Kind::kPublished, {}};
    if (text == "none") return {LimitSetting::Kind::kNone, {}};
    LimitSetting s{LimitSetting::Kind::kValue, {}};
    bool ok = true;
    for (const auto& w : Words(key)) {
      double v = 0;
      ok = ok && ParseNumber(w, &v) && v >= 0;
      s.values.push_back(v);
    }
    const auto count = static_cast<int>(s.values.size());
    if (!ok || !(count == 1 || count == inputs)) {
      violations_.AddMessage(Where(key) + ": " + key + " = " + ShownValue(text) +
                             " violates: published, none, or numbers >= 0 in the input's unit "
                             "(one for every input, or one per input: " +
                             std::to_string(inputs) + ")");
      s.values.assign(1, 0.0);
    }
    return s;
  }
};

// Declarations of the keys, section by section (defaults from the structs' initialisers).
void TuneLoader::DeclarePlantAndScenarios(const PlantEntry& plant) {
  const auto scenario_names = ScenarioNames(plant);
  DeclarePlant(plant);
  table_.AddParams("plant", plant.params);
  table_.Add({"scenario.names", JoinNames(scenario_names), false})
      .Doc("", "the named scenarios tuned together");
  for (const auto& scenario : scenario_names) {
    for (const char* key : kRequirementKeys) {
      table_.Add({"requirements." + scenario + "." + key,
                  std::string(key) == "max_error_after_s" ? "0" : "none", false})
          .Doc(RequirementUnit(key, plant.output_unit),
               "a time-domain requirement on the scenario (none: not required)");
    }
  }
  // An explicit scenario list: scenario_set.members names the members, one key per member
  // ("name=value ..." truth deviations; the others at the nominal point's values).
  // A plant file's [scenario_set] is the default list.
  const auto recommended = [&](const std::string& key) {
    const auto it = plant.recommended.find(key);
    return it != plant.recommended.end() ? it->second : std::string();
  };
  table_.Add({"scenario_set.members", recommended("scenario_set.members"), false})
      .Doc("", "the labels of an explicit scenario list (tune.sampling = list)");
  for (const auto& label : smctune::Words(Lookup(given_, "scenario_set.members",
                                                  recommended("scenario_set.members")))) {
    if (table_.Find("scenario_set." + label) == nullptr) {
      table_.Add({"scenario_set." + label, recommended("scenario_set." + label), false})
          .Doc("", "one member of the scenario list: NAME=VALUE truth deviations");
    }
  }
  for (const auto& spec : plant.truth) {
    const bool uncertain = !std::isnan(spec.uncertainty_lower) &&
                           spec.uncertainty_lower < spec.uncertainty_upper;
    table_.Add({"uncertainty." + spec.name,
                uncertain ? FormatNumber(spec.uncertainty_lower) + " " +
                                FormatNumber(spec.uncertainty_upper)
                          : FormatNumber(spec.default_value),
                false})
        .Doc(spec.unit, "the truth deviation's range (lower upper, sampled) or one fixed value");
  }
}

void TuneLoader::DeclareTuning(const PlantEntry& plant) {
  const TuningProblem problem;
  const TuningOptions options;
  table_.Add({"tune.controllers", JoinWords(problem.controllers), false})
      .Doc("", "the laws tuned, in order");
  table_.Add({"tune.folder", "", false})
      .Doc("", "without --out, the results go to results/<plant>/<folder> (empty: results/<plant>)");
  // A plant file with a [scenario_set] samples it by default.
  const auto list = plant.recommended.find("tune.sampling");
  table_.Add({"tune.sampling",
              list != plant.recommended.end() ? list->second : std::string(ToString(problem.sampling)),
              false, NamesOf<Sampling>()})
      .Doc("", "how the uncertainty box becomes the tuning set of true plants");
  table_.Add({"tune.grid_points", FormatNumber(problem.grid_points)})
      .Doc("1", "points per uncertain parameter (sampling = grid)");
  table_.Add({"tune.random_samples", FormatNumber(problem.random_samples)})
      .Doc("1", "random members (sampling = random)");
  table_.Add({"tune.seed", FormatNumber(options.global.seed)})
      .Doc("1", "the seed of NLopt and of the random sampling");
  table_.Add({"tune.aggregation", std::string(ToString(problem.objective.aggregation)), false,
              NamesOf<Aggregation>()})
      .Doc("", "how the members' costs make one cost");
  table_.Add({"tune.cvar_level", FormatNumber(problem.objective.cvar_level)})
      .Doc("1", "the CVaR level (aggregation = cvar)");
  table_.Add({"tune.normalisation", problem.normalise ? "published" : "none", false,
              {"published", "none"}})
      .Doc("", "each scenario's error divided by the published gains' (published) or not (none)");
  table_.Add({"tune.objective", std::string(ToString(problem.objective.measure)), false,
              NamesOf<ErrorMeasure>()})
      .Doc("", "the error measure minimised");
  // The machine's cores (recorded in the effective config; results do not depend on it).
  table_.Add({"tune.threads", std::to_string(std::max(1u, std::thread::hardware_concurrency()))})
      .Doc("1",
           "members simulated in parallel (default: the machine's cores); results do not depend on "
           "it");
  table_.Add({"tune.failure_penalty", FormatNumber(problem.objective.failure_penalty)})
      .Doc("1", "the cost scale of a failed run");
  table_.Add({"tune.constraint_weight", FormatNumber(problem.objective.constraint_weight)})
      .Doc("1", "penalty residual per unit of relative violation of a limit");
  table_.Add({"tune.searches", std::to_string(options.searches)})
      .Doc("1", "independent searches per controller at most (they stop when tune.agreeing agree)");
  table_.Add({"tune.agreeing", std::to_string(options.agreeing)})
      .Doc("1", "the searches whose lowest costs must agree");
  table_.Add({"tune.agreement", FormatNumber(options.agreement)})
      .Doc("1", "their relative spread at most");
  table_.Add({"tune.budget_growth", FormatNumber(options.budget_growth)})
      .Doc("1", "each pair of searches gets this times the last pair's global budget");
  table_.Add({"tune.work_limit_factor", FormatNumber(problem.objective.work_limit_factor)})
      .Doc("1",
           "a run stops after this many times the start gains' integrator steps on its member; 0: "
           "off");
  table_.Add({"tune.retry_other_method", problem.objective.retry_other_method ? "true" : "false",
              false, {"true", "false"}})
      .Doc("", "a run out of steps under Adams or BDF is run again with the other");
  for (const char* key : {"max_abs_u", "rms_u", "total_variation_per_s", "saturated_fraction"}) {
    const std::string name = key;
    table_.Add({"constraints." + name, "published", false})
        .Doc(name == "saturated_fraction"      ? "1"
             : name == "total_variation_per_s" ? "input's unit/s"
                                               : "input's unit",
             "an effort limit: published, none, or numbers (one for all inputs, or one each)");
  }
  table_.Add({"constraints.on", std::string(ToString(problem.constraints_on)), false,
              NamesOf<ConstraintScope>()})
      .Doc("", "the members the effort limits apply to");
  table_.Add({"constraints.tolerance", FormatNumber(problem.objective.limit_tolerance)})
      .Doc("1", "a limit counts as broken above limit times (1 + this)");
  table_.Add({"constraints.command_in_range", problem.command_in_range ? "true" : "false", false,
              {"true", "false"}})
      .Doc("", "the command before saturation stays in the input range on every member");
  const AdversarialOptions& adversarial = options.adversarial;
  table_.Add({"adversarial.mode", std::string(ToString(adversarial.mode)), false,
              NamesOf<AdversarialMode>()})
      .Doc("",
           "the worst-case search over the uncertainty box after tuning (check) or inside it "
           "(refine)");
  table_.Add({"adversarial.algorithm", adversarial.search.algorithm, false, GlobalAlgorithmNames()})
      .Doc("", "the worst-case search's NLopt algorithm");
  table_.Add({"adversarial.max_evaluations", std::to_string(adversarial.search.max_evaluations)})
      .Doc("1", "the worst-case search's budget per scenario");
  table_.Add({"adversarial.seed", std::to_string(adversarial.search.seed)})
      .Doc("1", "the worst-case search's seed");
  table_.Add({"adversarial.tolerance", FormatNumber(adversarial.tolerance)})
      .Doc("1", "a worst case counts when it exceeds the tuning set's by this, relative");
  table_.Add({"adversarial.max_rounds", std::to_string(adversarial.max_rounds)})
      .Doc("1", "refine: rounds of worst-case search and re-tuning");
  table_.Add({"adversarial.refine_evaluations", std::to_string(adversarial.refine_evaluations)})
      .Doc("1", "refine: the global budget of each re-tuning; 0: half of global.max_evaluations");
}

void TuneLoader::DeclareStages() {
  const TuningOptions options;
  DeclareControllerOptions();
  const GlobalSearchOptions global;
  table_.Add({"global.algorithm", global.algorithm, false, GlobalAlgorithmNames()})
      .Doc("", "the global stage's NLopt algorithm");
  table_.Add({"global.max_evaluations", std::to_string(global.max_evaluations)})
      .Doc("1", "the first search's global budget (exploration included)");
  table_.Add({"global.max_time_s", FormatNumber(global.max_time_s)})
      .Doc("s", "the global stage's wall-clock budget");
  table_.Add({"global.xtol_rel", FormatNumber(global.xtol_rel)})
      .Doc("1", "NLopt's relative step tolerance; 0: never stop on a small step");
  table_.Add({"global.population", std::to_string(global.population)})
      .Doc("1", "the population of CRS2/ESCH/ISRES; 0: NLopt's default");
  table_.Add({"global.restarts", std::to_string(global.restarts)})
      .Doc("1", "independent runs sharing one search's budget");
  {
    std::vector<std::string> explore = {"none"};
    for (const auto& name : GlobalAlgorithmNames()) explore.push_back(name);
    table_.Add({"global.explore", global.explore_algorithm.empty() ? "none" : global.explore_algorithm,
                false, explore})
        .Doc("", "an exploration before the search (none: no exploration)");
  }
  table_.Add({"global.explore_fraction", FormatNumber(global.explore_fraction)})
      .Doc("1", "the exploration's share of the global budget");
  table_.Add({"global.explore_controllers", "all", false})
      .Doc("", "the controllers that explore (all, or names)");
  const LocalRefineOptions local;
  table_.Add({"local.enabled", options.local_enabled ? "true" : "false", false, {"true", "false"}})
      .Doc("", "the Ceres stage after the global one");
  table_.Add({"local.starts", std::to_string(global.candidates)})
      .Doc("1", "local starts from the best global points");
  table_.Add({"local.start_separation", FormatNumber(global.candidate_separation)})
      .Doc("1", "the least distance between starts, in the search's unit box");
  table_.Add({"local.max_iterations", std::to_string(local.max_iterations)})
      .Doc("1", "Ceres iterations per start");
  table_.Add({"local.function_tolerance", FormatNumber(local.function_tolerance)})
      .Doc("1", "Ceres' relative cost-change tolerance");
  table_.Add({"local.relative_step", FormatNumber(local.relative_step)})
      .Doc("1", "the relative step of the numeric derivatives");
  table_.Add({"local.rel_tol", FormatNumber(options.local_rel_tol)})
      .Doc("1",
           "the integrator's relative tolerance in the local stage (tuned and published sets are "
           "compared at it)");
  table_.Add({"local.abs_tol", FormatNumber(options.local_abs_tol)})
      .Doc("1", "the integrator's absolute tolerance in the local stage");
  table_.Add({"tune.accuracy_check", options.accuracy_check ? "true" : "false", false,
              {"true", "false"}})
      .Doc("", "the accuracy guard: every reported cost again at tighter tolerances");
  table_.Add({"tune.accuracy_factor", FormatNumber(options.accuracy_factor)})
      .Doc("1", "the guard's tolerances, relative to the run's");
  table_.Add({"tune.accuracy_bound", FormatNumber(options.accuracy_bound)})
      .Doc("1", "the largest relative difference the guard accepts");
  std::vector<std::string> fallbacks = LocalAlgorithmNames();
  fallbacks.push_back("none");
  table_.Add({"local.fallback", options.local_fallback, false, fallbacks})
      .Doc("", "the derivative-free NLopt method where Ceres cannot start (none: no fallback)");
  table_.Add({"local.polish_evaluations", std::to_string(options.polish_evaluations)})
      .Doc("1", "the polish's budget; 0: no polish");
  table_.Add({"local.polish_algorithm", options.polish_algorithm, false, LocalAlgorithmNames()})
      .Doc("", "the polish's NLopt algorithm");
  table_.Add({"local.polish_step", FormatNumber(options.polish_step)})
      .Doc("1", "the polish's initial step, in the search's unit box");
  table_.Add({"local.polish_form", options.polish_constrained ? "constrained" : "penalty", false,
              {"penalty", "constrained"}})
      .Doc("", "limits as penalties or as NLopt constraints in the polish");
  table_.Add({"local.polish_starts", options.polish_every_start ? "every" : "best", false,
              {"best", "every"}})
      .Doc("", "polish the best local end point or every one");
  const ParetoOptions pareto;
  table_.Add({"pareto.enabled", pareto.enabled ? "true" : "false", false, {"true", "false"}})
      .Doc("", "the Pareto sweep of cost against effort after tuning");
  table_.Add({"pareto.measure", std::string(ToString(pareto.measure)), false, NamesOf<EffortMeasure>()})
      .Doc("", "the effort measure of the sweep");
  std::vector<std::string> factors;
  for (double f : pareto.factors) factors.push_back(FormatNumber(f));
  table_.Add({"pareto.factors", JoinWords(factors), false})
      .Doc("1", "the effort limits of the sweep, as factors of the tuned set's effort");
  table_.Add({"pareto.max_iterations", std::to_string(pareto.max_iterations)})
      .Doc("1", "local iterations per point of the sweep");
  table_.Add({"pareto.on_unreached", pareto.stop_at_unreached ? "stop" : "continue", false,
              {"stop", "continue"}})
      .Doc("", "what the sweep does after a limit it cannot reach");
}

// Search ranges of every controller that can drive this plant's chain order.
void TuneLoader::DeclareBounds(const PlantEntry& plant) {
  const LawContext context = LawContextOf(plant);
  for (const auto& entry : ControllerTable()) {
    try {
      laws_[std::string(entry.name)] = entry.make(context, ControllerOptions{});
    } catch (const ConfigError&) {
      continue;  // this law does not support the plant's order
    }
    for (const auto& g : laws_[std::string(entry.name)]->gain_specs()) {
      table_.Add({"bounds." + std::string(entry.name) + "." + g.name,
                  FormatNumber(g.search_lower) + " " + FormatNumber(g.search_upper), false})
          .Doc(g.unit, "the gain's search range (lower upper), inside its admissible range");
      table_.Add({"scale." + std::string(entry.name) + "." + g.name,
                  std::string(ToString(g.log_scale ? GainScale::kLog : GainScale::kLinear)), false,
                  NamesOf<GainScale>()})
          .Doc("", "the coordinate the gain is searched in");
    }
    // Where the law's search starts: "" for its published gains (else the box's centre), or
    // every gain as NAME=VALUE (tune --start-from writes these from a gains.json).
    table_.Add({"start." + std::string(entry.name), "", false})
        .Doc("",
             "where the law's search starts: empty for its published gains, or every gain as "
             "NAME=VALUE");
  }
}

void TuneLoader::DeclareSimulationAndHeldOut(const PlantEntry& plant) {
  DeclareSimulation(plant);
  const HeldOutOptions held_out;
  table_.Add({"held_out.members", std::to_string(held_out.members)})
      .Doc("1", "held-out true plants per scenario, for the report");
  table_.Add({"held_out.seed", std::to_string(held_out.seed)})
      .Doc("1", "the held-out points' seed");
  // A declared held-out range; else, for a truth deviation, its uncertainty range (Latin
  // hypercube points inside it, disjoint from the tuning set's corners and grid); else fixed.
  const auto held_out_text = [](const ParamSpec& spec) {
    if (!std::isnan(spec.held_out_lower)) {
      return FormatNumber(spec.held_out_lower) + " " + FormatNumber(spec.held_out_upper);
    }
    if (!std::isnan(spec.uncertainty_lower) && spec.uncertainty_lower < spec.uncertainty_upper) {
      return FormatNumber(spec.uncertainty_lower) + " " + FormatNumber(spec.uncertainty_upper);
    }
    return FormatNumber(spec.default_value);
  };
  for (const auto& spec : plant.truth) {
    table_.Add({"held_out." + spec.name, held_out_text(spec), false})
        .Doc(spec.unit, "the held-out range of a truth deviation (lower upper) or one fixed value");
  }
  for (const auto& scenario : plant.scenarios) {
    for (const auto& spec : scenario.params) {
      table_.Add({"held_out." + scenario.name + "." + spec.name, held_out_text(spec), false})
          .Doc(spec.unit,
               "the held-out range of a scenario setting (lower upper) or one fixed value");
    }
  }
}

// Typed values, section by section; every violation is collected.
void TuneLoader::ReadPlantAndScenarios(const PlantEntry& plant) {
  TuneConfig& config = *config_;
  const auto scenario_names = ScenarioNames(plant);
  config.problem.plant_params = Params("plant", plant.params);
  AddSourced(ValidateValues(plant.params, config.problem.plant_params, "plant"));
  config.problem.scenario_names = Words("scenario.names");
  if (config.problem.scenario_names.empty()) {
    violations_.AddMessage(Where("scenario.names") + ": scenario.names is empty; valid choices are: " +
                           JoinNames(scenario_names));
  }
  for (const auto& n : config.problem.scenario_names) {
    if (std::find(scenario_names.begin(), scenario_names.end(), n) == scenario_names.end()) {
      violations_.AddMessage(Where("scenario.names") + ": scenario.names = " + ShownValue(Text("scenario.names")) +
                             " violates: " + n + " is not a scenario of " + plant.name +
                             "; valid choices are: " + JoinNames(scenario_names));
    }
  }
  for (const auto& spec : plant.truth) {
    const std::string key = "uncertainty." + spec.name;
    const auto range = Range(key, true);
    config.problem.uncertainty[spec.name] = range;
    if (std::isnan(range.first)) continue;
    for (double v : {range.first, range.second}) {
      Violations one;
      one.RequireInRange(key, v, spec.lower, spec.upper, spec.lower_open, spec.upper_open);
      AddSourced(one);
    }
  }
}

// scenario_set.<label> = name=value ...; only with tune.sampling = list (the values' rules are
// ValidateTuningProblem's).
void TuneLoader::ReadScenarioList() {
  TuningProblem& problem = config_->problem;
  const auto labels = Words("scenario_set.members");
  if (problem.sampling != Sampling::kList) {
    if (given_.count("scenario_set.members") != 0 && !labels.empty()) {
      violations_.AddMessage(Where("scenario_set.members") + ": scenario_set.members = " +
                             Text("scenario_set.members") + " is given but tune.sampling = " +
                             Text("tune.sampling") + " (set tune.sampling = list to use it)");
    }
    return;
  }
  std::set<std::string> seen;
  for (const auto& label : labels) {
    const std::string key = "scenario_set." + label;
    if (label == "nominal") {
      violations_.AddMessage(Where("scenario_set.members") + ": scenario_set.members = " +
                             Text("scenario_set.members") + " violates: \"nominal\" is the " +
                             "reserved label of the nominal point, always the list's first member; " +
                             "name the member otherwise");
      continue;
    }
    if (!seen.insert(label).second) {
      violations_.AddMessage(Where("scenario_set.members") + ": scenario_set.members = " +
                             Text("scenario_set.members") + " violates: each label once (\"" +
                             label + "\" is given twice)");
      continue;
    }
    ListedMember m{label, {}};
    for (const auto& word : Words(key)) {
      const auto eq = word.find('=');
      double value = 0;
      if (eq == std::string::npos || eq == 0 || !ParseNumber(word.substr(eq + 1), &value)) {
        violations_.AddMessage(Where(key) + ": " + key + " = " + ShownValue(Text(key)) + " violates: " +
                               "NAME=VALUE pairs of truth deviations (e.g. m2_scale=1.2), "
                               "separated by spaces; \"" + word + "\" is not one");
        continue;
      }
      if (!m.truth.emplace(word.substr(0, eq), value).second) {
        violations_.AddMessage(Where(key) + ": " + key + " sets " + word.substr(0, eq) + " twice");
      }
    }
    problem.listed.push_back(std::move(m));
  }
}

void TuneLoader::ReadTuning() {
  TuneConfig& config = *config_;
  const TuningProblem problem;
  const TuningOptions options;
  config.problem.controllers = Words("tune.controllers");
  if (config.problem.controllers.empty()) {
    violations_.AddMessage(Where("tune.controllers") + ": tune.controllers is empty; valid choices are: " +
                           JoinNames(ControllerNames()));
  }
  for (const auto& n : config.problem.controllers) {
    if (laws_.count(n) == 0) {
      violations_.AddMessage(Where("tune.controllers") + ": tune.controllers = " +
                             Text("tune.controllers") + " violates: valid choices are: " +
                             JoinNames(LawNames()));
    }
  }
  config.folder = Text("tune.folder");
  const bool simple_name =
      std::all_of(config.folder.begin(), config.folder.end(),
                  [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'; });
  if (!simple_name) {
    violations_.AddMessage(Where("tune.folder") + ": tune.folder = " + ShownValue(config.folder) +
                           " violates: a folder name of letters, digits, _ and - (or empty)");
  }
  config.problem.sampling = Choice("tune.sampling", problem.sampling, &ParseName<Sampling>);
  ReadScenarioList();
  config.problem.grid_points = static_cast<int>(Whole("tune.grid_points", 2, 100, problem.grid_points));
  config.problem.random_samples =
      static_cast<int>(Whole("tune.random_samples", 1, 100000, problem.random_samples));
  config.problem.sampling_seed = static_cast<unsigned>(Whole("tune.seed", 0, 4294967295L, options.global.seed));
  config.options.global.seed = config.problem.sampling_seed;
  config.problem.objective.aggregation =
      Choice("tune.aggregation", problem.objective.aggregation, &ParseName<Aggregation>);
  config.problem.objective.cvar_level = Number("tune.cvar_level");
  config.problem.objective.failure_penalty = Number("tune.failure_penalty");
  config.problem.objective.constraint_weight = Number("tune.constraint_weight");
  config.problem.objective.work_limit_factor = Number("tune.work_limit_factor");
  config.problem.objective.retry_other_method = Text("tune.retry_other_method") == "true";
  // (The rules on the tuning's options are FindViolations(TuningOptions)': ValidateOptions.)
  config.options.searches = static_cast<int>(Whole("tune.searches", 1, 100, options.searches));
  config.options.agreeing = static_cast<int>(Whole("tune.agreeing", 2, 100, options.agreeing));
  config.options.agreement = Number("tune.agreement");
  config.options.budget_growth = Number("tune.budget_growth");
  config.problem.normalise = Text("tune.normalisation") == "published";
  config.problem.objective.measure =
      Choice("tune.objective", problem.objective.measure, &ParseName<ErrorMeasure>);
  for (const auto& scenario : config.problem.scenario_names) {
    Requirements q;
    double* fields[] = {&q.overshoot,  &q.settling_time_s,    &q.settling_band,
                        &q.max_error,  &q.max_error_after_s,  &q.final_error};
    bool any = false;
    for (std::size_t k = 0; k < 6; ++k) {
      const std::string key = "requirements." + scenario + "." + kRequirementKeys[k];
      if (table_.Find(key) == nullptr) continue;  // not a scenario of this plant (reported above)
      const std::string text = Text(key);
      if (text == "none") continue;
      double v = 0;
      if (!ParseNumber(text, &v) || !(v >= 0)) {
        violations_.AddMessage(Where(key) + ": " + key + " = " + ShownValue(text) +
                               " violates: none or a number >= 0");
        continue;
      }
      *fields[k] = v;
      any = any || std::string(kRequirementKeys[k]) != "max_error_after_s";
    }
    // A settling time needs its band; the message names where the settling time was given.
    const std::string settling = "requirements." + scenario + ".settling_time_s";
    const std::string band = "requirements." + scenario + ".settling_band";
    if (!std::isnan(q.settling_time_s) && std::isnan(q.settling_band)) {
      violations_.AddMessage(Where(settling) + ": " + settling + " = " + ShownValue(Text(settling)) +
                             " needs " + band + " (> 0, output unit), which is not given");
      continue;
    }
    if (any) config.problem.requirements[scenario] = q;
  }
  config.options.threads = static_cast<int>(Whole("tune.threads", 1, 1024, options.threads));
  const int inputs = static_cast<int>(config.problem.plant->inputs.size());
  config.problem.max_abs_u = Limit("constraints.max_abs_u", inputs);
  config.problem.rms_u = Limit("constraints.rms_u", inputs);
  config.problem.total_variation_per_s = Limit("constraints.total_variation_per_s", inputs);
  config.problem.saturated_fraction = Limit("constraints.saturated_fraction", inputs);
  config.problem.command_in_range = Text("constraints.command_in_range") == "true";
  config.problem.constraints_on =
      Choice("constraints.on", problem.constraints_on, &ParseName<ConstraintScope>);
  config.problem.objective.limit_tolerance = Number("constraints.tolerance");
  AdversarialOptions& adversarial = config.options.adversarial;
  adversarial.mode = Choice("adversarial.mode", options.adversarial.mode, &ParseName<AdversarialMode>);
  adversarial.search.algorithm = Text("adversarial.algorithm");
  adversarial.search.max_evaluations = Whole("adversarial.max_evaluations", 1, 100000000,
                                             options.adversarial.search.max_evaluations);
  adversarial.search.seed = static_cast<unsigned>(
      Whole("adversarial.seed", 0, 4294967295L, options.adversarial.search.seed));
  adversarial.tolerance = Number("adversarial.tolerance");
  adversarial.max_rounds =
      static_cast<int>(Whole("adversarial.max_rounds", 1, 100, options.adversarial.max_rounds));
  adversarial.refine_evaluations = Whole("adversarial.refine_evaluations", 0, 100000000,
                                         options.adversarial.refine_evaluations);
  AddSourced(FindViolations(config.problem.objective));
}

// The keys of the search stages that [search.<controller>] may replace: every global.* and
// local.* key but global.explore_controllers (itself a choice per controller) and the local
// stage's tolerances (the tuned and published sets are compared at them).
bool IsStageKey(const std::string& key) {
  return (key.rfind("global.", 0) == 0 || key.rfind("local.", 0) == 0) &&
         key != "global.explore_controllers" && key != "local.rel_tol" && key != "local.abs_tol";
}

std::string StagePrefix(const std::string& controller) { return "search." + controller + "."; }

// search.<controller>.<a global or local key that is not a stage key>: why it is not one.
std::string TuneLoader::UnknownKeyHint(const std::string& key) const {
  if (key.rfind("search.", 0) != 0) return "";
  const std::size_t dot = key.find('.', 7);
  if (dot == std::string::npos) return "";
  const std::string base = key.substr(dot + 1);
  if (base == "local.rel_tol" || base == "local.abs_tol") {
    return " (" + base + " is shared by every controller: the tuned and published sets are "
           "compared at the local tolerances; give it in [local])";
  }
  if (base == "global.explore_controllers") {
    return " (give the controllers to explore in [global] explore_controllers)";
  }
  return "";
}

// search.<law>.<stage key>, for every law and stage key, defaulting to the stage key's value.
void TuneLoader::DeclareControllerStages() {
  std::vector<KeyDecl> stage_keys;
  for (const auto& decl : table_.keys()) {
    if (IsStageKey(decl.key)) stage_keys.push_back(decl);
  }
  for (const auto& [name, law] : laws_) {
    for (KeyDecl decl : stage_keys) {
      decl.default_text = Text(decl.key);
      decl.key = StagePrefix(name) + decl.key;
      decl.inherited = true;
      table_.Add(std::move(decl));
    }
  }
}

// The search stages, from the keys KEY(k) (k itself, or its per-controller replacement); the
// local tolerances, which are not replaced per controller, are ReadStages'.
void TuneLoader::ReadSearchStages(const std::string& prefix, SearchStages* stages) {
  const auto key = [&](const std::string& k) { return IsStageKey(k) ? prefix + k : k; };
  const SearchStages defaults;
  GlobalSearchOptions& global = stages->global;
  global.algorithm = Text(key("global.algorithm"));
  global.max_evaluations =
      Whole(key("global.max_evaluations"), 1, 100000000, defaults.global.max_evaluations);
  global.max_time_s = Number(key("global.max_time_s"));
  global.xtol_rel = Number(key("global.xtol_rel"));
  global.population = Whole(key("global.population"), 0, 100000, defaults.global.population);
  global.restarts =
      static_cast<int>(Whole(key("global.restarts"), 1, 1000, defaults.global.restarts));
  global.explore_algorithm =
      Text(key("global.explore")) == "none" ? std::string() : Text(key("global.explore"));
  global.explore_fraction = Number(key("global.explore_fraction"));
  global.candidates =
      static_cast<int>(Whole(key("local.starts"), 1, 100, defaults.global.candidates));
  global.candidate_separation = Number(key("local.start_separation"));
  stages->local_enabled = Text(key("local.enabled")) == "true";
  stages->local.max_iterations = static_cast<int>(
      Whole(key("local.max_iterations"), 1, 10000, defaults.local.max_iterations));
  stages->local.function_tolerance = Number(key("local.function_tolerance"));
  stages->local.relative_step = Number(key("local.relative_step"));
  stages->local_fallback = Text(key("local.fallback"));
  stages->polish_evaluations =
      Whole(key("local.polish_evaluations"), 0, 1000000, defaults.polish_evaluations);
  stages->polish_algorithm = Text(key("local.polish_algorithm"));
  stages->polish_step = Number(key("local.polish_step"));
  stages->polish_every_start = Text(key("local.polish_starts")) == "every";
  stages->polish_constrained = Text(key("local.polish_form")) == "constrained";
  // The stages' rules (the algorithm names were checked with the key table).
  Violations kept;
  const Violations found = FindViolations(*stages, prefix);
  for (const auto& m : found.messages()) {
    bool choice = false;
    for (const char* k : {"global.algorithm =", "global.explore =", "local.fallback =",
                          "local.polish_algorithm ="}) {
      choice = choice || m.rfind(prefix + k, 0) == 0;
    }
    if (!choice) kept.AddMessage(m);
  }
  AddSourced(kept);
}

void TuneLoader::ReadStages() {
  TuneConfig& config = *config_;
  config.problem.controller_options = ReadControllerOptions();
  ReadSearchStages("", &config.options);  // (the seed is tune.seed: ReadTuning)
  config.options.local_rel_tol = Number("local.rel_tol");
  config.options.local_abs_tol = Number("local.abs_tol");
  // Per controller, where any of its search.<law>.* keys is given. A rule that only its inherited
  // values break was reported under the default keys above: a message that is the same with the
  // prefix taken out (and its source, which may differ) is dropped, every other one kept (also
  // one that an own key switches on, e.g. local.polish_evaluations for local.polish_form).
  const auto rule = [](const std::string& message, const std::string& prefix) {
    std::string text = message.substr(message.find(": ") + 2);
    for (auto at = text.find(prefix); !prefix.empty() && at != std::string::npos;
         at = text.find(prefix)) {
      text.erase(at, prefix.size());
    }
    return text;
  };
  std::set<std::string> reported;
  for (const auto& m : violations_.messages()) reported.insert(rule(m, ""));
  for (const auto& [name, law] : laws_) {
    const std::string prefix = StagePrefix(name);
    const bool any_given = std::any_of(given_.begin(), given_.end(), [&](const auto& entry) {
      return entry.first.rfind(prefix, 0) == 0;
    });
    if (!any_given) continue;
    Violations before = std::move(violations_);
    violations_ = Violations();
    SearchStages stages = config.options;
    ReadSearchStages(prefix, &stages);
    for (const auto& m : violations_.messages()) {
      if (reported.count(rule(m, prefix)) == 0) before.AddMessage(m);
    }
    violations_ = std::move(before);
    config.options.controller_stages[name] = stages;
  }
  if (Text("global.explore_controllers") != "all") {
    config.options.explore_controllers = Words("global.explore_controllers");
    // Names of controllers this run does not tune are allowed (the config may be run with
    // another tune.controllers); unknown names are not.
    for (const auto& name : config.options.explore_controllers) {
      if (laws_.count(name) == 0) {
        violations_.AddMessage(Where("global.explore_controllers") +
                               ": global.explore_controllers = " +
                               Text("global.explore_controllers") +
                               " violates: all, or controller names (" + JoinNames(LawNames()) + ")");
        config.options.explore_controllers.clear();  // (reported once, here)
        break;
      }
    }
  }
  {
    ParetoOptions& pareto = config.options.pareto;
    pareto.enabled = Text("pareto.enabled") == "true";
    const auto names = NamesOf<EffortMeasure>();
    if (std::find(names.begin(), names.end(), Text("pareto.measure")) != names.end()) {
      pareto.measure = ParseName<EffortMeasure>(Text("pareto.measure"), "pareto.measure");
    }
    pareto.max_iterations =
        static_cast<int>(Whole("pareto.max_iterations", 1, 1000, pareto.max_iterations));
    pareto.stop_at_unreached = Text("pareto.on_unreached") == "stop";
    pareto.factors.clear();
    bool valid = !Words("pareto.factors").empty();
    for (const auto& word : Words("pareto.factors")) {
      double f = 0;
      valid = valid && ParseNumber(word, &f) && std::isfinite(f) && f > 0;
      pareto.factors.push_back(f);
    }
    if (!valid) {
      violations_.AddMessage(Where("pareto.factors") + ": pareto.factors = " +
                             Text("pareto.factors") +
                             " violates: one or more numbers > 0 (limit / reference value)");
      pareto.factors = ParetoOptions{}.factors;  // (reported once, here)
    }
  }
  config.options.accuracy_check = Text("tune.accuracy_check") == "true";
  config.options.accuracy_factor = Number("tune.accuracy_factor");
  config.options.accuracy_bound = Number("tune.accuracy_bound");
  AddSourced(FindOwnViolations(config.options));
  for (const auto& [name, law] : laws_) {
    for (const auto& g : law->gain_specs()) {
      const std::string key = "bounds." + name + "." + g.name;
      config.problem.bounds[name][g.name] = Range(key, false);
      const std::string scale_key = "scale." + name + "." + g.name;
      config.problem.scales[name][g.name] = Choice(
          scale_key, g.log_scale ? GainScale::kLog : GainScale::kLinear, &ParseName<GainScale>);
    }
    ReadStart(name, *law);
  }
}

// start.<law> = NAME=VALUE ...: every gain of the law once, each a finite number inside its
// search range (the global stage works in the box; a start outside it would be moved silently).
void TuneLoader::ReadStart(const std::string& name, const Controller& law) {
  const std::string key = "start." + name;
  const auto words = Words(key);
  if (words.empty()) return;
  const auto& specs = law.gain_specs();
  Gains gains = Gains::Constant(static_cast<Eigen::Index>(specs.size()), std::nan(""));
  std::vector<std::string> names;
  for (const auto& g : specs) names.push_back(g.name);
  const auto fail = [&](const std::string& rule) {
    violations_.AddMessage(Where(key) + ": " + key + " = " + ShownValue(Text(key)) + " violates: " + rule);
  };
  for (const auto& word : words) {
    const std::size_t eq = word.find('=');
    const std::string gain = word.substr(0, eq);
    const auto at = std::find(names.begin(), names.end(), gain);
    double value = 0;
    if (eq == std::string::npos || at == names.end()) {
      fail("each word is GAIN=VALUE with GAIN one of " + JoinNames(names) + " (\"" + word + "\")");
      return;
    }
    if (!ParseNumber(word.substr(eq + 1), &value) || !std::isfinite(value)) {
      fail(gain + " needs a finite number (\"" + word + "\")");
      return;
    }
    gains[at - names.begin()] = value;
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    const double v = gains[static_cast<Eigen::Index>(i)];
    const auto range = config_->problem.bounds[name][names[i]];
    if (std::isnan(v)) {
      fail("every gain needs a value; " + names[i] + " has none");
      return;
    }
    if (v < range.first || v > range.second) {
      fail(names[i] + " = " + FormatNumber(v) + " is outside bounds." + name + "." + names[i] +
           " = [" + FormatNumber(range.first) + ", " + FormatNumber(range.second) +
           "]; widen the bounds to start there");
      return;
    }
  }
  config_->problem.start[name] = gains;
}

void TuneLoader::ReadSimulationAndHeldOut(const PlantEntry& plant) {
  TuneConfig& config = *config_;
  const HeldOutOptions held_out;
  config.problem.simulation = ReadSimulation();
  AddSourced(FindViolations(config.problem.simulation, "simulation"));
  config.problem.held_out.members = static_cast<int>(Whole("held_out.members", 2, 10000, held_out.members));
  config.problem.held_out.seed = static_cast<unsigned>(Whole("held_out.seed", 0, 4294967295L, held_out.seed));
  const auto held_out_range = [&](const std::string& key, const ParamSpec& spec) {
    const auto range = Range(key, true);
    for (double v : {range.first, range.second}) {
      if (std::isnan(v)) break;
      Violations one;
      one.RequireInRange(key, v, spec.lower, spec.upper, spec.lower_open, spec.upper_open);
      AddSourced(one);
    }
    return range;
  };
  for (const auto& spec : plant.truth) {
    config.problem.held_out.truth[spec.name] = held_out_range("held_out." + spec.name, spec);
  }
  for (const auto& scenario : plant.scenarios) {
    for (const auto& spec : scenario.params) {
      config.problem.held_out.settings[scenario.name][spec.name] =
          held_out_range("held_out." + scenario.name + "." + spec.name, spec);
    }
  }
}

TuneConfig TuneLoader::Load() {
  TuneConfig config;
  config_ = &config;
  config.source = source_;
  config.problem.plant = &ReadPlant();
  const PlantEntry& plant = *config.problem.plant;
  DeclarePlantAndScenarios(plant);
  DeclareTuning(plant);
  DeclareStages();
  DeclareBounds(plant);
  DeclareControllerStages();
  DeclareSimulationAndHeldOut(plant);
  CheckKnownKeys();
  ReadPlantAndScenarios(plant);
  ReadTuning();
  ReadStages();
  ReadSimulationAndHeldOut(plant);
  violations_.ThrowIfAny();
  config.effective = Effective();
  try {
    ValidateTuningProblem(config.problem, config.options.threads);
  } catch (const ConfigError& e) {
    throw ConfigError(Sourced(e.what()));
  }
  return config;
}

}  // namespace

std::string OutputFolder(const TuneConfig& config, const std::string& out, bool several) {
  const std::string below =
      config.problem.plant->name + (config.folder.empty() ? "" : "/" + config.folder);
  if (out.empty()) return "results/" + below;
  return several ? out + "/" + below : out;
}

TuneConfig LoadTuneConfig(const std::string& path, const std::vector<std::string>& overrides) {
  return TuneLoader(ResolveConfigPath(path), overrides).Load();
}

std::vector<KeyDescription> DescribeTuneKeys(const std::string& path,
                                             const std::vector<std::string>& overrides) {
  return DescribeKeysOf<TuneLoader>(ResolveConfigPath(path), overrides);
}

namespace {

TuneConfig LoadStored(const std::vector<ConfigEntry>& stored, const std::string& source) {
  try {
    return TuneLoader(WithBehaviourOfOlderFiles(stored), source).Load();
  } catch (const ConfigError& e) {
    // Each line names `source` (the file the values came from).
    throw ConfigError(std::string(e.what()) + "\n(" + source +
                      ": the effective config it stores is not valid here)");
  }
}

}  // namespace

TuneConfig LoadStoredTuneConfig(const TuningResult& result, const std::string& source) {
  return LoadStored(result.effective_config, source);
}

std::vector<ConfigEntry> WithBehaviourOfOlderFiles(std::vector<ConfigEntry> stored) {
  const std::pair<const char*, const char*> older[] = {
      {kStiffSwitchKey, "0"}, {"tune.searches", "1"}, {"tune.budget_growth", "1"}};
  for (const auto& [key, value] : older) {
    const bool has = std::any_of(stored.begin(), stored.end(),
                                 [&](const ConfigEntry& e) { return e.key == key; });
    if (!has) stored.push_back({key, value, true});
  }
  return stored;
}

std::vector<ConfigEntry> CompletedEffectiveConfig(const std::vector<ConfigEntry>& stored,
                                                  const std::string& source) {
  return LoadStored(stored, source).effective;
}

std::vector<std::string> BudgetOverrides(const TuneConfig& config, long budget,
                                         const std::vector<std::string>& given) {
  const auto set_by_user = [&](const std::string& key) {
    for (const auto& s : given) {
      if (s.compare(0, key.size() + 1, key + "=") == 0) return true;
    }
    return false;
  };
  if (!(budget >= 1 && budget <= 1000000000)) {
    throw ConfigError("--budget = " + std::to_string(budget) + " violates: 1 <= --budget <= 1e9");
  }
  if (set_by_user("global.max_evaluations")) {
    throw ConfigError("--budget violates: --set global.max_evaluations gives the same budget; "
                      "give one of them");
  }
  double configured = 0;
  for (const auto& e : config.effective) {
    if (e.key == "global.max_evaluations") configured = std::stod(e.value);
  }
  SMCTUNE_CHECK(configured >= 1);
  const double factor = static_cast<double>(budget) / configured;
  // The keys scaled, by their name after an optional "search.<controller>." prefix.
  const std::vector<std::string> scaled = {"global.max_evaluations", "local.max_iterations",
                                           "local.polish_evaluations", "pareto.max_iterations",
                                           "adversarial.max_evaluations",
                                           "adversarial.refine_evaluations"};
  std::vector<std::string> overrides = {"global.max_evaluations=" + std::to_string(budget)};
  for (const auto& e : config.effective) {
    const bool per_controller = e.key.rfind("search.", 0) == 0;
    const std::string name =
        per_controller ? e.key.substr(e.key.find('.', 7) + 1) : e.key;  // after search.<c>.
    if (std::find(scaled.begin(), scaled.end(), name) == scaled.end()) continue;
    if ((!per_controller && name == "global.max_evaluations") || set_by_user(e.key)) continue;
    const double value = std::stod(e.value);
    if (value == 0) continue;  // none
    const long scaled_value = std::max(1L, std::lround(factor * value));
    overrides.push_back(e.key + "=" + std::to_string(scaled_value));
  }
  return overrides;
}

}  // namespace smctune
