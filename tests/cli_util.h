#pragma once
// Runs the command line in-process (tests of the CLI layer only).

#include <string>
#include <vector>

namespace smctune::test {

struct CliResult {
  int code = -1;
  std::string out, err;
};
CliResult RunCliCaptured(const std::vector<std::string>& args);

}  // namespace smctune::test
