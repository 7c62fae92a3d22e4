#include "smctune/optim/sensitivity.h"

#include <Eigen/SVD>
#include <cmath>
#include <limits>

#include "smctune/core/config_error.h"

namespace smctune {

bool AnalyseSensitivity(LeastSquaresObjective& objective, const Eigen::VectorXd& x,
                        const Eigen::VectorXd& gains,
                        const std::vector<double>& coordinate_per_log_gain,
                        double relative_step, double poorly_determined_ratio,
                        SensitivityResult* result) {
  const int n = objective.num_parameters();
  SMCTUNE_CHECK(x.size() == n && gains.size() == n &&
                static_cast<int>(coordinate_per_log_gain.size()) == n);
  Eigen::VectorXd r;
  if (!ResidualJacobian(objective, x, relative_step, &r, &result->jacobian)) return false;
  result->cost = 0.5 * r.squaredNorm();
  // dr/d ln g = dr/dx dx/d ln g: unchanged for x = ln g, times g for x = g.
  Eigen::MatrixXd scaled = result->jacobian;
  for (int i = 0; i < n; ++i) {
    scaled.col(i) *= coordinate_per_log_gain[static_cast<std::size_t>(i)];
  }
  result->log_sensitivity = scaled.transpose() * r / result->cost;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled, Eigen::ComputeThinV);
  result->singular_values = svd.singularValues();
  result->directions = svd.matrixV();
  const double largest = result->singular_values[0];
  const double smallest = result->singular_values[n - 1];
  result->condition_number =
      smallest > 0 ? largest / smallest : std::numeric_limits<double>::infinity();
  result->poorly_determined.clear();
  for (int i = 0; i < n; ++i) {
    if (result->singular_values[i] < poorly_determined_ratio * largest) {
      result->poorly_determined.push_back(i);
    }
  }
  return true;
}

}  // namespace smctune
