#pragma once
// Scalar metrics of a simulated trajectory over a closed time window [start_s, end_s].
//
// RMSE of e on the uniform grid: sqrt(mean_k e(t_k)^2) over the grid points inside the window,
// both ends included (docs/models.md). Effort metrics of an input u over the same points:
//   max |u|, RMS u, total variation per second sum_k |u_{k+1} - u_k| / (end - start) (a measure of
//   chattering), and the fraction of points at the saturation limits.

#include <Eigen/Core>
#include <cmath>
#include <string_view>
#include <string>
#include <vector>

#include "smctune/core/enum_names.h"
#include "smctune/core/violations.h"
#include "smctune/model/plant.h"
#include "smctune/sim/simulate.h"

namespace smctune {

struct TimeWindow {
  double start_s = 0;
  double end_s = 0;
};

// Validates a window against a horizon; keys name the config fields.
Violations FindViolations(const TimeWindow& window, double horizon_s, const std::string& section);

double Rmse(const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const Eigen::VectorXd>& signal,
            const TimeWindow& window);

struct InputEffort {
  double max_abs = 0;                // input unit
  double rms = 0;                    // input unit
  double total_variation_per_s = 0;  // input unit / s
  double saturated_fraction = 0;     // 1
  // How far the law's command u_cmd (before saturation) leaves [lower, upper]: the largest
  // distance over the window (input unit), and that distance over RangeScale (1).
  double command_excess = 0;
  double command_excess_fraction = 0;
  // The extremes of u_cmd over the window between the output samples too (Trajectory::
  // command_min/max: every accepted integrator step, or every hold sample); input unit. max_abs
  // and command_excess include them.
  double command_min = 0;
  double command_max = 0;
};

InputEffort ComputeEffort(const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const Eigen::VectorXd>& u,
                          double lower, double upper, const TimeWindow& window);
// max_k dist(u_cmd(t_k), [lower, upper]) over the window (0 inside the range).
double CommandExcess(const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const Eigen::VectorXd>& u_cmd,
                     double lower, double upper, const TimeWindow& window);
// ComputeEffort of the applied input u with the command's extremes over each output interval
// [t_k, t_k+1), u_cmd_min and u_cmd_max (Trajectory::command_min/max): max_abs is also the
// largest |clamp(u_cmd)| between the samples, command_excess the largest distance of u_cmd from
// [lower, upper] between them, command_min/max its extremes. RMS, total variation and the
// saturated fraction are the samples' (measures of the sampled signal).
InputEffort ComputeInputEffort(const Eigen::Ref<const Eigen::VectorXd>& time,
                               const Eigen::Ref<const Eigen::VectorXd>& u,
                               const Eigen::Ref<const Eigen::VectorXd>& u_cmd_min,
                               const Eigen::Ref<const Eigen::VectorXd>& u_cmd_max, double lower,
                               double upper, const TimeWindow& window);
// The scale of an input range: half its width if finite, else the magnitude of its finite end
// (1 input unit if that is 0 or there is none).
double RangeScale(double lower, double upper);

// The measure of a tracking error over the window that the objective scores (per channel):
//   RMSE   sqrt(mean_k e_k^2)                     (the default; output unit)
//   IAE    integral |e| dt        (trapezoid rule; output unit x s)
//   ITAE   integral t |e| dt      (trapezoid rule, t from 0; output unit x s^2)
//   max    max_k |e_k|                            (output unit)
enum class ErrorMeasure { kRmse, kIae, kItae, kMaxAbs };
template <>
struct EnumTable<ErrorMeasure> {
  static constexpr EnumName<ErrorMeasure> kNames[] = {
      {ErrorMeasure::kRmse, "rmse"}, {ErrorMeasure::kIae, "iae"}, {ErrorMeasure::kItae, "itae"},
      {ErrorMeasure::kMaxAbs, "max"}};
};
double MeasureError(ErrorMeasure measure, const Eigen::Ref<const Eigen::VectorXd>& time,
                    const Eigen::Ref<const Eigen::VectorXd>& e, const TimeWindow& window);

// Time-domain requirements on a tracked output over the window (NaN: none), per channel:
//   overshoot        max(0, max_k s (y_k - r_end)) / |r_end - y_start|, s = sign(r_end - y_start):
//                    the fraction by which y passes the reference's final value (undefined, and
//                    not penalised, when r_end = y_start);
//   settling_time_s  the time from the window's start after which |e| stays within
//                    settling_band (the window's length if it never does);
//   max_error        max |e| over t >= max_error_after_s;
//   final_error      |e| at the window's end (steady-state error).
struct Requirements {
  double overshoot = NAN;         // 1 (fraction of the step)
  double settling_time_s = NAN;   // s
  double settling_band = NAN;     // output unit, > 0 when settling_time_s is given
  double max_error = NAN;         // output unit
  double max_error_after_s = 0;   // s
  double final_error = NAN;       // output unit
  bool any() const {
    return !std::isnan(overshoot) || !std::isnan(settling_time_s) || !std::isnan(max_error) ||
           !std::isnan(final_error);
  }
};

// The four values the requirements bound, in their order (NaN overshoot: undefined).
struct ResponseMetrics {
  double overshoot = NAN, settling_time_s = NAN, max_error = NAN, final_error = NAN;
};
std::vector<std::string> RequirementNames();  // "overshoot", "settling_time_s", ...
ResponseMetrics ComputeResponse(const Eigen::Ref<const Eigen::VectorXd>& time,
                                const Eigen::Ref<const Eigen::VectorXd>& y,
                                const Eigen::Ref<const Eigen::VectorXd>& reference,
                                const TimeWindow& window, double settling_band,
                                double max_error_after_s);

// Every metric of one run, named for reports: "rmse_e_x_p" style keys are built by the caller.
struct TrackingMetrics {
  TimeWindow window;
  // rmse[i*n + k]: RMSE of e^(k) of channel i.
  std::vector<double> error_rmse;
  std::vector<InputEffort> effort;  // per input
};

TrackingMetrics ComputeMetrics(const Trajectory& trajectory, const Plant& plant,
                               const TimeWindow& window);

// Name of the k-th derivative error of output `output`: "e_q1", "de_q1", "dde_x_p", ... with its
// SI unit ("rad", "rad/s", ...).
SignalInfo ErrorSignal(const SignalInfo& output, int k);

// Column of an error signal ("e_x_p", "de_q1") in Trajectory::errors and
// TrackingMetrics::error_rmse; -1 if the plant has no such signal.
int ErrorColumn(const Plant& plant, std::string_view signal);
// The error signal of a column (inverse of ErrorColumn).
SignalInfo ErrorSignalOfColumn(const Plant& plant, int column);

}  // namespace smctune
