#include "smctune/tuning/tuning_problem.h"

#include <algorithm>
#include <set>
#include <cmath>

#include "smctune/controllers/controller_table.h"
#include "smctune/core/config_error.h"
#include "smctune/sim/simulate.h"
#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/search_space.h"

namespace smctune {

double TuningSetSize(const TuningProblem& c) {
  int d = 0;
  for (const auto& [name, range] : c.uncertainty) d += range.first < range.second ? 1 : 0;
  switch (c.sampling) {
    case Sampling::kCorners: return 1 + std::pow(2.0, d);
    case Sampling::kGrid: return 1 + std::pow(static_cast<double>(c.grid_points), d);
    case Sampling::kRandom: return 1 + static_cast<double>(c.random_samples);
    case Sampling::kList: return 1 + static_cast<double>(c.listed.size());
  }
  return 1;
}

std::pair<double, double> DefaultHeldOutRange(const ParamSpec& spec) {
  if (!std::isnan(spec.held_out_lower)) return {spec.held_out_lower, spec.held_out_upper};
  if (!std::isnan(spec.uncertainty_lower) && spec.uncertainty_lower < spec.uncertainty_upper) {
    return {spec.uncertainty_lower, spec.uncertainty_upper};
  }
  return {spec.default_value, spec.default_value};
}

Violations FindViolations(const SearchStages& s, const std::string& prefix) {
  Violations v;
  const Violations found = FindViolations(s.global, prefix + "global");
  for (const auto& m : found.messages()) {
    // The global stage's candidates are the local.starts key (checked below).
    if (m.rfind(prefix + "global.candidate", 0) != 0) v.AddMessage(m);
  }
  v.RequireWhole(prefix + "local.starts", s.global.candidates, 1, 100);
  v.RequireInRange(prefix + "local.start_separation", s.global.candidate_separation, 0.0, 1.0,
                   true, false);
  v.Append(FindViolations(s.local, prefix + "local"));
  const auto locals = LocalAlgorithmNames();
  const auto known = [&](const std::string& name) {
    return std::find(locals.begin(), locals.end(), name) != locals.end();
  };
  if (s.local_fallback != "none" && !known(s.local_fallback)) {
    v.Add(prefix + "local.fallback", s.local_fallback,
          "valid choices are: none, " + JoinNames(locals));
  }
  if (!known(s.polish_algorithm)) {
    v.Add(prefix + "local.polish_algorithm", s.polish_algorithm,
          "valid choices are: " + JoinNames(locals));
  }
  v.RequireWhole(prefix + "local.polish_evaluations", static_cast<double>(s.polish_evaluations),
                 0, 1000000);
  v.RequireInRange(prefix + "local.polish_step", s.polish_step, 0.0, 1.0, true, false);
  // (Only where the polish runs: a config may keep the form with the polish off.)
  if (s.polish_constrained && s.polish_evaluations > 0 && s.polish_algorithm != "LN_COBYLA") {
    v.Add(prefix + "local.polish_form", "constrained",
          prefix + "local.polish_algorithm = LN_COBYLA (NLopt's derivative-free local method " +
              "with inequality constraints), not " + s.polish_algorithm);
  }
  return v;
}

double SearchBudget(long budget, double growth, int k) {
  return std::round(static_cast<double>(budget) * std::pow(growth, k / 2));
}

namespace {

constexpr const char* kLastBudgetRule =
    "global.max_evaluations x tune.budget_growth^floor((tune.searches - 1) / 2) <= 1e8 (the "
    "last search's global budget)";

// Whether the last search's budget exceeds kMaxSearchBudget (with the searches, their growth
// and the budget each in its own range).
bool LastBudgetTooLarge(const TuningOptions& o) {
  return o.budget_growth >= 1 && o.budget_growth <= 16 && o.searches >= 1 && o.searches <= 100 &&
         o.global.max_evaluations >= 1 &&
         SearchBudget(o.global.max_evaluations, o.budget_growth, o.searches - 1) > kMaxSearchBudget;
}

}  // namespace

Violations FindOwnViolations(const TuningOptions& o) {
  Violations v;
  RequireTolerances("local.rel_tol", o.local_rel_tol, "local.abs_tol", o.local_abs_tol, &v);
  v.RequireWhole("tune.searches", o.searches, 1, 100);
  v.RequireWhole("tune.agreeing", o.agreeing, 2, 100);
  v.RequireInRange("tune.agreement", o.agreement, 0.0, 1.0, true, true);
  v.RequireInRange("tune.budget_growth", o.budget_growth, 1.0, 16.0, false, false);
  if (LastBudgetTooLarge(o)) v.Add("tune.budget_growth", o.budget_growth, kLastBudgetRule);
  if (o.searches > 1 && o.agreeing > o.searches && o.agreeing <= 100) {
    v.Add("tune.agreeing", static_cast<double>(o.agreeing),
          "at most tune.searches = " + std::to_string(o.searches) + " (the searches that must agree)");
  }
  const AdversarialOptions& a = o.adversarial;
  const Violations found = FindViolations(a.search, "adversarial");
  for (const auto& m : found.messages()) {
    // Only the adversary's own keys (its candidates and exploration are not settable).
    if (m.rfind("adversarial.candidate", 0) != 0 && m.rfind("adversarial.explore", 0) != 0 &&
        m.rfind("adversarial.restarts", 0) != 0 && m.rfind("adversarial.population", 0) != 0) {
      v.AddMessage(m);
    }
  }
  if (!(a.tolerance >= 0 && std::isfinite(a.tolerance))) {
    v.Add("adversarial.tolerance", a.tolerance, "adversarial.tolerance >= 0");
  }
  v.RequireWhole("adversarial.max_rounds", a.max_rounds, 1, 100);
  v.RequireWhole("adversarial.refine_evaluations", static_cast<double>(a.refine_evaluations), 0,
                 100000000);
  v.RequireInRange("tune.accuracy_factor", o.accuracy_factor, 0.0, 1.0, true, true);
  v.RequirePositive("tune.accuracy_bound", o.accuracy_bound);
  v.RequireWhole("tune.threads", o.threads, 1, 1024);
  v.RequireWhole("pareto.max_iterations", o.pareto.max_iterations, 1, 1000);
  const auto& factors = o.pareto.factors;
  if (factors.empty() || std::any_of(factors.begin(), factors.end(),
                                     [](double f) { return !(std::isfinite(f) && f > 0); })) {
    std::vector<std::string> texts;
    for (double f : factors) texts.push_back(FormatNumber(f));
    v.Add("pareto.factors", texts.empty() ? "(none)" : JoinNames(texts),
          "one or more numbers > 0 (limit / reference value)");
  }
  for (const auto& name : o.explore_controllers) {
    const auto names = ControllerNames();
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      v.Add("global.explore_controllers", name,
            "all, or controller names (" + JoinNames(names) + ")");
    }
  }
  return v;
}

Violations FindViolations(const TuningOptions& o) {
  Violations v = FindViolations(static_cast<const SearchStages&>(o), "");
  std::set<std::string> reported(v.messages().begin(), v.messages().end());
  for (const auto& [name, stages] : o.controller_stages) {
    const std::string prefix = "search." + name + ".";
    const auto names = ControllerNames();
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      v.Add("search." + name, "(stages)", "a controller name (" + JoinNames(names) + ")");
      continue;
    }
    const Violations found = FindViolations(stages, prefix);
    for (const auto& m : found.messages()) {
      // A rule broken by a value the stages share with the default ones is reported once.
      std::string base = m;
      for (auto at = base.find(prefix); at != std::string::npos; at = base.find(prefix)) {
        base.erase(at, prefix.size());
      }
      if (reported.count(base) == 0) v.AddMessage(m);
    }
    TuningOptions own = o;
    own.global.max_evaluations = stages.global.max_evaluations;
    if (stages.global.max_evaluations > o.global.max_evaluations && LastBudgetTooLarge(own)) {
      v.Add(prefix + "global.max_evaluations", static_cast<double>(stages.global.max_evaluations),
            kLastBudgetRule);
    }
  }
  v.Append(FindOwnViolations(o));
  return v;
}

void ValidateTuningOptions(const TuningOptions& options) { FindViolations(options).ThrowIfAny(); }

namespace {

// The rules on the problem's fields that need nothing built (FindFieldViolations' part for one
// map of named ranges): every name one of `specs`, each range finite, lower <= upper, inside
// the admissible range.
void CheckRanges(const std::map<std::string, std::pair<double, double>>& ranges,
                 const std::vector<ParamSpec>& specs, const std::string& section,
                 const std::string& owner, Violations* v) {
  for (const auto& [name, range] : ranges) {
    const std::string key = section + "." + name;
    const auto spec = std::find_if(specs.begin(), specs.end(),
                                   [&, &n = name](const ParamSpec& s) { return s.name == n; });
    if (spec == specs.end()) {
      std::vector<std::string> names;
      for (const auto& s : specs) names.push_back(s.name);
      v->Add(key, FormatNumber(range.first) + " " + FormatNumber(range.second),
             "a name of " + owner + " (" + JoinNames(names) + ")");
      continue;
    }
    if (!(range.first <= range.second)) {
      v->Add(key, FormatNumber(range.first) + " " + FormatNumber(range.second), "lower <= upper");
      continue;
    }
    for (double value : {range.first, range.second}) {
      Violations one;
      one.RequireInRange(key, value, spec->lower, spec->upper, spec->lower_open, spec->upper_open);
      v->Append(one);
      if (!one.empty()) break;
    }
  }
}

// Every rule on the problem's own fields, with nothing built: what must hold before the
// scenario set, the controllers and the held-out set can be made at all.
Violations FindFieldViolations(const TuningProblem& c) {
  Violations v;
  const PlantEntry& plant = *c.plant;
  v.Append(ValidateValues(plant.params, c.plant_params, "plant"));
  if (c.scenario_names.empty()) {
    v.AddMessage("scenario.names is empty: name at least one scenario of " + plant.name);
  }
  std::set<std::string> seen;
  for (const auto& name : c.scenario_names) {
    const bool known = std::any_of(plant.scenarios.begin(), plant.scenarios.end(),
                                   [&](const ScenarioEntry& s) { return s.name == name; });
    if (!known) {
      std::vector<std::string> names;
      for (const auto& s : plant.scenarios) names.push_back(s.name);
      v.Add("scenario.names", name, "scenarios of " + plant.name + " (" + JoinNames(names) + ")");
    } else if (!seen.insert(name).second) {
      v.Add("scenario.names", name, "each scenario once");
    }
  }
  CheckRanges(c.uncertainty, plant.truth, "uncertainty", "the truth deviations of " + plant.name,
              &v);
  if (c.sampling == Sampling::kGrid) v.RequireWhole("tune.grid_points", c.grid_points, 2, 100);
  if (c.sampling == Sampling::kRandom) {
    v.RequireWhole("tune.random_samples", c.random_samples, 1, 100000);
  }
  if (c.controllers.empty()) {
    v.AddMessage("tune.controllers is empty; valid choices are: " + JoinNames(ControllerNames()));
  }
  const auto laws = ControllerNames();
  const auto is_law = [&](const std::string& name) {
    return std::find(laws.begin(), laws.end(), name) != laws.end();
  };
  std::set<std::string> tuned;
  for (const auto& name : c.controllers) {
    if (!is_law(name)) {
      v.Add("tune.controllers", name, "valid choices are: " + JoinNames(laws));
    } else if (!tuned.insert(name).second) {
      v.Add("tune.controllers", name, "each controller once");
    }
  }
  v.Append(FindViolations(c.controller_options, "controller"));
  // Per-controller maps: a law's name; gains, where they must match, are checked once the law
  // is built (FindGainViolations).
  const auto check_law = [&](const std::string& key, const std::string& name) {
    if (!is_law(name)) v.Add(key + "." + name, "(given)", "a controller name (" + JoinNames(laws) + ")");
  };
  for (const auto& entry : c.bounds) check_law("bounds", entry.first);
  for (const auto& entry : c.scales) check_law("scale", entry.first);
  for (const auto& entry : c.start) check_law("start", entry.first);
  v.Append(FindViolations(c.objective));
  const auto check_limit = [&](const char* key, const LimitSetting& limit) {
    if (limit.kind != LimitSetting::Kind::kValue) return;
    const std::size_t n = limit.values.size();
    std::vector<std::string> texts;
    for (double x : limit.values) texts.push_back(FormatNumber(x));
    if (n != 1 && n != plant.inputs.size()) {
      v.Add(std::string("constraints.") + key, texts.empty() ? "(no values)" : JoinNames(texts),
            "published, none, or numbers: one for every input or one per input (" +
                std::to_string(plant.inputs.size()) + ")");
    } else if (std::any_of(limit.values.begin(), limit.values.end(),
                           [](double x) { return !(x >= 0) || std::isnan(x); })) {
      v.Add(std::string("constraints.") + key, JoinNames(texts), "numbers >= 0");
    }
  };
  check_limit("max_abs_u", c.max_abs_u);
  check_limit("rms_u", c.rms_u);
  check_limit("total_variation_per_s", c.total_variation_per_s);
  check_limit("saturated_fraction", c.saturated_fraction);
  for (const auto& entry : c.requirements) {
    if (std::find(c.scenario_names.begin(), c.scenario_names.end(), entry.first) ==
        c.scenario_names.end()) {
      v.Add("requirements." + entry.first, "(given)", "a tuned scenario (scenario.names)");
    }
  }
  v.Append(FindViolations(c.simulation, "simulation"));
  v.RequireWhole("held_out.members", c.held_out.members, 2, 10000);
  CheckRanges(c.held_out.truth, plant.truth, "held_out", "the truth deviations of " + plant.name,
              &v);
  for (const auto& [scenario, ranges] : c.held_out.settings) {
    const auto entry = std::find_if(plant.scenarios.begin(), plant.scenarios.end(),
                                    [&, &n = scenario](const ScenarioEntry& s) { return s.name == n; });
    if (entry == plant.scenarios.end()) {
      v.Add("held_out." + scenario, "(ranges)", "a scenario of " + plant.name);
      continue;
    }
    CheckRanges(ranges, entry->params, "held_out." + scenario,
                "the settings of scenario " + scenario, &v);
  }
  return v;
}

// The start gains given per controller: one per gain, finite, inside the search box.
void FindGainViolations(const TuningProblem& c, const Controller& controller, Violations* v) {
  const std::string name(controller.name());
  const auto given = c.start.find(name);
  const auto& specs = controller.gain_specs();
  std::vector<std::string> names;
  for (const auto& s : specs) names.push_back(s.name);
  const auto check_names = [&](const std::string& key, const auto& map) {
    const auto it = map.find(name);
    if (it == map.end()) return;
    for (const auto& entry : it->second) {
      if (std::find(names.begin(), names.end(), entry.first) == names.end()) {
        v->Add(key + "." + name + "." + entry.first, "(given)",
               "a gain of " + name + " (" + JoinNames(names) + ")");
      }
    }
  };
  check_names("bounds", c.bounds);
  check_names("scale", c.scales);
  if (given == c.start.end()) return;
  if (given->second.size() != static_cast<Eigen::Index>(specs.size())) {
    v->Add("start." + name, std::to_string(given->second.size()) + " gains",
           std::to_string(specs.size()) + " gains, in the order " + JoinNames(names));
    return;
  }
  for (std::size_t i = 0; i < specs.size(); ++i) {
    v->RequireFinite("start." + name + "." + specs[i].name, given->second[static_cast<Eigen::Index>(i)]);
  }
}

}  // namespace

void ValidateTuningProblem(const TuningProblem& c, int threads) {
  if (c.plant == nullptr) {
    throw ConfigError("TuningProblem::plant is null: give a plant (FindPlant, LoadPlantFile)");
  }
  FindFieldViolations(c).ThrowIfAny();
  {
    Violations v;
    for (const auto& name : c.controllers) {
      FindGainViolations(c, *MakeTuningController(c, name), &v);
    }
    v.ThrowIfAny();
  }
  Violations v;
  // The scenario set's size first: building a set of 2^40 members is itself the failure.
  if (const double size = TuningSetSize(c); !(size <= kMaxTuningMembers)) {
    std::vector<std::string> dims;
    for (const auto& [name, range] : c.uncertainty) {
      if (range.first < range.second) dims.push_back("uncertainty." + name);
    }
    std::string how = "tune.sampling = " + std::string(ToString(c.sampling));
    if (c.sampling == Sampling::kGrid) how += " with tune.grid_points = " + std::to_string(c.grid_points);
    if (c.sampling == Sampling::kCorners || c.sampling == Sampling::kGrid) {
      how += " over " + std::to_string(dims.size()) + " uncertain deviations (" + JoinNames(dims) + ")";
    }
    const char* advice = c.sampling == Sampling::kGrid
                             ? "use fewer grid points, tune.sampling = random or fewer uncertain deviations"
                         : c.sampling == Sampling::kCorners
                             ? "use tune.sampling = random or fewer uncertain deviations"
                         : c.sampling == Sampling::kRandom ? "lower tune.random_samples"
                                                           : "list fewer members";
    if (c.sampling == Sampling::kRandom) {
      how += " with tune.random_samples = " + std::to_string(c.random_samples);
    }
    v.AddMessage(how + " violates: the tuning set would have " +
                 (size < 1e15 ? FormatNumber(size) : FormatSignificant(size, 3)) +
                 " members (the nominal one included), more than " +
                 FormatNumber(kMaxTuningMembers) + " (every evaluation simulates each member); " +
                 advice);
    v.ThrowIfAny();
  }
  BuildHeldOutSet(c);  // throws ConfigError for invalid scenario values, tuning set included
  if (!c.controllers.empty()) {
    // The trajectories held at once must fit in memory: per thread while tuning, the objective's
    // window buffers (objective/robust_objective.cc; counted as a whole trajectory, which bounds
    // them), and the report's (every controller's and the published gains') at the end.
    const int report = static_cast<int>(c.controllers.size()) + 1;
    const int copies = std::max(threads, 1) + report;
    const std::string why = "tune.threads = " + std::to_string(threads) + ", plus " +
                            std::to_string(report) + " for the report";
    const auto controller = MakeTuningController(c, c.controllers.front());
    std::set<std::string> late;  // scenarios whose max_error_after_s is past a member's window
    for (const auto& m : BuildTuningSet(c)) {
      const Violations memory = FindMemoryViolations(*m.plants.truth, *controller,
                                                     m.scenario.horizon_s, c.simulation, copies, why);
      if (!memory.empty()) {
        v.AddMessage(m.label + ": " + memory.messages().front());
        break;
      }
      // A requirement that starts after the window would be met by any gains.
      const auto q = c.requirements.find(m.scenario.name);
      if (q != c.requirements.end() && !std::isnan(q->second.max_error) &&
          q->second.max_error_after_s > m.window.end_s && late.insert(q->first).second) {
        v.AddMessage("requirements." + q->first + ".max_error_after_s = " +
                     FormatNumber(q->second.max_error_after_s) + " violates: at most the end of " +
                     "the scored window, " + FormatNumber(m.window.end_s) + " s on " + m.label +
                     " (a requirement that starts after it is met by any gains)");
      }
    }
  }
  if (c.plant->FindPreset("intsmc", "paper") == nullptr && (c.normalise || HasPublishedLimits(c))) {
    v.AddMessage(c.plant->name +
                 " has no published intsmc preset, which tune.normalisation = published and the "
                 "constraints.* = published limits need (set tune.normalisation = none and the "
                 "limits to numbers or none)");
  }
  if (c.sampling == Sampling::kList) {
    if (c.listed.empty()) {
      v.AddMessage("tune.sampling = list needs members: scenario_set.members is empty");
    }
    const ParamValues nominal = NominalTruth(c);
    std::vector<std::pair<std::string, ParamValues>> seen = {{"the nominal point", nominal}};
    for (const auto& m : c.listed) {
      const std::string key = "scenario_set." + m.label;
      ParamValues point = nominal;
      for (const auto& [name, value] : m.truth) {
        const auto spec = std::find_if(c.plant->truth.begin(), c.plant->truth.end(),
                                       [&, &n = name](const ParamSpec& t) { return t.name == n; });
        if (spec == c.plant->truth.end()) {
          std::vector<std::string> names;
          for (const auto& t : c.plant->truth) names.push_back(t.name);
          v.AddMessage(key + " sets " + name + ", which is not a truth deviation of " +
                       c.plant->name + "; valid names are: " + JoinNames(names));
          continue;
        }
        Violations one;
        one.RequireInRange(name, value, spec->lower, spec->upper, spec->lower_open,
                           spec->upper_open);
        for (const auto& message : one.messages()) v.AddMessage(key + ": " + message);
        point[name] = value;
      }
      for (const auto& [label, other] : seen) {
        if (other == point) v.AddMessage(key + " repeats " + label + " (the same truth values)");
      }
      seen.emplace_back("scenario_set." + m.label, point);
    }
  }
  for (const auto& [scenario, q] : c.requirements) {
    const std::string key = "requirements." + scenario;
    if (!std::isnan(q.settling_time_s) && !(q.settling_band > 0)) {
      const std::string rule =
          key + ".settling_band > 0 (output unit) when " + key + ".settling_time_s is given";
      if (std::isnan(q.settling_band)) {
        v.AddMessage(key + ".settling_time_s = " + FormatNumber(q.settling_time_s) + " needs " +
                     key + ".settling_band, which is not given: " + rule);
      } else {
        v.Add(key + ".settling_band", q.settling_band, rule);
      }
    }
    for (const auto& [name, value] : {std::pair<const char*, double>{"overshoot", q.overshoot},
                                      {"settling_time_s", q.settling_time_s},
                                      {"max_error", q.max_error},
                                      {"final_error", q.final_error}}) {
      if (!std::isnan(value) && !(value >= 0)) v.Add(key + "." + name, value, "none or a number >= 0");
    }
  }
  for (const auto& name : c.controllers) {
    const auto controller = MakeTuningController(c, name);
    for (const auto& d : SearchSpace(*controller, c)) {
      const auto& spec = *std::find_if(controller->gain_specs().begin(),
                                       controller->gain_specs().end(),
                                       [&](const GainSpec& s) { return s.name == d.name; });
      const std::string key = "bounds." + name + "." + d.name;
      const std::string text = FormatNumber(d.lower) + " " + FormatNumber(d.upper);
      if (!(d.lower < d.upper)) v.Add(key, text, "lower < upper");
      const bool inside = (spec.lower_open ? d.lower > spec.lower : d.lower >= spec.lower) &&
                          (spec.upper_open ? d.upper < spec.upper : d.upper <= spec.upper);
      if (!inside) {
        v.Add(key, text,
              "both ends inside the admissible range " +
                  IntervalRule(name + "." + d.name, spec.lower, spec.upper, spec.lower_open,
                               spec.upper_open) +
                  (spec.rule_note.empty() ? "" : " (" + spec.rule_note + ")"));
      }
      // ln(g - origin) must be finite on the whole box.
      if (d.log_scale && !(d.lower > d.log_origin && std::isfinite(d.log_origin))) {
        const std::string scale_key = "scale." + name + "." + d.name;
        const auto scales = c.scales.find(name);
        const bool excess = scales != c.scales.end() && scales->second.count(d.name) > 0 &&
                            scales->second.at(d.name) == GainScale::kLogExcess;
        v.Add(scale_key, excess ? "log_excess" : "log",
              excess ? "a finite admissible lower bound below the search range (" + key + " = " +
                           text + ", admissible lower bound " + FormatNumber(spec.lower) + ")"
                     : "a search range above 0 (" + key + " = " + text + ")");
      }
    }
  }
  v.ThrowIfAny();
}

}  // namespace smctune
