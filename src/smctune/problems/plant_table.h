#pragma once
// The one explicit, sorted table of compiled plants (the extension point: one .h/.cc pair per
// plant plus one entry in plant_table.cc). Plant files are loaded by src/smctune/problems/plant_file.h.

#include <string>
#include <string_view>
#include <vector>

#include "smctune/model/plant_entry.h"

namespace smctune {

const std::vector<PlantEntry>& PlantTable();
std::vector<std::string> PlantNames();
// Throws ConfigError naming `key` and listing the valid names.
const PlantEntry& FindPlant(std::string_view name, const std::string& key);

}  // namespace smctune
