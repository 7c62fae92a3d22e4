// INI syntax by Boost.Program_options: the config layer and the plant-file parser both read
// through ReadIniText, so every INI file follows one set of rules.

#include "smctune/core/ini_file.h"

#include <boost/program_options.hpp>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "smctune/core/config_error.h"
#include "smctune/core/violations.h"

namespace smctune {

namespace po = boost::program_options;

std::string Trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t\r\n");
  if (begin == std::string::npos) return "";
  const auto end = s.find_last_not_of(" \t\r\n");
  return s.substr(begin, end - begin + 1);
}

std::vector<std::string> Words(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

bool ParseNumber(const std::string& text, double* value) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  *value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && errno != ERANGE;
}

std::string ReadInputFile(const std::string& path, const std::string& what, std::size_t max_bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (fs::is_directory(status)) throw ConfigError("cannot read " + what + " '" + path + "': it is a folder");
  if (fs::exists(status) && !fs::is_regular_file(status)) {
    throw ConfigError("cannot read " + what + " '" + path +
                      "': it is not a regular file (a device, pipe or socket)");
  }
  std::ifstream file(path, std::ios::binary);
  if (!file) throw ConfigError("cannot read " + what + " '" + path + "': " + std::strerror(errno));
  const auto size = fs::file_size(path, ec);
  if (!ec && size > max_bytes) {
    throw ConfigError("cannot read " + what + " '" + path + "': it has " + std::to_string(size) +
                      " bytes, more than the " + std::to_string(max_bytes >> 20) +
                      " MiB an input file may have");
  }
  return std::string((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
}

IniText ReadIniText(const std::string& path) {
  std::string content = ReadInputFile(path, "config file");
  // A UTF-8 byte-order mark (editors on Windows write one) is not part of the first line.
  if (content.compare(0, 3, "\xEF\xBB\xBF") == 0) content.erase(0, 3);
  IniText ini;
  ini.path = path;
  try {
    po::options_description none;
    std::istringstream in(content);
    const po::parsed_options parsed = po::parse_config_file(in, none, true);
    Violations v;
    for (const auto& option : parsed.options) {
      const std::string value = option.value.empty() ? "" : Trim(option.value.front());
      if (!ini.values.emplace(option.string_key, value).second) {
        v.AddMessage(path + ": key " + option.string_key + " is given more than once");
      }
    }
    v.ThrowIfAny();
  } catch (const po::error& e) {
    throw ConfigError(path + ": " + e.what());
  }
  // Lines of the keys, for messages only (the values come from Boost.Program_options above,
  // which does not report lines).
  std::istringstream again(content);
  std::string line, section;
  for (int number = 1; std::getline(again, line); ++number) {
    const std::string text = Trim(line.substr(0, line.find('#')));
    if (text.size() > 2 && text.front() == '[' && text.back() == ']') {
      section = Trim(text.substr(1, text.size() - 2));
    } else if (const auto eq = text.find('='); eq != std::string::npos) {
      const std::string key = (section.empty() ? "" : section + ".") + Trim(text.substr(0, eq));
      ini.lines.emplace(key, number);
    }
  }
  return ini;
}

}  // namespace smctune
