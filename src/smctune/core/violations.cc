#include "smctune/core/violations.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "smctune/core/config_error.h"

namespace smctune {

std::string FormatNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[32];
  if (value == std::floor(value) && std::abs(value) < 1e15) {
    std::snprintf(buffer, sizeof(buffer), "%.0f", value);
    return buffer;
  }
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof(buffer), "%.*g", precision, value);
    if (std::strtod(buffer, nullptr) == value) break;
  }
  return buffer;
}

std::string FormatSignificant(double value, int digits) {
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%.*g", digits, value);
  return buffer;
}

std::string FormatFixed(double value, int digits) {
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%.*f", digits, value);
  return buffer;
}

void Violations::Add(std::string_view key, double value, std::string_view rule) {
  Add(key, FormatNumber(value), rule);
}

std::string ShownValue(std::string_view value) {
  constexpr std::size_t kWhole = 80, kShown = 60;
  if (value.size() <= kWhole) return std::string(value);
  return std::string(value.substr(0, kShown)) + "... (" + std::to_string(value.size()) +
         " characters)";
}

void Violations::Add(std::string_view key, std::string_view value, std::string_view rule) {
  std::string message(key);
  message += " = ";
  message += ShownValue(value);
  message += " violates: ";
  message += rule;
  messages_.push_back(std::move(message));
}

void Violations::AddMessage(std::string message) { messages_.push_back(std::move(message)); }

void Violations::RequireFinite(std::string_view key, double value) {
  if (!std::isfinite(value)) Add(key, value, std::string(key) + " must be finite");
}

void Violations::RequireWhole(std::string_view key, double value, double lower, double upper) {
  if (!(value == std::floor(value) && value >= lower && value <= upper)) {
    Add(key, value, "a whole number in [" + FormatNumber(lower) + ", " + FormatNumber(upper) + "]");
  }
}

void Violations::RequirePositive(std::string_view key, double value) {
  if (!(value > 0) || !std::isfinite(value)) Add(key, value, std::string(key) + " > 0 (finite)");
}

void Violations::RequireNonNegative(std::string_view key, double value) {
  if (!(value >= 0) || !std::isfinite(value)) {
    Add(key, value, std::string(key) + " >= 0 (finite)");
  }
}

std::string IntervalRule(std::string_view key, double lower, double upper, bool lower_open,
                         bool upper_open) {
  std::string rule;
  if (std::isfinite(lower)) rule += FormatNumber(lower) + (lower_open ? " < " : " <= ");
  rule += key;
  if (std::isfinite(upper)) rule += std::string(upper_open ? " < " : " <= ") + FormatNumber(upper);
  if (!std::isfinite(lower) && !std::isfinite(upper)) rule += " finite";
  return rule;
}

void Violations::RequireInRange(std::string_view key, double value, double lower, double upper,
                                bool lower_open, bool upper_open) {
  const bool ok = std::isfinite(value) && (lower_open ? value > lower : value >= lower) &&
                  (upper_open ? value < upper : value <= upper);
  if (!ok) Add(key, value, IntervalRule(key, lower, upper, lower_open, upper_open));
}

void Violations::Append(const Violations& other) {
  messages_.insert(messages_.end(), other.messages_.begin(), other.messages_.end());
}

void Violations::ThrowIfAny() const {
  if (!messages_.empty()) throw ConfigError(messages_);
}

}  // namespace smctune
