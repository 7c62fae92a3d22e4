#pragma once
// Errors caused by user input (configs, command line, plant parameters).
//
// Two tiers, as in Drake: user mistakes raise ConfigError (the CLI prints the message and exits
// with code 2); developer bugs trip SMCTUNE_CHECK, which aborts with file and line.

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

namespace smctune {

class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& message) : std::runtime_error(message) {}
  // One message per violated rule, joined by newlines.
  explicit ConfigError(const std::vector<std::string>& violations);
};

inline ConfigError::ConfigError(const std::vector<std::string>& violations)
    : std::runtime_error([&] {
        std::string joined;
        for (const auto& v : violations) {
          if (!joined.empty()) joined += '\n';
          joined += v;
        }
        return joined;
      }()) {}

}  // namespace smctune

// Internal invariant: a failure is a bug in smctune, never a user error.
#define SMCTUNE_CHECK(condition)                                                      \
  do {                                                                                \
    if (!(condition)) {                                                               \
      std::fprintf(stderr, "%s:%d: internal check failed: %s\n", __FILE__, __LINE__, \
                   #condition);                                                       \
      std::abort();                                                                   \
    }                                                                                 \
  } while (false)
