#include "smctune/config/gain_set_run.h"

#include "smctune/config/tune_config.h"
#include "smctune/core/config_error.h"
#include "smctune/core/param_spec.h"
#include "smctune/sim/simulation_options.h"
#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/search_space.h"

namespace smctune {

std::pair<std::string, std::string> SplitGainSetSpec(const std::string& spec) {
  const auto colon = spec.rfind(':');
  if (colon == std::string::npos || spec.find('/', colon) != std::string::npos) return {spec, ""};
  return {spec.substr(0, colon), spec.substr(colon + 1)};
}

const GainSetResult& FindGainSet(const TuningResult& result, const std::string& name,
                                 const std::string& source) {
  const GainSetResult* found = nullptr;
  std::vector<std::string> names;
  for (const auto& g : result.gain_sets) {
    names.push_back(g.name);
    if (name.empty() ? g.tuned && (found == nullptr || g.evaluation.cost < found->evaluation.cost)
                     : g.name == name) {
      found = &g;
    }
  }
  if (found == nullptr) {
    throw ConfigError("--gains " + source + (name.empty() ? "" : ":" + name) + " violates: " +
                      (name.empty() ? "the file has no tuned gain set to take as the winner"
                                    : "no gain set " + name) +
                      "; valid choices are: " + JoinNames(names));
  }
  return *found;
}

std::vector<std::string> StartKeys(const TuningResult& result, const std::string& name,
                                   const std::string& source) {
  std::vector<const GainSetResult*> sets;
  if (!name.empty()) {
    sets.push_back(&FindGainSet(result, name, source));
  } else {
    for (const auto& g : result.gain_sets) {
      if (g.tuned) sets.push_back(&g);
    }
    if (sets.empty()) FindGainSet(result, "", source);  // throws: no tuned set
  }
  std::vector<std::string> keys;
  for (const GainSetResult* set : sets) {
    std::string key = "start." + set->controller + "=";
    for (std::size_t i = 0; i < set->gain_names.size(); ++i) {
      key += (i ? " " : "") + set->gain_names[i] + "=" +
             FormatNumber(set->gains[static_cast<Eigen::Index>(i)]);
    }
    keys.push_back(std::move(key));
  }
  return keys;
}

GainSetResult ImportedGainSet(const TuningProblem& problem, const TuningOptions& options,
                              const TuningResult& into, const GainSetResult& set,
                              const std::string& source) {
  std::unique_ptr<Controller> controller;
  try {
    controller = MakeTuningController(problem, set.controller);
  } catch (const ConfigError& e) {
    throw ConfigError("--gains = " + source + " violates: " + set.name + "'s controller " +
                      set.controller + " cannot drive " + into.plant + ": " + e.what());
  }
  std::vector<std::string> names;
  for (const auto& g : controller->gain_specs()) names.push_back(g.name);
  if (names != set.gain_names) {
    throw ConfigError("--gains = " + source + " violates: " + set.name + " has the gains " +
                      JoinNames(set.gain_names) + ", " + set.controller + " on " + into.plant +
                      " has " + JoinNames(names));
  }
  std::vector<TuningScenario> members;
  for (const auto& r : into.members) members.push_back(MemberFromRecord(problem, r));
  RobustObjectiveOptions objective_options = problem.objective;
  objective_options.threads = options.threads;
  const RobustObjective objective(*controller, members, SearchSpace(*controller, problem),
                                  problem.simulation, objective_options);
  GainSetResult imported;
  imported.name = "imported_" + set.name;
  imported.controller = set.controller;
  imported.gain_names = set.gain_names;
  imported.gain_units = set.gain_units;
  imported.gains = set.gains;
  imported.evaluation = objective.Evaluate(set.gains);
  if (options.accuracy_check) {
    imported.accuracy = CheckEvaluationAccuracy(problem, options, *controller, members, set.gains,
                                                imported.evaluation);
  }
  return imported;
}

std::vector<std::string> GainSetKeys(const GainSetResult& set) {
  std::vector<std::string> keys = {"controller.name=" + set.controller, "controller.preset=none"};
  for (std::size_t i = 0; i < set.gain_names.size(); ++i) {
    keys.push_back("controller." + set.gain_names[i] + "=" +
                   FormatNumber(set.gains[static_cast<Eigen::Index>(i)]));
  }
  return keys;
}

std::vector<std::string> NominalRunKeys(const TuningResult& result, const std::string& scenario,
                                        const std::string& source) {
  const MemberRecord* member = nullptr;
  std::vector<std::string> scenarios;
  for (const auto& m : result.members) {
    if (!m.nominal) continue;
    scenarios.push_back(m.scenario);
    if (member == nullptr && (scenario.empty() || m.scenario == scenario)) member = &m;
  }
  if (member == nullptr) {
    throw ConfigError("--scenario " + scenario + " violates: " + source +
                      " has no tuned scenario of that name; valid choices are: " +
                      JoinNames(scenarios));
  }
  std::vector<std::string> keys;
  const auto starts = [](const std::string& key, const char* prefix) {
    return key.rfind(prefix, 0) == 0;
  };
  for (const auto& e : WithBehaviourOfOlderFiles(result.effective_config)) {
    const bool option = e.key == "controller.smoothing_width" ||
                        e.key == "controller.singularity_guard" ||
                        e.key == "controller.surface" || e.key == "controller.derivative_filter";
    const bool simulation = starts(e.key, "simulation.") && e.key != "simulation.method";
    if (starts(e.key, "plant.") || simulation || option) {
      keys.push_back(e.key + "=" + e.value);
    }
  }
  keys.push_back("simulation.method=" + std::string(ToString(result.simulation_method)));
  keys.push_back("scenario.name=" + member->scenario);
  for (const auto& [name, value] : member->truth) {
    keys.push_back("scenario." + name + "=" + FormatNumber(value));
  }
  for (const auto& [name, value] : member->settings) {
    keys.push_back("scenario." + name + "=" + FormatNumber(value));
  }
  keys.push_back("metrics.window_start_s=" + FormatNumber(member->window_s.first));
  keys.push_back("metrics.window_end_s=" + FormatNumber(member->window_s.second));
  return keys;
}

}  // namespace smctune
