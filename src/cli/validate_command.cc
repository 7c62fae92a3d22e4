// `smctune validate`: published gains against the paper (or a plant file's [published]).

#include <ostream>

#include "smctune/cli/command_line.h"
#include "smctune/config/validation_runs.h"
#include "smctune/core/atomic_file.h"
#include "smctune/core/config_error.h"
#include "smctune/problems/plant_file.h"
#include "smctune/problems/plant_table.h"

namespace smctune {
namespace {

// DIR/validate.csv and DIR/validate.md, the table on stdout, failed runs on stderr.
int Write(const ValidationReport& report, const std::string& dir, std::ostream& out,
          std::ostream& err) {
  for (const auto& f : report.failures) err << "smctune validate: " << f << "\n";
  WriteFileAtomically(dir + "/validate.csv", ValidateCsv(report.rows));
  WriteFileAtomically(dir + "/validate.md", report.markdown);
  out << report.markdown << "\nwrote " << dir << "/validate.csv, " << dir << "/validate.md\n";
  return report.ok() ? kExitOk : kExitFailure;
}

}  // namespace

int ValidateCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  po::options_description options(
      "smctune validate [--plant NAME | --plant-file PATH] [--out DIR]\n\n"
      "Runs the published gains of both controllers on the paper's scenarios and prints\n"
      "paper vs reproduced RMSE; writes DIR/validate.csv and DIR/validate.md. With a plant\n"
      "file: its presets on its scenarios, against its [published] RMSEs.\n\noptions");
  options.add_options()("help,h", "show this help")(
      "plant", po::value<std::string>(), ("one plant: " + JoinNames(PlantNames())).c_str())(
      "plant-file", po::value<std::string>(), "a plant file (see problems/README.md)")(
      "out", po::value<std::string>()->default_value("results/validate"), "output folder");
  const CommandLine cl = ParseCommand("validate", args, options, {});
  if (ShowHelp(cl, options, out)) return kExitOk;
  CheckOutputFolder(cl.vm["out"].as<std::string>(), "--out");
  if (cl.vm.count("plant-file")) {
    if (cl.vm.count("plant")) throw ConfigError("smctune validate: give --plant or --plant-file, not both");
    const std::string path = cl.vm["plant-file"].as<std::string>();
    try {
      LoadPlantFile(path);
    } catch (const ConfigError& e) {
      throw ConfigError("--plant-file = " + path + ": " + e.what());
    }
    const FolderLock lock = LockOutputFolder(cl.vm["out"].as<std::string>(), "--out");
    return Write(ValidatePlantFile(path), cl.vm["out"].as<std::string>(), out, err);
  }
  std::vector<std::string> plants = PlantNames();
  if (cl.vm.count("plant")) {
    const std::string name = cl.vm["plant"].as<std::string>();
    FindPlant(name, "--plant");
    plants = {name};
  }
  const FolderLock lock = LockOutputFolder(cl.vm["out"].as<std::string>(), "--out");
  return Write(ValidatePaperCases(plants), cl.vm["out"].as<std::string>(), out, err);
}

}  // namespace smctune
