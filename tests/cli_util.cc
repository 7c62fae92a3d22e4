#include "tests/cli_util.h"

#include <sstream>

#include "smctune/cli/cli.h"

namespace smctune::test {

CliResult RunCliCaptured(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  CliResult r;
  r.code = RunCli(args, out, err);
  r.out = out.str();
  r.err = err.str();
  return r;
}

}  // namespace smctune::test
