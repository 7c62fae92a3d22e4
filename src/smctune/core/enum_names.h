#pragma once
// One table per config enum gives its names both ways: ToString, the list of valid names and
// parsing, with the same message for every enum key ("KEY = TEXT violates: valid choices are:
// ..."). Each enum declares `constexpr EnumName<E> kNames[] = {{E::kA, "a"}, ...}` once, in the
// order its choices are listed.

#include <string>
#include <string_view>
#include <vector>

#include "smctune/core/config_error.h"
#include "smctune/core/param_spec.h"

namespace smctune {

template <typename Enum>
struct EnumName {
  Enum value;
  const char* name;
};

// The name of `value` ("?" for a value the table lacks, which a complete table never has).
template <typename Enum, std::size_t N>
constexpr std::string_view NameOf(const EnumName<Enum> (&table)[N], Enum value) {
  for (const auto& entry : table) {
    if (entry.value == value) return entry.name;
  }
  return "?";
}

template <typename Enum, std::size_t N>
std::vector<std::string> NamesOf(const EnumName<Enum> (&table)[N]) {
  std::vector<std::string> names;
  for (const auto& entry : table) names.emplace_back(entry.name);
  return names;
}

// Throws ConfigError naming `key` and listing the valid choices.
template <typename Enum, std::size_t N>
Enum ParseName(std::string_view text, const std::string& key, const EnumName<Enum> (&table)[N]) {
  for (const auto& entry : table) {
    if (text == entry.name) return entry.value;
  }
  throw ConfigError(key + " = " + std::string(text) +
                    " violates: valid choices are: " + JoinNames(NamesOf(table)));
}

// Specialised next to each config enum (see the top of this file).
template <typename Enum>
struct EnumTable;

// Found by argument-dependent lookup for every enum with a table.
template <typename Enum, typename Table = EnumTable<Enum>>
constexpr auto ToString(Enum value) -> decltype(Table::kNames, std::string_view()) {
  return NameOf(Table::kNames, value);
}

template <typename Enum>
std::vector<std::string> NamesOf() {
  return NamesOf(EnumTable<Enum>::kNames);
}

template <typename Enum>
Enum ParseName(std::string_view text, const std::string& key) {
  return ParseName(text, key, EnumTable<Enum>::kNames);
}

}  // namespace smctune
