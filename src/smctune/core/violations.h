#pragma once
// Collecting rule violations of user-supplied values.
//
// Every message has the form  "<key> = <value> violates: <rule>"  so that a user can grep the
// config file, the docs and the code for the same key. Validation functions collect all
// violations instead of stopping at the first one (an improvement on Ceres' IsValid).

#include <string>
#include <string_view>
#include <vector>

namespace smctune {

// Formats a double the way it should be echoed back to a user: shortest round-trip form.
std::string FormatNumber(double value);
// printf "%.*g" and "%.*f" for tables.
std::string FormatSignificant(double value, int digits);
std::string FormatFixed(double value, int digits);

class Violations {
 public:
  // Adds "<key> = <value> violates: <rule>".
  void Add(std::string_view key, double value, std::string_view rule);
  void Add(std::string_view key, std::string_view value, std::string_view rule);
  // Adds a free-form message (already naming key, value and rule).
  void AddMessage(std::string message);

  void RequireFinite(std::string_view key, double value);
  void RequirePositive(std::string_view key, double value);     // value > 0
  void RequireNonNegative(std::string_view key, double value);  // value >= 0
  // lower <= value <= upper (closed), or with open ends as flagged.
  void RequireInRange(std::string_view key, double value, double lower, double upper,
                      bool lower_open = false, bool upper_open = false);
  // A whole number in [lower, upper] ("a whole number in [lower, upper]").
  void RequireWhole(std::string_view key, double value, double lower, double upper);

  bool empty() const { return messages_.empty(); }
  const std::vector<std::string>& messages() const { return messages_; }
  void Append(const Violations& other);
  // Throws ConfigError with all messages if any were collected.
  void ThrowIfAny() const;

 private:
  std::vector<std::string> messages_;
};

// `value` as a message shows it: whole up to 80 characters, else its first 60 and how long it
// is ("0.12345... (100000 characters)"), so that a pasted blob does not flood the terminal.
std::string ShownValue(std::string_view value);

// "lower < key < upper" style text of an interval rule.
std::string IntervalRule(std::string_view key, double lower, double upper, bool lower_open,
                         bool upper_open);

}  // namespace smctune
