#pragma once
// Scalar metrics of a simulated trajectory over a closed time window [start_s, end_s].
//
// RMSE of e on the uniform grid: sqrt(mean_k e(t_k)^2) over the grid points inside the window,
// both ends included (spec §1, §8). Effort metrics of an input u over the same points:
//   max |u|, RMS u, total variation per second sum_k |u_{k+1} - u_k| / (end - start) (a measure of
//   chattering), and the fraction of points at the saturation limits.

#include <Eigen/Core>
#include <string>
#include <vector>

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

double Rmse(const Eigen::VectorXd& time, const Eigen::Ref<const Eigen::VectorXd>& signal,
            const TimeWindow& window);

struct InputEffort {
  double max_abs = 0;                // input unit
  double rms = 0;                    // input unit
  double total_variation_per_s = 0;  // input unit / s
  double saturated_fraction = 0;     // 1
};

InputEffort ComputeEffort(const Eigen::VectorXd& time, const Eigen::Ref<const Eigen::VectorXd>& u,
                          double lower, double upper, const TimeWindow& window);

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
