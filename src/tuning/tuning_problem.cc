#include "smctune/tuning/tuning_problem.h"

#include <algorithm>
#include <set>
#include <cmath>

#include "smctune/core/config_error.h"
#include "smctune/core/enum_names.h"
#include "smctune/sim/simulate.h"
#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/search_space.h"

namespace smctune {

std::string_view ToString(Sampling sampling) {
  switch (sampling) {
    case Sampling::kCorners: return "corners";
    case Sampling::kGrid: return "grid";
    case Sampling::kRandom: return "random";
    case Sampling::kList: return "list";
  }
  return "?";
}

namespace {
constexpr std::initializer_list<Sampling> kSamplings = {Sampling::kCorners, Sampling::kGrid,
                                                       Sampling::kRandom, Sampling::kList};
constexpr std::initializer_list<ConstraintScope> kScopes = {ConstraintScope::kNominal,
                                                           ConstraintScope::kAll};
constexpr std::initializer_list<GainScale> kScales = {GainScale::kLinear, GainScale::kLog,
                                                      GainScale::kLogExcess};
}  // namespace

std::string_view ToString(GainScale scale) {
  switch (scale) {
    case GainScale::kLinear: return "linear";
    case GainScale::kLog: return "log";
    case GainScale::kLogExcess: return "log_excess";
  }
  return "?";
}

std::vector<std::string> GainScaleNames() { return EnumNames(kScales); }

GainScale ParseGainScale(std::string_view text, const std::string& key) {
  return ParseEnum(text, key, kScales);
}

std::vector<std::string> SamplingNames() { return EnumNames(kSamplings); }

Sampling ParseSampling(std::string_view text, const std::string& key) {
  return ParseEnum(text, key, kSamplings);
}

std::string_view ToString(ConstraintScope scope) {
  return scope == ConstraintScope::kAll ? "all" : "nominal";
}

std::vector<std::string> ConstraintScopeNames() { return EnumNames(kScopes); }

ConstraintScope ParseConstraintScope(std::string_view text, const std::string& key) {
  return ParseEnum(text, key, kScopes);
}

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

void ValidateTuningProblem(const TuningProblem& c, int threads) {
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
