#include "src/cli/tune.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <ostream>
#include <random>
#include <set>
#include <stdexcept>

#include "src/controllers/controller_table.h"
#include "src/core/atomic_file.h"
#include "src/core/config_error.h"
#include "src/core/uniform.h"
#include "src/sim/simulate.h"

namespace smctune {
namespace {

using Clock = std::chrono::steady_clock;

// A direction in ln g whose singular value is below this fraction of the largest one is
// reported as poorly determined by the objective.
constexpr double kPoorlyDeterminedRatio = 1e-2;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// The realisations of the truth deviations the scenario set is built from. The first is the
// nominal one (the paper's scenario values, clamped into the ranges).
std::vector<ParamValues> SamplePoints(const TuneConfig& c) {
  const auto& specs = c.plant->truth;
  ParamValues nominal = DefaultValues(specs);
  std::vector<std::string> dims;
  for (const auto& [name, range] : c.uncertainty) {
    nominal[name] = std::clamp(nominal[name], range.first, range.second);
    if (range.first < range.second) dims.push_back(name);
  }
  std::vector<ParamValues> points = {nominal};
  auto add = [&](const ParamValues& p) {
    for (const auto& q : points) {
      if (q == p) return;
    }
    points.push_back(p);
  };
  const auto d = dims.size();
  if (c.sampling == Sampling::kCorners) {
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
    std::mt19937_64 rng(c.seed);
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

std::string Label(const std::string& scenario, const ParamValues& point, const TuneConfig& c) {
  std::string label = scenario;
  for (const auto& [name, range] : c.uncertainty) {
    if (range.first < range.second) label += ", " + name + " = " + FormatSignificant(point.at(name), 4);
  }
  return label;
}

TuningScenario MakeMember(const TuneConfig& c, const std::string& scenario, std::string label,
                          const ParamValues& truth, const ParamValues& settings) {
  TuningScenario m;
  m.label = std::move(label);
  m.truth = truth;
  m.settings = settings;
  m.plants = MakePlantPair(*c.plant, c.plant_params, truth);
  m.scenario = c.plant->make_scenario(scenario, settings, *m.plants.truth);
  m.window = {0, m.scenario.horizon_s};
  m.normalisation.assign(static_cast<std::size_t>(m.plants.truth->num_channels()), 1.0);
  return m;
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

std::vector<TuningScenario> BuildTuningSet(const TuneConfig& c) {
  std::vector<TuningScenario> members;
  const auto points = SamplePoints(c);
  for (const auto& name : c.scenario_names) {
    const ScenarioEntry& entry = c.plant->FindScenario(name, "scenario.names");
    for (const auto& point : points) {
      members.push_back(MakeMember(c, name, Label(name, point, c), point, DefaultValues(entry.params)));
      members.back().nominal = members.size() == 1;
    }
  }
  return members;
}

bool SameCase(const TuningScenario& a, const TuningScenario& b) {
  return a.scenario.name == b.scenario.name && a.truth == b.truth && a.settings == b.settings;
}

std::vector<TuningScenario> BuildHeldOutSet(
    const TuneConfig& c, const std::map<std::string, std::vector<double>>& tuning_normalisation) {
  const HeldOutConfig& h = c.held_out;
  std::mt19937_64 rng(h.seed);
  const auto tuning = BuildTuningSet(c);
  std::vector<TuningScenario> members;
  for (const auto& name : c.scenario_names) {
    // Latin hypercube: each varying range is cut into `members` strata, each stratum is used once
    // (in a random order per range), at a uniform point inside it.
    std::vector<std::pair<std::string, std::pair<double, double>>> truth_ranges, setting_ranges;
    for (const auto& r : h.truth) truth_ranges.push_back(r);
    const auto settings = h.settings.find(name);
    if (settings != h.settings.end()) {
      for (const auto& r : settings->second) setting_ranges.push_back(r);
    }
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
      TuningScenario m = MakeMember(c, name, name + " #" + std::to_string(k + 1), truth, values);
      for (const auto& t : tuning) {
        if (SameCase(m, t)) {
          throw ConfigError(c.source + ": held_out member " + m.label + " is the tuning member " +
                            t.label + "; the held-out set must be disjoint from the tuning set "
                            "(give held_out ranges that vary)");
        }
      }
      if (norm != tuning_normalisation.end()) m.normalisation = norm->second;
      m.nominal = members.empty();
      members.push_back(std::move(m));
    }
  }
  return members;
}

std::vector<SearchDimension> SearchSpace(const Controller& controller, const TuneConfig& c) {
  std::vector<SearchDimension> space;
  const auto bounds = c.bounds.find(std::string(controller.name()));
  for (const auto& spec : controller.gain_specs()) {
    SearchDimension d{spec.name, spec.search_lower, spec.search_upper, spec.log_scale};
    if (bounds != c.bounds.end()) {
      auto it = bounds->second.find(spec.name);
      if (it != bounds->second.end()) {
        d.lower = it->second.first;
        d.upper = it->second.second;
      }
    }
    space.push_back(d);
  }
  return space;
}

Gains PresetGains(const PlantEntry& plant, const Controller& controller) {
  const GainPreset* preset = plant.FindPreset(controller.name(), "paper");
  SMCTUNE_CHECK(preset != nullptr);
  Gains g(controller.num_gains());
  for (int i = 0; i < controller.num_gains(); ++i) {
    g[i] = preset->gains.at(controller.gain_specs()[static_cast<std::size_t>(i)].name);
  }
  return g;
}

std::unique_ptr<Controller> MakeTuningController(const TuneConfig& c, const std::string& name) {
  const PlantPair probe =
      MakePlantPair(*c.plant, c.plant_params, NominalValues(c.plant->truth));
  const Plant& p = *probe.nominal;
  return FindController(name, "tune.controllers")
      .make(p.chain_order(), c.controller_options, p.shape().outputs.front().unit);
}

namespace {

EffortLimits NoLimits(int inputs) {
  const std::vector<double> none(static_cast<std::size_t>(inputs), std::nan(""));
  return {none, none, none, none};
}

EffortLimits Limits(const TuneConfig& c, const GainEvaluation& published, int inputs) {
  EffortLimits limits;
  auto pick = [&](const LimitSetting& s, auto member) {
    std::vector<double> v;
    for (int j = 0; j < inputs; ++j) {
      const auto& e = published.nominal_effort[static_cast<std::size_t>(j)];
      v.push_back(s.kind == LimitSetting::Kind::kPublished ? e.*member
                  : s.kind == LimitSetting::Kind::kValue   ? s.value
                                                           : std::nan(""));
    }
    return v;
  };
  limits.max_abs = pick(c.max_abs_u, &InputEffort::max_abs);
  limits.rms = pick(c.rms_u, &InputEffort::rms);
  limits.total_variation_per_s = pick(c.total_variation_per_s, &InputEffort::total_variation_per_s);
  limits.saturated_fraction = pick(c.saturated_fraction, &InputEffort::saturated_fraction);
  return limits;
}

// Progress on stderr: one line updated in place on a terminal, plain lines every 10 s otherwise.
class Progress {
 public:
  Progress(std::ostream& err, bool quiet) : err_(err), quiet_(quiet), tty_(isatty(STDERR_FILENO)) {}
  void Start(const std::string& stage, long budget) {
    stage_ = stage;
    budget_ = budget;
    start_ = Clock::now();
    last_ = start_ - std::chrono::hours(1);
  }
  void Update(long done, double best) {
    if (quiet_) return;
    const auto now = Clock::now();
    if (now - last_ < (tty_ ? std::chrono::milliseconds(200) : std::chrono::seconds(10))) return;
    last_ = now;
    const double elapsed = Seconds(start_);
    const double eta = done > 0 && budget_ > done ? elapsed / done * (budget_ - done) : 0;
    char line[256];
    std::snprintf(line, sizeof(line), "%s: %ld/%ld evaluations, best cost %.6g, %.0f s, ETA %.0f s",
                  stage_.c_str(), done, budget_, best, elapsed, eta);
    if (tty_) {
      err_ << "\r" << line << "\033[K" << std::flush;
    } else {
      err_ << line << "\n";
    }
  }
  void Finish() {
    if (!quiet_ && tty_) err_ << "\n";
  }

 private:
  std::ostream& err_;
  bool quiet_, tty_;
  std::string stage_;
  long budget_ = 0;
  Clock::time_point start_, last_;
};

GainSetReport Report(const std::string& name, const Controller& controller, const Gains& gains,
                     const GainEvaluation& evaluation) {
  GainSetReport r;
  r.name = name;
  r.controller = std::string(controller.name());
  for (const auto& s : controller.gain_specs()) {
    r.gain_names.push_back(s.name);
    r.gain_units.push_back(s.unit);
  }
  r.gains = gains;
  r.evaluation = evaluation;
  return r;
}

void PrintTable(const TuneReport& report, std::ostream& out) {
  out << "\n## " << report.plant << (report.interrupted ? " (interrupted)" : "") << "\n\n";
  out << "| gain set | robust objective | per-scenario score J_s (RMSE / published INTSMC RMSE) |";
  for (std::size_t j = 0; j < report.input_names.size(); ++j) {
    out << " max |" << report.input_names[j] << "| (" << report.input_units[j] << ") | RMS "
        << report.input_names[j] << " |";
  }
  out << "\n|---|---|---|";
  for (std::size_t j = 0; j < report.input_names.size(); ++j) out << "---|---|";
  out << "\n";
  for (const auto& g : report.gain_sets) {
    out << "| " << g.name << " | " << FormatSignificant(g.evaluation.cost, 5) << " | ";
    for (std::size_t s = 0; s < g.evaluation.scenario_score.size(); ++s) {
      out << (s ? ", " : "") << FormatSignificant(g.evaluation.scenario_score[s], 3);
    }
    out << " |";
    for (const auto& e : g.evaluation.nominal_effort) {
      out << " " << FormatSignificant(e.max_abs, 4) << " | " << FormatSignificant(e.rms, 4) << " |";
    }
    out << "\n";
  }
  out << "\nscenario members:";
  for (std::size_t s = 0; s < report.scenario_labels.size(); ++s) {
    out << (s ? "; " : " ") << "[" << s << "] " << report.scenario_labels[s];
  }
  out << "\n";
  for (const auto& g : report.gain_sets) {
    if (!g.tuned) continue;
    out << g.name << ": global " << g.global.evaluations << " evaluations -> "
        << FormatSignificant(g.global.cost, 6) << " (" << g.global.status << ")";
    if (g.local_run) {
      out << "; local " << g.local.iterations << " iterations, " << g.local.evaluations
          << " evaluations, " << FormatSignificant(g.local.start_cost, 6) << " -> "
          << FormatSignificant(g.local.final_cost, 6)
          << (g.local.accepted ? " (accepted)" : " (rejected: no improvement)");
    }
    out << "; " << FormatSignificant(g.wall_time_s, 3) << " s\n";
  }
}

}  // namespace

void ValidateTuneConfig(const TuneConfig& c) {
  Violations v;
  BuildHeldOutSet(c);  // throws ConfigError for invalid scenario values, tuning set included
  if (c.plant->FindPreset("intsmc", "paper") == nullptr) {
    v.AddMessage(c.source + ": " + c.plant->name +
                 " has no published intsmc preset, which normalises the scores and sets the "
                 "effort limits");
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
    }
  }
  v.ThrowIfAny();
}

ScenarioSet BuildNormalisedScenarioSet(const TuneConfig& c) {
  ScenarioSet set;
  set.members = BuildTuningSet(c);
  const int inputs = set.members.front().plants.truth->num_inputs();
  const auto intsmc = MakeTuningController(c, "intsmc");
  const Gains published_intsmc = PresetGains(*c.plant, *intsmc);
  set.published_intsmc =
      RobustObjective(*intsmc, set.members, SearchSpace(*intsmc, c), NoLimits(inputs),
                      c.simulation, c.objective)
          .Evaluate(published_intsmc);
  if (!set.published_intsmc.ok) {
    throw std::runtime_error("the published intsmc gains fail on the scenario set: " +
                             set.published_intsmc.failures.front());
  }
  if (c.normalise) {
    for (std::size_t s = 0; s < set.members.size(); ++s) {
      set.members[s].normalisation = set.published_intsmc.rmse[s];
    }
  }
  set.limits = Limits(c, set.published_intsmc, inputs);
  return set;
}

int RunTuneCommand(const TuneConfig& c, const std::string& dir, bool quiet,
                   const std::atomic<bool>* stop, std::ostream& out, std::ostream& err) {
  const auto start = Clock::now();
  SimulationOptions tight = c.simulation;
  tight.rel_tol = c.local_rel_tol;
  tight.abs_tol = c.local_abs_tol;

  ScenarioSet set = BuildNormalisedScenarioSet(c);
  std::vector<TuningScenario>& members = set.members;
  TuneReport report;
  report.plant = c.plant->name;
  report.config_source = c.source;
  report.seed = c.global.seed;
  report.effective_config = c.effective;
  report.limits = set.limits;
  for (const auto& m : members) {
    report.scenario_labels.push_back(m.label);
    report.scenario_names.push_back(m.scenario.name);
    report.scenario_truth.push_back(m.truth);
    report.scenario_windows.push_back({m.window.start_s, m.window.end_s});
    report.normalisation.push_back(m.normalisation);
  }
  const auto& shape = members.front().plants.truth->shape();
  for (const auto& u : shape.inputs) {
    report.input_names.push_back(u.name);
    report.input_units.push_back(u.unit);
  }
  for (const auto& y : shape.outputs) {
    report.output_names.push_back(y.name);
    report.output_units.push_back(y.unit);
  }

  Progress progress(err, quiet);
  std::vector<GainSetReport> tuned;
  for (const auto& name : c.controllers) {
    const auto controller = MakeTuningController(c, name);
    RobustObjective objective(*controller, members, SearchSpace(*controller, c), report.limits,
                              c.simulation, c.objective);
    objective.set_stop_flag(stop);
    const GainPreset* preset = c.plant->FindPreset(name, "paper");
    Gains start_gains;
    if (preset != nullptr) {
      start_gains = PresetGains(*c.plant, *controller);
      report.gain_sets.push_back(Report("published_" + name, *controller, start_gains,
                                        objective.Evaluate(start_gains)));
    } else {
      const Eigen::VectorXd mid = 0.5 * (objective.lower_bounds() + objective.upper_bounds());
      start_gains = objective.Decode(mid);
    }
    const auto t0 = Clock::now();
    objective.set_progress([&](long done, double best) { progress.Update(done, best); });
    progress.Start(c.plant->name + " " + name + " global (" + c.global.algorithm + ")",
                   c.global.max_evaluations);
    GainSetReport r;
    r.global = RunGlobalSearch(objective, objective.Encode(start_gains), c.global);
    progress.Finish();
    Eigen::VectorXd best = r.global.x;
    bool interrupted = r.global.interrupted;
    if (c.local_enabled && !interrupted) {
      objective.set_simulation(tight);
      const long before = objective.evaluations();
      progress.Start(c.plant->name + " " + name + " local (Ceres)",
                     before + (2L * objective.num_parameters() + 1) * c.local.max_iterations);
      r.local = RunLocalRefine(objective, best, c.local);
      progress.Finish();
      r.local_run = true;
      interrupted = objective.StopRequested();
      if (r.local.accepted) best = r.local.x;
      objective.set_simulation(c.simulation);
    }
    const Gains gains = objective.Decode(best);
    GainSetReport final_report = Report("tuned_" + name, *controller, gains, objective.Evaluate(gains));
    final_report.tuned = true;
    final_report.global = std::move(r.global);
    final_report.local = std::move(r.local);
    final_report.local_run = r.local_run;
    final_report.evaluations = objective.evaluations();
    if (!interrupted) {
      // Sensitivity at the tuned gains, with the weights of the aggregate at that point and the
      // local stage's tolerances (the Jacobian is a difference quotient of the simulations).
      objective.set_simulation(tight);
      objective.FreezeWeights(best);
      std::vector<bool> log_coordinates;
      for (const auto& d : SearchSpace(*controller, c)) log_coordinates.push_back(d.log_scale);
      final_report.sensitivity_run =
          AnalyseSensitivity(objective, best, gains, log_coordinates, c.local.relative_step,
                             kPoorlyDeterminedRatio, &final_report.sensitivity);
      objective.set_simulation(c.simulation);
    }
    final_report.wall_time_s = Seconds(t0);
    tuned.push_back(std::move(final_report));
    if (interrupted) {
      report.interrupted = true;
      break;
    }
  }
  for (auto& t : tuned) report.gain_sets.push_back(std::move(t));
  report.wall_time_s = Seconds(start);
  WriteFileAtomically(dir + "/gains.json", TuneReportJson(report));
  if (!quiet) PrintTable(report, out);
  out << "wrote " << dir << "/gains.json\n";
  return report.interrupted ? 130 : 0;
}

}  // namespace smctune
