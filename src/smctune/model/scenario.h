#pragma once
// A scenario: what the closed loop is asked to do (plain data, built by the plant table).

#include <Eigen/Core>
#include <memory>
#include <string>

#include "smctune/model/reference.h"

namespace smctune {

struct Scenario {
  std::string name;                            // e.g. "tracking", "regulation"
  Eigen::VectorXd x0;                          // initial physical state (SI)
  double horizon_s = 0;                        // simulated time span [0, horizon_s]
  std::shared_ptr<const Reference> reference;  // y_d(t) and its derivatives
};

}  // namespace smctune
