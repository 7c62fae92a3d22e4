// Fuzz target: the gains.json reader of `smctune report` (ParseTuningResult) and the validation
// of the tune config stored in it (LoadStoredTuneConfig), as `report` runs them. Every input
// must load or end in ConfigError; anything else is a finding.

#include <cstddef>
#include <cstdint>
#include <string>

#include "smctune/config/tune_config.h"
#include "smctune/core/config_error.h"
#include "smctune/report/json_io.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto result = smctune::ParseTuningResult(text, "fuzz/gains.json");
    (void)smctune::LoadStoredTuneConfig(result, "fuzz/gains.json");
  } catch (const smctune::ConfigError& e) {
    smctune::fuzz::Explain(e);
  }
  return 0;
}
