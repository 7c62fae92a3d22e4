#pragma once
// Names and parsing of a config enum from its ToString (found by argument-dependent lookup), so
// that every enum key reports the same message: "KEY = TEXT violates: valid choices are: ...".

#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include "smctune/core/config_error.h"
#include "smctune/core/param_spec.h"

namespace smctune {

template <typename Enum>
std::vector<std::string> EnumNames(std::initializer_list<Enum> values) {
  std::vector<std::string> names;
  for (Enum e : values) names.emplace_back(ToString(e));
  return names;
}

// Throws ConfigError naming `key` and listing the valid choices.
template <typename Enum>
Enum ParseEnum(std::string_view text, const std::string& key, std::initializer_list<Enum> values) {
  for (Enum e : values) {
    if (ToString(e) == text) return e;
  }
  throw ConfigError(key + " = " + std::string(text) +
                    " violates: valid choices are: " + JoinNames(EnumNames(values)));
}

}  // namespace smctune
