// `smctune list`: plants (scenarios, parameters, presets) and controllers (gains).

#include <ostream>

#include "smctune/cli/command_line.h"
#include "smctune/config/data_files.h"
#include "smctune/controllers/controller_table.h"
#include "smctune/core/config_error.h"
#include "smctune/core/ini_file.h"
#include "smctune/problems/plant_table.h"

namespace smctune {

int ListCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream&) {
  po::options_description options(
      "smctune list\n\nLists the built-in plants (scenarios, parameters, presets), the plant "
      "files found by name (./problems and the installed ones) and the controllers (gains)."
      "\n\noptions");
  options.add_options()("help,h", "show this help");
  const CommandLine cl = ParseCommand("list", args, options, {});
  if (ShowHelp(cl, options, out)) return kExitOk;
  out << "plants (plant.name):\n";
  for (const auto& p : PlantTable()) {
    out << "  " << p.name << ": " << p.summary << "\n    scenarios (scenario.name):";
    for (const auto& s : p.scenarios) out << " " << s.name;
    out << "\n    parameters [plant]:";
    for (const auto& s : p.params) out << " " << s.name << (s.unit == "1" ? "" : "[" + s.unit + "]");
    out << "\n    true-plant deviations [scenario]:";
    for (const auto& s : p.truth) out << " " << s.name << (s.unit == "1" ? "" : "[" + s.unit + "]");
    out << "\n    presets (controller.preset):";
    for (const auto& g : p.presets) out << " " << g.controller << ":" << g.name << " (" << g.source << ");";
    out << "\n";
  }
  out << "plant files (plant.file = NAME or PATH; smctune check-plant PATH):\n";
  for (const auto& path : FindPlantFiles()) {
    std::string summary;
    try {
      const IniText ini = ReadIniText(path);
      const auto it = ini.values.find("plant.summary");
      if (it != ini.values.end()) summary = it->second;
    } catch (const ConfigError& e) {
      summary = std::string("(unreadable: ") + e.what() + ")";
    }
    const std::string file = path.substr(path.find_last_of('/') + 1);
    out << "  " << file.substr(0, file.size() - std::string(".plant.ini").size()) << ": " << summary
        << "\n    " << path << "\n";
  }
  out << "controllers (controller.name):\n";
  for (const auto& c : ControllerTable()) {
    out << "  " << c.name << ": " << c.summary << "\n";
    for (int order : {2, 3}) {
      const auto law = c.make(order, ControllerOptions{}, "y");
      out << "    gains for chain order " << order << ":";
      for (const auto& g : law->gain_specs()) {
        out << " " << g.name << (g.unit == "1" ? "" : "[" + g.unit + "]");
      }
      out << "\n";
    }
  }
  return kExitOk;
}

}  // namespace smctune
