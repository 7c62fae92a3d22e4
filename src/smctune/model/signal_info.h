#pragma once
// The name and unit of one signal (a state, an input, a tracked output).

#include <string>

namespace smctune {

struct SignalInfo {
  std::string name;  // lower_snake, used in CSV headers
  std::string unit;  // SI unit in ASCII ("rad/s", "m/s^2", "N*m")
};

}  // namespace smctune
