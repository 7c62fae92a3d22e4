#include "src/report/json_io.h"

#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>

namespace smctune {
namespace {

using nlohmann::ordered_json;

ordered_json ConfigJson(const std::vector<ConfigEntry>& entries) {
  ordered_json config = ordered_json::object();
  for (const auto& e : entries) {
    if (e.numeric) {
      config[e.key] = std::strtod(e.value.c_str(), nullptr);
    } else {
      config[e.key] = e.value;
    }
  }
  return config;
}

// JSON has no NaN/inf: write null for a metric that is not defined.
ordered_json Number(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(); }

}  // namespace

std::string SmctuneVersion() { return "smctune 0.1.0"; }

std::string SimulationSummaryJson(const std::vector<ConfigEntry>& effective_config,
                                  const Plant& plant, const Controller& controller,
                                  const Gains& gains, const SimulationResult& result,
                                  const TrackingMetrics& metrics) {
  ordered_json doc;
  doc["status"] = std::string(ToString(result.status));
  doc["message"] = result.message;
  doc["t_reached_s"] = result.t_reached;
  if (!result.cvode_flag.empty()) doc["cvode_flag"] = result.cvode_flag;

  ordered_json gains_json = ordered_json::object();
  for (int i = 0; i < controller.num_gains(); ++i) {
    gains_json[controller.gain_specs()[static_cast<std::size_t>(i)].name] = gains[i];
  }
  doc["gains"] = gains_json;

  ordered_json m;
  m["window_start_s"] = metrics.window.start_s;
  m["window_end_s"] = metrics.window.end_s;
  ordered_json rmse = ordered_json::object();
  const int n = plant.chain_order();
  for (int i = 0; i < plant.num_channels(); ++i) {
    for (int k = 0; k < n; ++k) {
      const SignalInfo s = ErrorSignal(plant.shape().outputs[static_cast<std::size_t>(i)], k);
      rmse[s.name] = {{"value", Number(metrics.error_rmse[static_cast<std::size_t>(i * n + k)])},
                      {"unit", s.unit}};
    }
  }
  m["rmse"] = rmse;
  ordered_json effort = ordered_json::object();
  for (int j = 0; j < plant.num_inputs(); ++j) {
    const auto& in = plant.shape().inputs[static_cast<std::size_t>(j)];
    const auto& e = metrics.effort[static_cast<std::size_t>(j)];
    effort[in.name] = {{"unit", in.unit},
                       {"max_abs", Number(e.max_abs)},
                       {"rms", Number(e.rms)},
                       {"total_variation_per_s", Number(e.total_variation_per_s)},
                       {"saturated_fraction", Number(e.saturated_fraction)}};
  }
  m["effort"] = effort;
  doc["metrics"] = m;

  const auto& st = result.stats;
  doc["statistics"] = {{"steps", st.steps},
                       {"rhs_evals", st.rhs_evals},
                       {"jacobian_rhs_evals", st.jacobian_rhs_evals},
                       {"jacobian_evals", st.jacobian_evals},
                       {"error_test_failures", st.error_test_failures},
                       {"nonlinear_iterations", st.nonlinear_iterations},
                       {"nonlinear_failures", st.nonlinear_failures},
                       {"restarts", st.restarts},
                       {"control_samples", st.control_samples},
                       {"output_samples", result.trajectory.num_samples()}};
  doc["effective_config"] = ConfigJson(effective_config);
  doc["versions"] = {{"smctune", SmctuneVersion()}, {"sundials", SundialsVersion()}};
  doc["timing"] = {{"wall_time_s", st.wall_time_s}};
  return doc.dump(2) + "\n";
}

namespace {

ordered_json EffortJson(const InputEffort& e) {
  return {{"max_abs", Number(e.max_abs)},
          {"rms", Number(e.rms)},
          {"total_variation_per_s", Number(e.total_variation_per_s)},
          {"saturated_fraction", Number(e.saturated_fraction)}};
}

ordered_json Vector(const std::vector<double>& v) {
  ordered_json a = ordered_json::array();
  for (double x : v) a.push_back(Number(x));
  return a;
}

}  // namespace

std::string TuneReportJson(const TuneReport& r) {
  ordered_json doc;
  doc["plant"] = r.plant;
  doc["status"] = r.interrupted ? "interrupted" : "complete";
  doc["seed"] = r.seed;
  ordered_json scenarios = ordered_json::array();
  for (std::size_t s = 0; s < r.scenario_labels.size(); ++s) {
    ordered_json truth = ordered_json::object();
    for (const auto& [k, v] : r.scenario_truth[s]) truth[k] = v;
    scenarios.push_back({{"label", r.scenario_labels[s]},
                         {"scenario", r.scenario_names[s]},
                         {"truth", truth},
                         {"window_s", {r.scenario_windows[s].first, r.scenario_windows[s].second}},
                         {"normalisation", Vector(r.normalisation[s])},
                         {"nominal", static_cast<int>(s) == r.nominal_member}});
  }
  doc["scenarios"] = scenarios;
  doc["outputs"] = {{"names", r.output_names}, {"units", r.output_units}};
  doc["inputs"] = {{"names", r.input_names}, {"units", r.input_units}};
  doc["effort_limits"] = {{"max_abs", Vector(r.limits.max_abs)},
                          {"rms", Vector(r.limits.rms)},
                          {"total_variation_per_s", Vector(r.limits.total_variation_per_s)},
                          {"saturated_fraction", Vector(r.limits.saturated_fraction)}};
  ordered_json sets = ordered_json::array();
  ordered_json timing = ordered_json::object();
  for (const auto& g : r.gain_sets) {
    ordered_json set;
    set["name"] = g.name;
    set["controller"] = g.controller;
    ordered_json gains = ordered_json::object();
    for (std::size_t i = 0; i < g.gain_names.size(); ++i) {
      gains[g.gain_names[i]] = g.gains[static_cast<Eigen::Index>(i)];
    }
    set["gains"] = gains;
    set["gain_units"] = g.gain_units;
    const auto& e = g.evaluation;
    set["ok"] = e.ok;
    set["robust_objective"] = Number(e.cost);
    set["aggregate"] = Number(e.aggregate);
    set["penalty"] = Number(e.penalty);
    set["scenario_score"] = Vector(e.scenario_score);
    ordered_json rmse = ordered_json::array();
    for (const auto& per_channel : e.rmse) rmse.push_back(Vector(per_channel));
    set["scenario_rmse"] = rmse;
    ordered_json effort = ordered_json::array();
    for (const auto& u : e.nominal_effort) effort.push_back(EffortJson(u));
    set["nominal_effort"] = effort;
    set["failures"] = e.failures;
    if (g.tuned) {
      set["evaluations"] = g.evaluations;
      set["global"] = {{"algorithm_status", g.global.status},
                       {"evaluations", g.global.evaluations},
                       {"cost", Number(g.global.cost)},
                       {"best_cost_trace", Vector(g.global.trace.best_cost)}};
      if (g.local_run) {
        set["local"] = {{"start_cost", Number(g.local.start_cost)},
                        {"final_cost", Number(g.local.final_cost)},
                        {"accepted", g.local.accepted},
                        {"relative_improvement",
                         Number((g.local.start_cost - g.local.final_cost) / g.local.start_cost)},
                        {"iterations", g.local.iterations},
                        {"evaluations", g.local.evaluations},
                        {"message", g.local.message}};
      }
      if (g.sensitivity_run) {
        const auto& s = g.sensitivity;
        ordered_json log_sensitivity = ordered_json::object();
        for (std::size_t i = 0; i < g.gain_names.size(); ++i) {
          log_sensitivity[g.gain_names[i]] = Number(s.log_sensitivity[static_cast<Eigen::Index>(i)]);
        }
        ordered_json directions = ordered_json::array();
        for (int d : s.poorly_determined) {
          ordered_json direction = ordered_json::object();
          for (std::size_t i = 0; i < g.gain_names.size(); ++i) {
            direction[g.gain_names[i]] = s.directions(static_cast<Eigen::Index>(i), d);
          }
          directions.push_back({{"singular_value", s.singular_values[d]}, {"direction_in_ln_g", direction}});
        }
        set["sensitivity"] = {
            {"d_ln_cost_d_ln_gain", log_sensitivity},
            {"singular_values_of_dr_d_ln_g",
             Vector(std::vector<double>(s.singular_values.data(),
                                        s.singular_values.data() + s.singular_values.size()))},
            {"condition_number", Number(s.condition_number)},
            {"poorly_determined", directions}};
      }
      timing[g.name + "_wall_time_s"] = g.wall_time_s;
    }
    sets.push_back(set);
  }
  doc["gain_sets"] = sets;
  doc["effective_config"] = ConfigJson(r.effective_config);
  doc["versions"] = {{"smctune", SmctuneVersion()},
                     {"sundials", SundialsVersion()},
                     {"nlopt", NloptVersion()},
                     {"ceres", CeresVersion()}};
  timing["total_wall_time_s"] = r.wall_time_s;
  doc["timing"] = timing;
  return doc.dump(2) + "\n";
}

}  // namespace smctune
