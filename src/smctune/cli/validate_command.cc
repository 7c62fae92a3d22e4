// `smctune validate`: published gains against the paper (or a plant file's [published]).

#include <algorithm>
#include <ostream>

#include "smctune/cli/command_line.h"
#include "smctune/cli/progress.h"
#include "smctune/config/gain_set_run.h"
#include "smctune/config/validation_runs.h"
#include "smctune/core/ini_file.h"
#include "smctune/report/json_io.h"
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
      "smctune validate [--plant NAME | --plant-file PATH | --gains FILE[:SET]] [--out DIR]\n\n"
      "Runs the published gains of both controllers on the paper's scenarios and prints\n"
      "paper vs reproduced RMSE; writes DIR/validate.csv and DIR/validate.md. With a plant\n"
      "file: its presets on its scenarios, against its [published] RMSEs. With --gains: that\n"
      "gain set of a gains.json (default: the winner) on its plant's paper cases of its\n"
      "controller, against what the paper claims for its published gains.\n\noptions");
  options.add_options()("help,h", "show this help")(
      "plant", po::value<std::string>(), ("one plant: " + JoinNames(PlantNames())).c_str())(
      "plant-file", po::value<std::string>(), "a plant file (format: docs/plant-files.md)")(
      "gains", po::value<std::string>(), "FILE[:SET]: a tuned gain set instead of the presets")(
      "out", po::value<std::string>()->default_value("results/validate"), "output folder");
  const CommandLine cl = ParseCommand("validate", args, options, {});
  if (ShowHelp(cl, options, out)) return kExitOk;
  Progress progress(err, "", false);
  const auto on_runs = [&](const std::string& stage) -> ValidationProgress {
    return [&progress, stage](int done, int total) { progress.OnStep(stage, "runs", done, total); };
  };
  const ValidationProgress on_run = on_runs("validate (runs, each also at 100x tighter tolerances)");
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
    return Write(ValidatePlantFile(path, on_runs("validate (runs)")), cl.vm["out"].as<std::string>(), out, err);
  }
  if (cl.vm.count("gains")) {
    const auto [file, set_name] = SplitGainSetSpec(cl.vm["gains"].as<std::string>());
    const TuningResult result =
        ParseTuningResult(ReadInputFile(file, "--gains", std::size_t{256} << 20), file);
    const GainSetResult& set = FindGainSet(result, set_name, file);
    const auto names = PlantNames();
    if (std::find(names.begin(), names.end(), result.plant) == names.end()) {
      throw ConfigError("--gains = " + file + " violates: its plant " + result.plant +
                        " has no paper cases (compiled plants: " + JoinNames(names) + ")");
    }
    if (cl.vm.count("plant") && cl.vm["plant"].as<std::string>() != result.plant) {
      throw ConfigError("--plant = " + cl.vm["plant"].as<std::string>() + " violates: --gains " +
                        file + " is of plant " + result.plant);
    }
    const FolderLock lock = LockOutputFolder(cl.vm["out"].as<std::string>(), "--out");
    return Write(ValidatePaperCases({result.plant}, &set, set.name + " of " + file, on_run),
                 cl.vm["out"].as<std::string>(), out, err);
  }
  std::vector<std::string> plants = PlantNames();
  if (cl.vm.count("plant")) {
    const std::string name = cl.vm["plant"].as<std::string>();
    FindPlant(name, "--plant");
    plants = {name};
  }
  const FolderLock lock = LockOutputFolder(cl.vm["out"].as<std::string>(), "--out");
  return Write(ValidatePaperCases(plants, nullptr, "", on_run), cl.vm["out"].as<std::string>(), out,
               err);
}

}  // namespace smctune
