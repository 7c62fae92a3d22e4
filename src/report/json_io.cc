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

}  // namespace smctune
