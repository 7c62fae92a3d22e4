#pragma once
// The trajectory as CSV: a header row, one column per signal, SI units in the header names
// ("q1_rad", "dq1_rad_per_s", "u_V", "p1_Pa"). Ready for pandas or MATLAB.

#include <string>
#include <vector>

#include "smctune/model/controller.h"
#include "smctune/model/plant.h"
#include "smctune/sim/simulate.h"

namespace smctune {

// "rad/s^2" -> "rad_per_s2", "N*m" -> "N_m"; "" or "1" -> no suffix.
std::string UnitSuffix(const std::string& unit);
// unit / s^exponent: ("rad", 2) -> "rad/s^2"; exponent 0 -> unit; ("rad", -1) -> "rad*s".
std::string PerSecondUnit(const std::string& unit, int exponent);
// name + "_" + UnitSuffix(unit).
std::string ColumnName(const SignalInfo& signal);

// Header names, in the column order of TrajectoryCsv.
std::vector<std::string> TrajectoryColumns(const Plant& plant, const Controller& controller);
std::string TrajectoryCsv(const Trajectory& trajectory, const Plant& plant,
                          const Controller& controller);

}  // namespace smctune
