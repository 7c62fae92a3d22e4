#pragma once
// Plant files: a plant described in an INI file with muparser expressions, tuned and simulated
// without a compiler (`plant.file = PATH` in any config, `smctune check-plant PATH`). The format
// is documented in docs/plant-files.md; the seed plants ship as problems/*.plant.ini.

#include <map>
#include <memory>
#include <string>

#include "smctune/core/ini_file.h"
#include "smctune/problems/declarative_plant.h"

namespace smctune {

// How a plant file's expressions are evaluated (the key plant.code of every config).
enum class PlantCode {
  kInterpreted,  // muparser's bytecode interpreter (the default: nothing to compile)
  kNative,       // generated C++, compiled once per file content and cached (NativeLibrary);
                 // results equal the interpreter's bit for bit. Falls back to kInterpreted
                 // with a warning on stderr where it cannot compile.
};

struct PlantFileOptions {
  PlantCode code = PlantCode::kInterpreted;
  NativeCodeOptions native;  // compiler and cache (defaults: NativeCodeOptions)
};

// Parses and validates a plant file: every key, every expression (syntax with its position,
// unknown or misplaced symbols with the declared ones), dimensions and chain order, and f, B at
// each scenario's initial state (finite, B non-singular). Throws ConfigError naming file, line
// and key.
// With PlantCode::kNative the model's programs are compiled after every check passed; where
// that fails the model stays interpreted and DeclarativeModel::native_note says why.
std::shared_ptr<const DeclarativeModel> ParsePlantFile(const IniText& ini,
                                                       const PlantFileOptions& options = {});

// The plant-table entry of a plant file, loaded once per path and code (later calls return the
// same entry). Throws ConfigError. A native request that falls back prints its note once.
const PlantEntry& LoadPlantFile(const std::string& path, PlantCode code = PlantCode::kInterpreted);

}  // namespace smctune
