#pragma once
// The command-line interface. Exit codes: 0 success, 1 runtime failure (a simulation that did
// not finish, an I/O error), 2 usage or configuration error (nothing is written then), 130
// interrupted.

#include <iosfwd>
#include <string>
#include <vector>

namespace smctune {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;
constexpr int kExitInterrupted = 130;

// args excludes the program name. Never throws.
int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace smctune
