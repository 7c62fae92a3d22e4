#include "smctune/objective/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>


namespace smctune {
namespace {

constexpr double kWindowEps = 1e-9;  // s; grid points within this of a window end are inside

bool Inside(double t, const TimeWindow& w) {
  return t >= w.start_s - kWindowEps && t <= w.end_s + kWindowEps;
}

}  // namespace

Violations FindViolations(const TimeWindow& window, double horizon_s, const std::string& section) {
  Violations v;
  v.RequireInRange(section + ".window_start_s", window.start_s, 0.0, horizon_s);
  if (!(window.end_s > window.start_s && window.end_s <= horizon_s + kWindowEps)) {
    v.Add(section + ".window_end_s", window.end_s,
          section + ".window_start_s = " + FormatNumber(window.start_s) + " < " + section +
              ".window_end_s <= horizon_s = " + FormatNumber(horizon_s));
  }
  return v;
}

double Rmse(const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const Eigen::VectorXd>& signal,
            const TimeWindow& window) {
  double sum = 0;
  long count = 0;
  for (Eigen::Index k = 0; k < time.size(); ++k) {
    if (!Inside(time[k], window)) continue;
    sum += signal[k] * signal[k];
    ++count;
  }
  return count > 0 ? std::sqrt(sum / static_cast<double>(count))
                   : std::numeric_limits<double>::quiet_NaN();
}

InputEffort ComputeEffort(const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const Eigen::VectorXd>& u,
                          double lower, double upper, const TimeWindow& window) {
  InputEffort e;
  double sum_sq = 0, variation = 0;
  long count = 0, saturated = 0;
  bool have_previous = false;
  double previous = 0;
  for (Eigen::Index k = 0; k < time.size(); ++k) {
    if (!Inside(time[k], window)) continue;
    const double value = u[k];
    e.max_abs = std::max(e.max_abs, std::abs(value));
    sum_sq += value * value;
    if (value >= upper || value <= lower) ++saturated;
    if (have_previous) variation += std::abs(value - previous);
    previous = value;
    have_previous = true;
    ++count;
  }
  if (count == 0) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan, nan};
  }
  e.rms = std::sqrt(sum_sq / static_cast<double>(count));
  e.total_variation_per_s = variation / (window.end_s - window.start_s);
  e.saturated_fraction = static_cast<double>(saturated) / static_cast<double>(count);
  return e;
}

double MeasureError(ErrorMeasure measure, const Eigen::Ref<const Eigen::VectorXd>& time,
                    const Eigen::Ref<const Eigen::VectorXd>& e, const TimeWindow& window) {
  if (measure == ErrorMeasure::kRmse) return Rmse(time, e, window);
  double value = 0, previous_t = 0, previous_f = 0;
  bool first = true;
  for (Eigen::Index k = 0; k < time.size(); ++k) {
    if (!Inside(time[k], window)) continue;
    const double a = std::abs(e[k]);
    if (measure == ErrorMeasure::kMaxAbs) {
      value = std::max(value, a);
      continue;
    }
    const double f = measure == ErrorMeasure::kItae ? time[k] * a : a;
    if (!first) value += 0.5 * (f + previous_f) * (time[k] - previous_t);
    previous_t = time[k];
    previous_f = f;
    first = false;
  }
  return value;
}

std::vector<std::string> RequirementNames() {
  return {"overshoot", "settling_time_s", "max_error", "final_error"};
}

ResponseMetrics ComputeResponse(const Eigen::Ref<const Eigen::VectorXd>& time,
                                const Eigen::Ref<const Eigen::VectorXd>& y,
                                const Eigen::Ref<const Eigen::VectorXd>& reference,
                                const TimeWindow& window, double settling_band,
                                double max_error_after_s) {
  ResponseMetrics r;
  Eigen::Index first = -1, last = -1;
  for (Eigen::Index k = 0; k < time.size(); ++k) {
    if (!Inside(time[k], window)) continue;
    if (first < 0) first = k;
    last = k;
  }
  if (first < 0) return r;
  const double r_end = reference[last], step = r_end - y[first];
  const double sign = step > 0 ? 1.0 : -1.0;
  double past = 0, max_error = 0;
  Eigen::Index last_outside = -1;
  for (Eigen::Index k = first; k <= last; ++k) {
    const double e = std::abs(y[k] - reference[k]);
    past = std::max(past, sign * (y[k] - r_end));
    if (time[k] >= max_error_after_s - 1e-12) max_error = std::max(max_error, e);
    if (!(e <= settling_band)) last_outside = k;
  }
  r.overshoot = step != 0 ? past / std::abs(step) : std::nan("");
  r.max_error = max_error;
  r.final_error = std::abs(y[last] - reference[last]);
  if (std::isnan(settling_band)) {
    r.settling_time_s = std::nan("");
  } else if (last_outside < 0) {
    r.settling_time_s = 0;
  } else if (last_outside == last) {
    r.settling_time_s = window.end_s - window.start_s;  // never settles
  } else {
    r.settling_time_s = time[last_outside + 1] - window.start_s;
  }
  return r;
}

double CommandExcess(const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const Eigen::VectorXd>& u_cmd,
                     double lower, double upper, const TimeWindow& window) {
  double excess = 0;
  for (Eigen::Index k = 0; k < time.size(); ++k) {
    if (!Inside(time[k], window)) continue;
    excess = std::max({excess, u_cmd[k] - upper, lower - u_cmd[k]});
  }
  return excess;
}

double RangeScale(double lower, double upper) {
  if (std::isfinite(lower) && std::isfinite(upper)) return 0.5 * (upper - lower);
  const double end = std::isfinite(lower) ? std::abs(lower) : std::isfinite(upper) ? std::abs(upper) : 0;
  return end > 0 ? end : 1.0;
}

TrackingMetrics ComputeMetrics(const Trajectory& trajectory, const Plant& plant,
                               const TimeWindow& window) {
  TrackingMetrics m;
  m.window = window;
  for (Eigen::Index c = 0; c < trajectory.errors.cols(); ++c) {
    m.error_rmse.push_back(Rmse(trajectory.time, trajectory.errors.col(c), window));
  }
  const auto& shape = plant.shape();
  for (int j = 0; j < plant.num_inputs(); ++j) {
    const double lower = shape.input_lower[j], upper = shape.input_upper[j];
    const bool envelope = trajectory.command_min.cols() > j && trajectory.command_max.cols() > j;
    const bool commands = trajectory.commands.cols() > j;
    m.effort.push_back(
        envelope ? ComputeInputEffort(trajectory.time, trajectory.inputs.col(j),
                                      trajectory.command_min.col(j), trajectory.command_max.col(j),
                                      lower, upper, window)
        : commands ? ComputeInputEffort(trajectory.time, trajectory.inputs.col(j),
                                        trajectory.commands.col(j), trajectory.commands.col(j),
                                        lower, upper, window)
                   : ComputeEffort(trajectory.time, trajectory.inputs.col(j), lower, upper, window));
  }
  return m;
}

InputEffort ComputeInputEffort(const Eigen::Ref<const Eigen::VectorXd>& time,
                               const Eigen::Ref<const Eigen::VectorXd>& u,
                               const Eigen::Ref<const Eigen::VectorXd>& u_cmd_min,
                               const Eigen::Ref<const Eigen::VectorXd>& u_cmd_max, double lower,
                               double upper, const TimeWindow& window) {
  InputEffort e = ComputeEffort(time, u, lower, upper, window);
  e.command_min = std::numeric_limits<double>::infinity();
  e.command_max = -std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k < time.size(); ++k) {
    if (!Inside(time[k], window)) continue;
    e.command_min = std::min(e.command_min, u_cmd_min[k]);
    e.command_max = std::max(e.command_max, u_cmd_max[k]);
  }
  if (!(e.command_min <= e.command_max)) {  // no sample in the window (or a NaN command)
    e.command_min = e.command_max = std::numeric_limits<double>::quiet_NaN();
    return e;
  }
  // The applied input is the command clamped to the range, a monotone map: its extremes are the
  // clamped extremes of the command.
  e.max_abs = std::max({e.max_abs, std::abs(std::clamp(e.command_min, lower, upper)),
                        std::abs(std::clamp(e.command_max, lower, upper))});
  e.command_excess = std::max({0.0, e.command_max - upper, lower - e.command_min});
  e.command_excess_fraction = e.command_excess / RangeScale(lower, upper);
  return e;
}

int ErrorColumn(const Plant& plant, std::string_view signal) {
  const int n = plant.chain_order();
  for (int column = 0; column < plant.num_channels() * n; ++column) {
    if (ErrorSignalOfColumn(plant, column).name == signal) return column;
  }
  return -1;
}

SignalInfo ErrorSignalOfColumn(const Plant& plant, int column) {
  const int n = plant.chain_order();
  return ErrorSignal(plant.shape().outputs[static_cast<std::size_t>(column / n)], column % n);
}

SignalInfo ErrorSignal(const SignalInfo& output, int k) {
  static const char* const kPrefix[] = {"e_", "de_", "dde_", "d3e_", "d4e_", "d5e_", "d6e_", "d7e_"};
  std::string unit = output.unit;
  if (k == 1) unit += "/s";
  if (k >= 2) unit += "/s^" + std::to_string(k);
  return {kPrefix[k] + output.name, unit};
}

}  // namespace smctune
