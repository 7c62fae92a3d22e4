// Fuzz target: the config readers (`simulate` and `tune` configs) with `--set` merging.
// Input: an INI config, optionally a line "%%" and one KEY=VALUE override per line. The first
// byte's low bit picks the reader. Every input must load or end in ConfigError; anything else
// (another exception, a crash, a sanitizer report, a hang) is a finding.

#include <cstddef>
#include <cstdint>

#include "smctune/config/run_config.h"
#include "smctune/config/tune_config.h"
#include "smctune/core/config_error.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool tune = (data[0] & 1) != 0;
  const auto in = smctune::fuzz::Split(data + 1, size - 1);
  const std::string path = smctune::fuzz::ScratchFile(in.file, ".ini");
  try {
    if (tune) {
      (void)smctune::LoadTuneConfig(path, in.overrides);
    } else {
      (void)smctune::LoadRunConfig(path, in.overrides);
    }
  } catch (const smctune::ConfigError& e) {
    smctune::fuzz::Explain(e);
  }
  return 0;
}
