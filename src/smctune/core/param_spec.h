#pragma once
// Named scalar parameters with units, admissible ranges and provenance.
//
// Plants declare their physical parameters, their "truth" deviations and their scenario settings
// as ParamSpec lists; the CLI turns each into a config key (`plant.m1`, `truth.delta`, ...), and
// validation messages are generated from the same spec, so docs, errors and code cannot drift.

#include <limits>
#include <map>
#include <string>
#include <vector>

#include "smctune/core/violations.h"

namespace smctune {

struct ParamSpec {
  std::string name;         // lower_snake key within its section
  double default_value = 0;  // for a choice parameter: index into `choices`
  std::string unit;         // SI unit ("kg", "m", "Pa", "1" for dimensionless)
  std::string description;  // one line
  std::string provenance;   // spec tag: [P], [P*], [LUT], [A], [D]
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  bool lower_open = false;
  bool upper_open = false;
  // Non-empty for an enumerated parameter: the config holds one of these strings and the value
  // is its index.
  std::vector<std::string> choices;
  // Uncertainty bounds (truth deviations only): the range the tuner may sample. Defaults to the
  // admissible range when not given.
  double uncertainty_lower = std::numeric_limits<double>::quiet_NaN();
  double uncertainty_upper = std::numeric_limits<double>::quiet_NaN();
  // The value the controller's nominal model assumes (truth deviations only).
  double nominal_value = std::numeric_limits<double>::quiet_NaN();
  // The range the held-out evaluation of `smctune report` samples (truth deviations and scenario
  // settings), disjoint in distribution from the tuning set; NaN: fixed at default_value.
  double held_out_lower = std::numeric_limits<double>::quiet_NaN();
  double held_out_upper = std::numeric_limits<double>::quiet_NaN();

  bool is_choice() const { return !choices.empty(); }
};

using ParamValues = std::map<std::string, double>;

// Sets a spec's held-out range (returns the spec, for tables built in place).
ParamSpec WithHeldOut(ParamSpec spec, double lower, double upper);

// Values of all specs at their defaults.
ParamValues DefaultValues(const std::vector<ParamSpec>& specs);
// Values of all specs at their nominal values (truth deviations).
ParamValues NominalValues(const std::vector<ParamSpec>& specs);

// Checks every value against its spec; `section` prefixes the keys in messages ("plant").
// Unknown names and missing names are violations too.
Violations ValidateValues(const std::vector<ParamSpec>& specs, const ParamValues& values,
                          const std::string& section);

// Reads a value that must be present (internal invariant: validated values are complete).
double Get(const ParamValues& values, const std::string& name);

// Human-readable text of a choice value, e.g. "corrected".
const std::string& ChoiceName(const ParamSpec& spec, double value);
// Finds a choice by name; returns -1 if absent.
int FindChoice(const ParamSpec& spec, const std::string& name);

// "a, b, c"
std::string JoinNames(const std::vector<std::string>& names);

}  // namespace smctune
