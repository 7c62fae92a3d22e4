#pragma once
// Plant files: a plant described in an INI file with muparser expressions, tuned and simulated
// without a compiler (`plant.file = PATH` in any config, `smctune check-plant PATH`). The format
// is documented in problems/README.md; the seed plants ship as problems/*.plant.ini.

#include <map>
#include <memory>
#include <string>

#include "smctune/core/ini_file.h"
#include "smctune/problems/declarative_plant.h"

namespace smctune {

// Parses and validates a plant file: every key, every expression (syntax with its position,
// unknown or misplaced symbols with the declared ones), dimensions and chain order, and f, B at
// each scenario's initial state (finite, B non-singular). Throws ConfigError naming file, line
// and key.
std::shared_ptr<const DeclarativeModel> ParsePlantFile(const IniText& ini);

// The plant-table entry of a plant file, loaded once per path (later calls return the same
// entry). Throws ConfigError.
const PlantEntry& LoadPlantFile(const std::string& path);

}  // namespace smctune
