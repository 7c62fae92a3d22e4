// Fuzz target: the plant-file parser (every section, every expression compiled by muparser and
// evaluated at each scenario's initial state) and, on inputs whose first byte is odd, the
// expression compiler alone (one expression over x, y, t, then evaluated). Every input must
// parse or end in ConfigError / ExpressionError; anything else is a finding.

#include <cstddef>
#include <cstdint>
#include <string>

#include "smctune/core/config_error.h"
#include "smctune/core/expression.h"
#include "smctune/core/ini_file.h"
#include "smctune/problems/plant_file.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  if ((data[0] & 1) != 0) {
    try {
      smctune::ExpressionProgram program({"x", "y", "t"});
      const int e = program.Add(text);
      auto& evaluator = program.ThreadEvaluator();
      evaluator.variables()[0] = 0.5;
      evaluator.variables()[1] = -2.0;
      evaluator.variables()[2] = 0.0;
      (void)evaluator.Evaluate(e);
    } catch (const smctune::ExpressionError&) {
    }
    return 0;
  }
  try {
    const auto ini = smctune::ReadIniText(smctune::fuzz::ScratchFile(text, ".plant.ini"));
    (void)smctune::ParsePlantFile(ini);
  } catch (const smctune::ConfigError& e) {
    smctune::fuzz::Explain(e);
  }
  return 0;
}
