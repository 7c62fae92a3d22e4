// smctune: simulate and tune sliding-mode controllers of nonlinear plants.
#include <iostream>
#include <string>
#include <vector>

#include "smctune/cli/cli.h"

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  return smctune::RunCli(args, std::cout, std::cerr);
}
