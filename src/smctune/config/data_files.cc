#include "smctune/config/data_files.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <system_error>

namespace smctune {

namespace fs = std::filesystem;

namespace {

bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

bool IsDir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

// The folders searched for `sub` (configs or problems): ./sub, then DataDirs()/sub.
std::vector<fs::path> Folders(const char* sub) {
  std::vector<fs::path> folders = {fs::path(sub)};
  for (const auto& dir : DataDirs()) folders.push_back(fs::path(dir) / sub);
  return folders;
}

std::string Resolve(const std::string& given, const char* sub,
                    const std::vector<std::string>& suffixes) {
  const fs::path path(given);
  if (given.empty() || IsFile(path)) return given;
  // "configs/NAME.ini" from another folder: the shipped file of that name.
  if (path.is_relative() && *path.begin() == sub) {
    for (const auto& dir : DataDirs()) {
      if (IsFile(fs::path(dir) / path)) return (fs::path(dir) / path).lexically_normal().string();
    }
  }
  if (path.has_parent_path()) return given;
  for (const auto& folder : Folders(sub)) {
    for (const auto& suffix : suffixes) {
      const fs::path candidate = folder / (given + suffix);
      if (IsFile(candidate)) return candidate.lexically_normal().string();
    }
  }
  return given;
}

}  // namespace

std::vector<std::string> DataDirs() {
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("SMCTUNE_DATA_DIR"); env != nullptr && *env != '\0') {
    candidates.emplace_back(env);
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) candidates.push_back(exe.parent_path().parent_path() / "share" / "smctune");
#ifdef SMCTUNE_INSTALL_DATA_DIR
  candidates.emplace_back(SMCTUNE_INSTALL_DATA_DIR);
#endif
#ifdef SMCTUNE_SOURCE_DATA_DIR
  candidates.emplace_back(SMCTUNE_SOURCE_DATA_DIR);
#endif
  std::vector<std::string> dirs;
  for (const auto& c : candidates) {
    const std::string dir = c.lexically_normal().string();
    if (IsDir(c) && std::find(dirs.begin(), dirs.end(), dir) == dirs.end()) dirs.push_back(dir);
  }
  return dirs;
}

std::string ResolveConfigPath(const std::string& given) {
  return Resolve(given, "configs", {"", ".tune.ini", ".ini"});
}

std::string ResolvePlantFilePath(const std::string& given) {
  return Resolve(given, "problems", {"", ".plant.ini"});
}

std::vector<std::string> FindPlantFiles() {
  std::map<std::string, std::string> first;  // file name -> path
  for (const auto& folder : Folders("problems")) {
    std::error_code ec;
    for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      const std::string suffix = ".plant.ini";
      if (name.size() > suffix.size() &&
          name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
        first.emplace(name, it->path().lexically_normal().string());
      }
    }
  }
  std::vector<std::string> paths;
  for (const auto& entry : first) paths.push_back(entry.second);
  return paths;
}

}  // namespace smctune
