#include "smctune/tuning/seed_study.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "smctune/core/config_error.h"
#include "smctune/core/param_spec.h"
#include "smctune/core/violations.h"
#include "smctune/sim/simulation_options.h"

namespace smctune {

namespace {

// Confirmed: the guard checked the cost and did not flag it.
bool Confirmed(const AccuracyCheck& a) { return a.run && !a.flagged; }

}  // namespace

// The lowest cost the accuracy guard confirmed (HUGE_VAL if none) and the lowest of all.
void SeedStudySet::Lowest(double* confirmed, double* any) const {
  *confirmed = *any = HUGE_VAL;
  for (std::size_t k = 0; k < costs.size(); ++k) {
    *any = std::min(*any, costs[k]);
    if (k < accuracy.size() && Confirmed(accuracy[k])) *confirmed = std::min(*confirmed, costs[k]);
  }
  if (reference_evaluations > 0) {
    *any = std::min(*any, reference_cost);
    if (Confirmed(reference_accuracy)) *confirmed = std::min(*confirmed, reference_cost);
  }
}

double SeedStudySet::best() const {
  double confirmed, any;
  Lowest(&confirmed, &any);
  return confirmed < HUGE_VAL ? confirmed : any;
}

bool SeedStudySet::best_confirmed() const {
  double confirmed, any;
  Lowest(&confirmed, &any);
  return confirmed < HUGE_VAL;
}

bool SeedStudySet::all_checked() const {
  bool all = accuracy.size() == costs.size() &&
             (reference_evaluations == 0 || reference_accuracy.run);
  for (const auto& a : accuracy) all = all && a.run;
  return all;
}

bool SeedStudySet::flagged() const {
  bool any = reference_accuracy.flagged;
  for (const auto& a : accuracy) any = any || a.flagged;
  return any;
}

double SeedStudySet::spread() const {
  const auto [lo, hi] = std::minmax_element(costs.begin(), costs.end());
  return *hi / *lo - 1;
}

double SeedStudySet::worst_gap() const {
  return *std::max_element(costs.begin(), costs.end()) / best() - 1;
}

std::string SeedStudyMismatch(const std::vector<ConfigEntry>& study_config,
                              const std::vector<ConfigEntry>& tuning_config) {
  const auto ignored = [](const std::string& key) {
    for (const char* prefix : {"adversarial.", "pareto.", "held_out.", "tune.accuracy_"}) {
      if (key.rfind(prefix, 0) == 0) return true;
    }
    // How many independent searches a tuning runs until two agree (each search is the same):
    // a tuning with more of them ends at or below a study seed's single one, inside the band.
    for (const char* key_of_searches :
         {"tune.searches", "tune.agreeing", "tune.agreement", "tune.budget_growth"}) {
      if (key == key_of_searches) return true;
    }
    return key == "tune.seed" || key == "tune.threads";
  };
  const auto given = [](const std::vector<ConfigEntry>& config,
                         const std::string& key) -> const std::string* {
    for (const auto& e : config) {
      if (e.key == key) return &e.value;
    }
    return nullptr;
  };
  // A controller's stage key (search.<controller>.<key>) that a config does not give has the
  // value of the key it follows there: given with that same value, it is no difference.
  const auto value = [&given](const std::vector<ConfigEntry>& config, const std::string& key) {
    if (const std::string* v = given(config, key)) return *v;
    const std::size_t dot = key.rfind("search.", 0) == 0 ? key.find('.', 7) : std::string::npos;
    if (dot != std::string::npos) {
      if (const std::string* v = given(config, key.substr(dot + 1))) return *v;
    }
    return std::string("(absent)");
  };
  // The stiff switch acts on ERK runs only: with the same method named adams or bdf in both
  // (the robot's config), its value is no difference.
  const auto cvode_only = [&value](const std::vector<ConfigEntry>& config) {
    const std::string m = value(config, "simulation.method");
    return m == "adams" || m == "bdf";
  };
  const bool switch_idle = cvode_only(study_config) && cvode_only(tuning_config);
  for (const auto* config : {&study_config, &tuning_config}) {
    for (const auto& e : *config) {
      if (ignored(e.key) || (switch_idle && e.key == kStiffSwitchKey)) continue;
      const std::string a = value(study_config, e.key), b = value(tuning_config, e.key);
      if (a != b) return e.key + " = " + a + " in the study, " + b + " in the tuning";
    }
  }
  return "";
}

std::string SeedStudyInapplicable(const std::vector<ConfigEntry>& tuning_config) {
  for (const auto& e : tuning_config) {
    if (e.key == "adversarial.mode" && e.value == "refine") {
      return "the tuning has adversarial.mode = refine: it re-tunes on the adversary's cases, and "
             "a seed study's runs have the adversarial loop off, so no study shows its seed "
             "dependence";
    }
  }
  return "";
}

SeedStudyResult RunSeedStudy(const TuningProblem& problem, const TuningOptions& options,
                             const SeedStudyOptions& study, TuningObserver* observer,
                             const std::atomic<bool>* stop) {
  Violations v;
  if (study.seeds < 2) {
    v.Add("--seeds", static_cast<double>(study.seeds), "--seeds >= 2 (a spread needs two runs)");
  }
  if (!(study.reference_factor == 0 || study.reference_factor >= 1)) {
    v.Add("--reference-budget", study.reference_factor, "0 (none) or a factor >= 1");
  }
  v.ThrowIfAny();
  const auto start = std::chrono::steady_clock::now();
  TuningOptions base = options;
  base.adversarial.mode = AdversarialMode::kOff;
  base.pareto.enabled = false;

  SeedStudyResult result;
  result.plant = problem.plant->name;
  result.global_evaluations = options.global.max_evaluations;
  const auto add = [&](const TuningResult& run, const TuningOptions& run_options, bool reference) {
    for (const auto& g : run.gain_sets) {
      if (!g.tuned) continue;
      auto it = std::find_if(result.sets.begin(), result.sets.end(),
                             [&](const SeedStudySet& s) { return s.name == g.name; });
      if (it == result.sets.end()) {
        result.sets.push_back({g.name});
        it = result.sets.end() - 1;
      }
      it->gain_names = g.gain_names;
      const long budget = run_options.For(g.controller).global.max_evaluations;
      if (reference) {
        it->reference_global_evaluations = budget;
        it->reference_cost = g.evaluation.cost;
        it->reference_evaluations = g.evaluations;
        it->reference_gains = g.gains;
        it->reference_accuracy = g.accuracy;
      } else {
        it->global_evaluations = budget;
        it->costs.push_back(g.evaluation.cost);
        it->evaluations.push_back(g.evaluations);
        it->gains.push_back(g.gains);
        if (g.accuracy.run) it->accuracy.push_back(g.accuracy);
      }
    }
  };
  for (int seed = 1; seed <= study.seeds && !result.interrupted; ++seed) {
    TuningProblem p = problem;
    TuningOptions o = base;
    p.sampling_seed = o.global.seed = static_cast<unsigned>(seed);
    const TuningResult run = Tune(p, o, observer, stop);
    result.interrupted = run.interrupted;
    if (!run.interrupted) {
      result.seeds.push_back(static_cast<unsigned>(seed));
      add(run, o, false);
    }
  }
  if (study.reference_factor > 0 && !result.interrupted) {
    TuningProblem p = problem;
    TuningOptions o = base;
    p.sampling_seed = o.global.seed = 1;
    // Every controller's budget, its own stages' too. (The exploration's share, a fraction of
    // the budget, grows with it.)
    const auto scale = [&](SearchStages* stages) {
      stages->global.max_evaluations = static_cast<long>(std::llround(
          study.reference_factor * static_cast<double>(stages->global.max_evaluations)));
    };
    scale(&o);
    for (auto& [name, stages] : o.controller_stages) scale(&stages);
    const TuningResult run = Tune(p, o, observer, stop);
    result.interrupted = run.interrupted;
    if (!run.interrupted) {
      result.reference_global_evaluations = o.global.max_evaluations;
      add(run, o, true);
    }
  }
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace smctune
