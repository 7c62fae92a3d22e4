#pragma once
// Plant files: a plant described in an INI file with muparser expressions, tuned and simulated
// without a compiler (`plant.file = PATH` in any config, `smctune check-plant PATH`). The format
// is documented in problems/README.md; the seed plants ship as problems/*.plant.ini.

#include <iosfwd>
#include <map>
#include <memory>
#include <string>

#include "problems/declarative_plant.h"

namespace smctune {

// An INI file as "section.key" -> value, with the line of each key (for messages). Read by the
// CLI's INI reader (Boost.Program_options). Throws ConfigError.
struct IniText {
  std::string path;
  std::map<std::string, std::string> values;
  std::map<std::string, int> lines;
};
IniText ReadIniText(const std::string& path);

// Parses and validates a plant file: every key, every expression (syntax with its position,
// unknown or misplaced symbols with the declared ones), dimensions and chain order, and f, B at
// each scenario's initial state (finite, B non-singular). Throws ConfigError naming file, line
// and key.
std::shared_ptr<const DeclarativeModel> ParsePlantFile(const IniText& ini);

// The plant-table entry of a plant file, loaded once per path (later calls return the same
// entry). Throws ConfigError.
const PlantEntry& LoadPlantFile(const std::string& path);

struct PlantCheckOptions {
  int samples = 200;          // random states (and inputs) inside the declared ranges
  unsigned seed = 1;
  double tolerance = 1e-6;    // on the relative mismatch of the chain form
};

// `smctune check-plant FILE`: compares the chain form with the truth model at random states,
// checks f and B, and the reference derivatives against central differences. Prints a table;
// returns 0 if every check passes, 1 otherwise.
int RunCheckPlant(const std::string& path, const PlantCheckOptions& options, std::ostream& out);

}  // namespace smctune
