#include "smctune/core/param_spec.h"

#include <cmath>

#include "smctune/core/config_error.h"

namespace smctune {

ParamValues DefaultValues(const std::vector<ParamSpec>& specs) {
  ParamValues values;
  for (const auto& s : specs) values[s.name] = s.default_value;
  return values;
}

ParamValues NominalValues(const std::vector<ParamSpec>& specs) {
  ParamValues values;
  for (const auto& s : specs) {
    values[s.name] = std::isnan(s.nominal_value) ? s.default_value : s.nominal_value;
  }
  return values;
}

Violations ValidateValues(const std::vector<ParamSpec>& specs, const ParamValues& values,
                          const std::string& section) {
  Violations v;
  for (const auto& s : specs) {
    const std::string key = section + "." + s.name;
    auto it = values.find(s.name);
    if (it == values.end()) {
      v.AddMessage(key + " is missing");
      continue;
    }
    if (s.is_choice()) {
      const double index = it->second;
      if (!(index >= 0 && index < static_cast<double>(s.choices.size())) ||
          index != std::floor(index)) {
        v.Add(key, index, "valid choices are: " + JoinNames(s.choices));
      }
      continue;
    }
    v.RequireInRange(key, it->second, s.lower, s.upper, s.lower_open, s.upper_open);
  }
  for (const auto& [name, value] : values) {
    bool known = false;
    for (const auto& s : specs) known = known || s.name == name;
    if (!known) v.Add(section + "." + name, value, "unknown parameter");
  }
  return v;
}

double Get(const ParamValues& values, const std::string& name) {
  auto it = values.find(name);
  SMCTUNE_CHECK(it != values.end());
  return it->second;
}

const std::string& ChoiceName(const ParamSpec& spec, double value) {
  const auto index = static_cast<std::size_t>(value);
  SMCTUNE_CHECK(spec.is_choice() && index < spec.choices.size());
  return spec.choices[index];
}

int FindChoice(const ParamSpec& spec, const std::string& name) {
  for (std::size_t i = 0; i < spec.choices.size(); ++i) {
    if (spec.choices[i] == name) return static_cast<int>(i);
  }
  return -1;
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string joined;
  for (const auto& n : names) {
    if (!joined.empty()) joined += ", ";
    joined += n;
  }
  return joined;
}

ParamSpec WithHeldOut(ParamSpec spec, double lower, double upper) {
  spec.held_out_lower = lower;
  spec.held_out_upper = upper;
  return spec;
}

}  // namespace smctune
