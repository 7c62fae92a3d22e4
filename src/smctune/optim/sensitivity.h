#pragma once
// Sensitivity of a least-squares objective at a point (for the report of issue 4): from the
// Jacobian of the residuals (Ceres' cost function of the local stage, central differences
// clamped at the bounds), in log-gain units.
//
// With cost J = 0.5 ||r||^2 and parameters g (searched as x = ln g or x = g):
//   normalised sensitivity    s_i = d ln J / d ln g_i = g_i (J_r^T r)_i / J   (per unit ln g)
//   scaled Jacobian           S = dr / d ln g   (columns of dr/dx times g for linear x)
// Singular values of S tell how well the data determine each combination of ln g; a direction
// whose singular value is below `poorly_determined_ratio` times the largest is poorly determined.

#include <Eigen/Core>
#include <vector>

#include "smctune/optim/least_squares_objective.h"

namespace smctune {

struct SensitivityResult {
  double cost = 0;
  Eigen::MatrixXd jacobian;          // dr/dx, num_residuals x num_parameters
  Eigen::VectorXd log_sensitivity;   // d ln J / d ln g
  Eigen::VectorXd singular_values;   // of S, descending
  Eigen::MatrixXd directions;        // right singular vectors (columns), in ln g
  double condition_number = 0;       // largest / smallest singular value (inf if rank deficient)
  std::vector<int> poorly_determined;  // indices into singular_values
};

// `gains` are the parameters in gain units (g), `coordinate_per_log_gain[i]` is dx_i / d ln g_i
// at them (1 where x_i = ln g_i, g_i where x_i = g_i; SearchDimension::CoordinatePerLogGain).
// Returns false if the residuals cannot be evaluated at x.
bool AnalyseSensitivity(LeastSquaresObjective& objective, const Eigen::VectorXd& x,
                        const Eigen::VectorXd& gains,
                        const std::vector<double>& coordinate_per_log_gain,
                        double relative_step, double poorly_determined_ratio,
                        SensitivityResult* result);

// The Jacobian dr/dx of the local stage's cost function at x (central differences, steps
// relative to max(|x_i|, 1), one-sided at a bound). Defined in local_refine.cc (Ceres).
bool ResidualJacobian(LeastSquaresObjective& objective, const Eigen::VectorXd& x,
                      double relative_step, Eigen::VectorXd* residuals, Eigen::MatrixXd* jacobian);

}  // namespace smctune
