#include "smctune/config/key_reader.h"

#include <filesystem>

#include "smctune/config/data_files.h"
#include "smctune/problems/plant_file.h"
#include "smctune/problems/plant_table.h"

namespace smctune {

TextMap ReadConfigKeys(const std::string& path, std::map<std::string, std::string>* inherited) {
  std::vector<IniText> files = {ReadIniText(path)};  // the config, its base, the base's base...
  for (;;) {
    const IniText& file = files.back();
    const auto it = file.values.find("config.base");
    if (it == file.values.end()) break;
    const std::string& base = it->second;
    const std::string shown = base.empty() ? "(empty)" : ShownValue(base);
    const std::string given = file.path + ": config.base = " + shown + " violates: ";
    if (base.empty() || base.find('/') != std::string::npos || base == "." || base == "..") {
      throw ConfigError(given + "a file name in the same folder as " + file.path);
    }
    const std::string base_path = (std::filesystem::path(file.path).parent_path() / base).string();
    for (const IniText& seen : files) {
      if (std::filesystem::path(seen.path).filename() == base) {
        throw ConfigError(given + "no config may be its own base (a cycle through " + seen.path +
                          ")");
      }
    }
    try {
      files.push_back(ReadIniText(base_path));
    } catch (const ConfigError& e) {
      throw ConfigError(given + "the base config must be readable: " + e.what());
    }
  }
  TextMap keys;
  inherited->clear();
  for (auto file = files.rbegin(); file != files.rend(); ++file) {
    for (const auto& [key, value] : file->values) {
      if (key == "config.base") continue;
      keys[key] = value;
      if (file + 1 == files.rend()) {
        inherited->erase(key);
      } else {
        (*inherited)[key] = file->path;
      }
    }
  }
  return keys;
}

TextMap ParseOverrides(const std::vector<std::string>& overrides) {
  TextMap values;
  Violations v;
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    const std::string key = eq == std::string::npos ? "" : Trim(o.substr(0, eq));
    if (key.empty()) {
      v.AddMessage("--set " + o + ": expected KEY=VALUE, e.g. --set simulation.rel_tol=1e-8");
      continue;
    }
    values[key] = Trim(o.substr(eq + 1));
  }
  v.ThrowIfAny();
  return values;
}

std::string Lookup(const TextMap& values, const std::string& key, const std::string& fallback) {
  auto it = values.find(key);
  return it != values.end() ? it->second : fallback;
}

// `path` relative to the working directory if it lies below it, else absolute.
std::string PortablePath(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path absolute = fs::absolute(path, ec).lexically_normal();
  const fs::path relative = absolute.lexically_relative(fs::current_path(ec));
  const bool below = !relative.empty() && *relative.begin() != "..";
  return below ? relative.string() : absolute.string();
}

void KeyReader::CheckKnownKeys() {
  for (const auto& [key, value] : given_) {
    if (table_.Find(key) != nullptr) continue;
    if (key == "config.base") {  // read by ReadConfigKeys from a file; --set cannot give it
      violations_.AddMessage(Where(key) + ": config.base = " + ShownValue(Lookup(given_, key, "")) +
                             " violates: a base is named in a config file's [config] section, "
                             "not by --set");
      continue;
    }
    const std::string section = key.substr(0, key.find('.'));
    bool known_section = false;
    for (const auto& s : sections_) known_section = known_section || section == s;
    if (key.find('.') == std::string::npos || !known_section) {
      violations_.AddMessage(Where(key) + ": unknown key " + key + "; valid sections are: " +
                             JoinNames(sections_));
    } else {
      // The valid keys of the narrowest group that has any (search.ntsmc.global: its 8 keys,
      // not every controller's of [search]).
      std::string group = key.substr(0, key.rfind('.'));
      while (group.find('.') != std::string::npos && table_.KeysOfSection(group).empty()) {
        group = group.substr(0, group.rfind('.'));
      }
      violations_.AddMessage(Where(key) + ": unknown key " + key + UnknownKeyHint(key) +
                             "; valid keys in [" + group +
                             "] are: " + JoinNames(table_.KeysOfSection(group)));
    }
  }
  for (const auto& decl : table_.keys()) {
    // An inherited key that is not given has the value of the key it follows, checked there.
    if (decl.choices.empty() || (decl.inherited && given_.count(decl.key) == 0)) continue;
    const std::string text = Text(decl.key);
    bool valid = false;
    for (const auto& c : decl.choices) valid = valid || c == text;
    if (!valid) {
      violations_.AddMessage(Where(decl.key) + ": " + decl.key + " = " + ShownValue(text) +
                             " violates: valid choices are: " + JoinNames(decl.choices));
    }
  }
}

const PlantEntry& KeyReader::ReadPlant() {
  const std::string file = Lookup(given_, "plant.file", "");
  const std::string plant_name = Lookup(given_, "plant.name", "");
  const std::string code = Lookup(given_, "plant.code", "interpreted");
  if (code != "interpreted" && code != "native") {
    throw ConfigError(Where("plant.code") + ": plant.code = " + code +
                      " violates: valid choices are: interpreted, native");
  }
  if (file.empty() && given_.count("plant.code") != 0) {
    throw ConfigError(Where("plant.code") + ": plant.code = " + code +
                      " violates: it applies to plant files only (plant.file = PATH); a "
                      "built-in plant is compiled C++");
  }
  if (!file.empty()) {
    std::filesystem::path p(file);
    if (p.is_relative() && !from_cli_.count("plant.file") && source_ != "--set") {
      p = std::filesystem::path(source_).parent_path() / p;
    }
    // A bare name that is no file here: a shipped plant file (data_files.h).
    if (std::error_code ec; !std::filesystem::is_regular_file(p, ec)) {
      const std::string shipped = ResolvePlantFilePath(file);
      if (shipped != file) p = shipped;
    }
    const PlantEntry* entry = nullptr;
    try {
      entry = &LoadPlantFile(p.lexically_normal().string(),
                             code == "native" ? PlantCode::kNative : PlantCode::kInterpreted);
    } catch (const ConfigError& e) {
      throw ConfigError(Where("plant.file") + ": plant.file = " + file + ": " + e.what());
    }
    if (!plant_name.empty() && plant_name != entry->name) {
      throw ConfigError(Where("plant.name") + ": plant.name = " + plant_name +
                        " violates: the plant file " + file + " declares plant.name = " +
                        entry->name + " (give one of plant.name and plant.file, or both equal)");
    }
    return *entry;
  }
  if (plant_name.empty()) {
    throw ConfigError(source_ + ": plant.name is missing; valid choices are: " +
                      JoinNames(PlantNames()) + " (or plant.file = PATH for a plant file)");
  }
  try {
    return FindPlant(plant_name, "plant.name");
  } catch (const ConfigError& e) {
    throw ConfigError(Where("plant.name") + ": " + e.what() + " (or plant.file = PATH)");
  }
}

void KeyReader::DeclarePlant(const PlantEntry& plant) {
  table_.Add({"plant.name", plant.name, false,
              plant.file.empty() ? PlantNames() : std::vector<std::string>{plant.name}})
      .Doc("", "a built-in plant (with plant.file: the file's name)");
  // The effective config records a plant file relative to the working directory when it lies
  // below it (results stay valid in another clone, run from its root), else absolutely.
  table_.Add({"plant.file", plant.file.empty() ? "" : PortablePath(plant.file), false})
      .Doc("", "a plant file: a path (relative to the config's folder) or an installed name");
  if (!plant.file.empty()) {
    given_.erase("plant.file");
    // How its expressions are evaluated (the results do not depend on it).
    table_.Add({"plant.code", "interpreted", false, {"interpreted", "native"}})
        .Doc("", "how a plant file's expressions are evaluated (the same results bit for bit)");
  }
}

std::vector<KeyDescription> KeyReader::Describe(
    const std::vector<std::string>& overrides,
    const std::function<void(const std::vector<std::string>&)>& load) const {
  std::vector<KeyDescription> keys;
  for (const auto& decl : table_.keys()) {
    if (decl.inherited) continue;
    KeyDescription d{decl.key, Text(decl.key), decl.unit, decl.doc, "", decl.choices};
    std::vector<std::string> probe = overrides;
    probe.push_back(decl.key + "=nan");
    std::string messages;
    try {
      load(probe);
    } catch (const ConfigError& e) {
      messages = e.what();
    }
    const std::string mark = decl.key + " = nan violates: ";
    std::istringstream lines(messages);
    for (std::string line; std::getline(lines, line);) {
      const std::size_t at = line.find(mark);
      if (at == std::string::npos) continue;
      const std::string rule = line.substr(at + mark.size());
      if (d.rule.find(rule) == std::string::npos) d.rule += (d.rule.empty() ? "" : "; ") + rule;
    }
    keys.push_back(std::move(d));
  }
  return keys;
}

}  // namespace smctune
