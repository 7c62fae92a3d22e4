#pragma once
// The one INI reader of smctune (configs and plant files): INI syntax by Boost.Program_options
// (sections, `#` comments), plus the line of every key for messages. Also the small text helpers
// the config and plant-file layers share.

#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace smctune {

// An INI file as "section.key" -> value (trimmed), with the line of each key.
struct IniText {
  std::string path;
  std::map<std::string, std::string> values;
  std::map<std::string, int> lines;
};

// Reads an INI file. Throws ConfigError naming the file when it cannot be read, is a folder,
// has invalid syntax or gives a key more than once (every such key is reported).
IniText ReadIniText(const std::string& path);

// Reads a whole input file (`what` names it in messages: "config file", "gains.json"). Throws
// ConfigError when it cannot be read, is a folder, is not a regular file (a device or a pipe
// would never end) or is larger than `max_bytes`.
std::string ReadInputFile(const std::string& path, const std::string& what,
                          std::size_t max_bytes = std::size_t{16} << 20);

// Strips blanks (space, tab, CR, LF) at both ends.
std::string Trim(const std::string& text);
// Whitespace-separated words.
std::vector<std::string> Words(const std::string& text);
// strtod of the whole text, refusing empty text, trailing characters and out-of-range values.
bool ParseNumber(const std::string& text, double* value);

}  // namespace smctune
