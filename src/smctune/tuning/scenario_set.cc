#include "smctune/tuning/scenario_set.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "smctune/core/config_error.h"
#include "smctune/core/uniform.h"
#include "smctune/tuning/search_space.h"

namespace smctune {
namespace {

// One realisation of the truth deviations; `label` empty: named after its uncertain values.
struct SamplePoint {
  ParamValues truth;
  std::string label;
};

// The realisations of the truth deviations the scenario set is built from. The first is the
// nominal one (the paper's scenario values, clamped into the ranges).
std::vector<SamplePoint> SamplePoints(const TuningProblem& c) {
  const auto& specs = c.plant->truth;
  ParamValues nominal = DefaultValues(specs);
  std::vector<std::string> dims;
  for (const auto& [name, range] : c.uncertainty) {
    nominal[name] = std::clamp(nominal[name], range.first, range.second);
    if (range.first < range.second) dims.push_back(name);
  }
  // In a list, the nominal point is named like the listed members.
  std::vector<SamplePoint> points = {{nominal, c.sampling == Sampling::kList ? "nominal" : ""}};
  auto add = [&](const ParamValues& p) {
    for (const auto& q : points) {
      if (q.truth == p) return;
    }
    points.push_back({p, ""});
  };
  const auto d = dims.size();
  if (c.sampling == Sampling::kList) {
    // As given (ValidateTuningProblem refuses a member that repeats another or the nominal one).
    for (const auto& m : c.listed) {
      ParamValues p = nominal;
      for (const auto& [name, value] : m.truth) p[name] = value;
      points.push_back({p, m.label});
    }
  } else if (c.sampling == Sampling::kCorners) {
    for (std::size_t mask = 0; mask < (std::size_t{1} << d); ++mask) {
      ParamValues p = nominal;
      for (std::size_t i = 0; i < d; ++i) {
        const auto& r = c.uncertainty.at(dims[i]);
        p[dims[i]] = (mask >> i) & 1 ? r.second : r.first;
      }
      add(p);
    }
  } else if (c.sampling == Sampling::kGrid) {
    std::vector<int> index(d, 0);
    while (true) {
      ParamValues p = nominal;
      for (std::size_t i = 0; i < d; ++i) {
        const auto& r = c.uncertainty.at(dims[i]);
        p[dims[i]] = r.first + (r.second - r.first) * index[i] / (c.grid_points - 1);
      }
      add(p);
      std::size_t i = 0;
      while (i < d && ++index[i] == c.grid_points) index[i++] = 0;
      if (i == d) break;
    }
  } else {
    std::mt19937_64 rng(c.sampling_seed);
    for (int k = 0; k < c.random_samples; ++k) {
      ParamValues p = nominal;
      for (const auto& name : dims) {
        const auto& r = c.uncertainty.at(name);
        p[name] = r.first + (r.second - r.first) * Uniform(rng);
      }
      add(p);
    }
  }
  return points;
}

// A random permutation of 0..n-1 (Fisher-Yates on Uniform: the same on every platform, unlike
// std::shuffle).
std::vector<int> Permutation(int n, std::mt19937_64& rng) {
  std::vector<int> p(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) p[static_cast<std::size_t>(i)] = i;
  for (int i = n - 1; i > 0; --i) {
    const auto j = static_cast<int>(Uniform(rng) * (i + 1));
    std::swap(p[static_cast<std::size_t>(i)], p[static_cast<std::size_t>(j)]);
  }
  return p;
}

}  // namespace

EffortLimits MemberLimits(const TuningProblem& c, int inputs,
                          const std::vector<InputEffort>* published) {
  EffortLimits limits;
  auto pick = [&](const LimitSetting& s, auto member) {
    std::vector<double> v;
    for (std::size_t j = 0; j < static_cast<std::size_t>(inputs); ++j) {
      v.push_back(s.kind == LimitSetting::Kind::kPublished
                      ? (published != nullptr ? (*published)[j].*member : std::nan(""))
                  : s.kind == LimitSetting::Kind::kValue
                      ? s.values[s.values.size() == 1 ? 0 : j]
                      : std::nan(""));
    }
    return v;
  };
  limits.max_abs = pick(c.max_abs_u, &InputEffort::max_abs);
  limits.rms = pick(c.rms_u, &InputEffort::rms);
  limits.total_variation_per_s = pick(c.total_variation_per_s, &InputEffort::total_variation_per_s);
  limits.saturated_fraction = pick(c.saturated_fraction, &InputEffort::saturated_fraction);
  limits.command_range.assign(static_cast<std::size_t>(inputs), c.command_in_range ? 0.0 : std::nan(""));
  return limits;
}

bool HasPublishedLimits(const TuningProblem& c) {
  for (const LimitSetting* s : {&c.max_abs_u, &c.rms_u, &c.total_variation_per_s, &c.saturated_fraction}) {
    if (s->kind == LimitSetting::Kind::kPublished) return true;
  }
  return false;
}

TuningScenario MakeTuningMember(const TuningProblem& c, const std::string& scenario,
                                std::string label, const ParamValues& truth,
                                const ParamValues& settings) {
  TuningScenario m;
  m.label = std::move(label);
  m.truth = truth;
  m.settings = settings;
  m.plants = MakePlantPair(*c.plant, c.plant_params, truth);
  m.scenario = c.plant->make_scenario(scenario, settings, *m.plants.truth);
  m.window = {0, m.scenario.horizon_s};
  m.normalisation.assign(static_cast<std::size_t>(m.plants.truth->num_channels()), 1.0);
  const auto requirements = c.requirements.find(scenario);
  if (requirements != c.requirements.end()) m.requirements = requirements->second;
  return m;
}

std::string ValueText(const TuningProblem& c, const std::string& scenario, const std::string& name,
                      double value) {
  const std::vector<ParamSpec>* lists[] = {&c.plant->truth,
                                           &c.plant->FindScenario(scenario, "scenario.names").params};
  std::string unit;
  for (const auto* specs : lists) {
    for (const auto& spec : *specs) {
      if (spec.name == name && unit.empty()) unit = spec.unit;
    }
  }
  return name + " = " + FormatSignificant(value, 4) + (unit.empty() || unit == "1" ? "" : " " + unit);
}

std::string SampledLabel(const TuningProblem& c, const std::string& scenario,
                         const ParamValues& truth) {
  std::string label = scenario;
  for (const auto& [name, range] : c.uncertainty) {
    if (range.first < range.second) label += ", " + ValueText(c, scenario, name, truth.at(name));
  }
  return label;
}

ParamValues NominalTruth(const TuningProblem& c) { return SamplePoints(c).front().truth; }

std::vector<TuningScenario> BuildTuningSet(const TuningProblem& c) {
  std::vector<TuningScenario> members;
  const auto points = SamplePoints(c);
  for (const auto& name : c.scenario_names) {
    const ScenarioEntry& entry = c.plant->FindScenario(name, "scenario.names");
    for (std::size_t k = 0; k < points.size(); ++k) {
      const std::string label = points[k].label.empty() ? SampledLabel(c, name, points[k].truth)
                                                        : name + ", " + points[k].label;
      members.push_back(MakeTuningMember(c, name, label, points[k].truth,
                                         DefaultValues(entry.params)));
      members.back().nominal = k == 0;
    }
  }
  return members;
}

std::vector<std::size_t> MembersOf(const std::vector<TuningScenario>& members,
                                   const std::string& scenario) {
  std::vector<std::size_t> index;
  for (std::size_t m = 0; m < members.size(); ++m) {
    if (members[m].scenario.name == scenario) index.push_back(m);
  }
  return index;
}

bool SameCase(const TuningScenario& a, const TuningScenario& b) {
  return a.scenario.name == b.scenario.name && a.truth == b.truth && a.settings == b.settings;
}

std::vector<TuningScenario> BuildHeldOutSet(
    const TuningProblem& c, const std::map<std::string, std::vector<double>>& tuning_normalisation) {
  const HeldOutOptions& h = c.held_out;
  std::mt19937_64 rng(h.seed);
  const auto tuning = BuildTuningSet(c);
  std::vector<TuningScenario> members;
  for (const auto& name : c.scenario_names) {
    // Latin hypercube: each varying range is cut into `members` strata, each stratum is used once
    // (in a random order per range), at a uniform point inside it.
    // A range not given is the declared one (DefaultHeldOutRange), in the maps' name order.
    std::map<std::string, std::pair<double, double>> truth_given = h.truth, setting;
    for (const auto& spec : c.plant->truth) truth_given.emplace(spec.name, DefaultHeldOutRange(spec));
    const auto settings = h.settings.find(name);
    if (settings != h.settings.end()) setting = settings->second;
    for (const auto& spec : c.plant->FindScenario(name, "scenario.names").params) {
      setting.emplace(spec.name, DefaultHeldOutRange(spec));
    }
    const std::vector<std::pair<std::string, std::pair<double, double>>> truth_ranges(
        truth_given.begin(), truth_given.end()),
        setting_ranges(setting.begin(), setting.end());
    auto draw = [&](const std::vector<std::pair<std::string, std::pair<double, double>>>& ranges) {
      std::vector<std::vector<double>> columns;
      for (const auto& [key, range] : ranges) {
        const auto strata = Permutation(h.members, rng);
        std::vector<double> v;
        for (int k = 0; k < h.members; ++k) {
          const double u = (strata[static_cast<std::size_t>(k)] + Uniform(rng)) / h.members;
          v.push_back(range.first == range.second ? range.first
                                                  : range.first + (range.second - range.first) * u);
        }
        columns.push_back(std::move(v));
      }
      return columns;
    };
    const auto truth_draws = draw(truth_ranges);
    const auto setting_draws = draw(setting_ranges);
    const auto norm = tuning_normalisation.find(name);
    for (int k = 0; k < h.members; ++k) {
      ParamValues truth, values;
      for (std::size_t d = 0; d < truth_ranges.size(); ++d) {
        truth[truth_ranges[d].first] = truth_draws[d][static_cast<std::size_t>(k)];
      }
      for (std::size_t d = 0; d < setting_ranges.size(); ++d) {
        values[setting_ranges[d].first] = setting_draws[d][static_cast<std::size_t>(k)];
      }
      TuningScenario m = MakeTuningMember(c, name, name + " #" + std::to_string(k + 1), truth, values);
      for (const auto& t : tuning) {
        if (SameCase(m, t)) {
          throw ConfigError("held_out member " + m.label + " is the tuning member " +
                            t.label + "; the held-out set must be disjoint from the tuning set "
                            "(give held_out ranges that vary)");
        }
      }
      if (norm != tuning_normalisation.end()) m.normalisation = norm->second;
      m.nominal = k == 0;
      members.push_back(std::move(m));
    }
  }
  return members;
}

ScenarioSet BuildNormalisedScenarioSet(const TuningProblem& c, int threads) {
  ScenarioSet set;
  set.members = BuildTuningSet(c);
  const auto intsmc = MakeTuningController(c, "intsmc");
  const bool published = HasPresetGains(*c.plant, *intsmc);
  if (published) {
    RobustObjectiveOptions objective = c.objective;
    objective.threads = threads;
    set.published_intsmc =
        RobustObjective(*intsmc, set.members, SearchSpace(*intsmc, c), c.simulation, objective)
            .Evaluate(PresetGains(*c.plant, *intsmc));
    if (!set.published_intsmc.ok) {
      throw std::runtime_error("the published intsmc gains fail on the scenario set: " +
                               set.published_intsmc.failures.front());
    }
  }
  for (std::size_t s = 0; s < set.members.size(); ++s) {
    auto& m = set.members[s];
    if (c.normalise) m.normalisation = set.published_intsmc.measure[s];
    m.limits = MemberLimits(c, m.plants.truth->num_inputs(),
                            published ? &set.published_intsmc.effort[s] : nullptr);
    m.constrained = m.nominal || c.constraints_on == ConstraintScope::kAll;
  }
  return set;
}

}  // namespace smctune
