#pragma once
// Shared by the fuzz targets: libFuzzer hands each target bytes; the readers under test take
// files, so the bytes go to a per-process scratch file first.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

namespace smctune::fuzz {

// Writes `text` to a scratch file of this process (same path each call) and returns its path.
// The file lies in <scratch>/configs/ beside a link <scratch>/problems to the shipped plant
// files, so that a config's `plant.file = ../problems/x.plant.ini` resolves as in configs/.
inline std::string ScratchFile(const std::string& text, const std::string& suffix) {
  namespace fs = std::filesystem;
  static const fs::path folder = [] {
    const fs::path root = fs::temp_directory_path() / ("smctune-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(root / "configs");
    std::error_code ec;
    fs::create_directory_symlink(fs::path(SMCTUNE_SOURCE_DIR) / "problems", root / "problems", ec);
    return root / "configs";
  }();
  const std::string path = (folder / ("input" + suffix)).string();
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  return path;
}

// Splits an input at its first line "%%": the file before it, one `--set` override per line
// after it.
struct SplitInput {
  std::string file;
  std::vector<std::string> overrides;
};

inline SplitInput Split(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  SplitInput in;
  const auto mark = text.find("\n%%\n");
  in.file = text.substr(0, mark);
  if (mark == std::string::npos) return in;
  std::string rest = text.substr(mark + 4);
  std::size_t start = 0;
  while (start <= rest.size()) {
    const auto end = rest.find('\n', start);
    const std::string line = rest.substr(start, end == std::string::npos ? end : end - start);
    if (!line.empty()) in.overrides.push_back(line);
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return in;
}

// With SMCTUNE_FUZZ_VERBOSE set, prints why an input was refused (to curate the corpus).
inline void Explain(const std::exception& e) {
  if (std::getenv("SMCTUNE_FUZZ_VERBOSE") != nullptr) std::fprintf(stderr, "refused: %s\n", e.what());
}

}  // namespace smctune::fuzz
