// `smctune report DIR`: the comparison report of a tune run (DIR/gains.json).
//
// Writes DIR/report.md (summary, tables, figures inline), DIR/held_out.csv (every held-out case
// and gain set) and DIR/figures/NAME.{png,csv,gp}. The gain sets are re-simulated from the
// effective config stored in gains.json, so the report needs nothing else. Without gnuplot the
// report is still written, with its tables, and says which figures were skipped.

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <ostream>
#include <sstream>

#include "smctune/cli/command_line.h"
#include "smctune/cli/progress.h"
#include "smctune/config/gain_set_run.h"
#include "smctune/config/tune_config.h"
#include "smctune/core/config_error.h"
#include "smctune/core/ini_file.h"
#include "smctune/core/param_spec.h"
#include "smctune/report/json_io.h"
#include "smctune/report/markdown.h"

namespace smctune {

int ReportDirectory(const std::string& given, bool quiet, std::ostream& out, std::ostream& err,
                    const std::vector<std::string>& imports) {
  const auto start = std::chrono::steady_clock::now();
  // "results/x/" (a shell's completion) is the folder results/x: the report names it so.
  std::string dir = given;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  const std::string path = dir + "/gains.json";
  if (!std::filesystem::exists(path)) {
    throw ConfigError("smctune report: cannot read " + path + " (run `smctune tune` first)");
  }
  TuningResult result =
      ParseTuningResult(ReadInputFile(path, "gains.json", std::size_t{256} << 20), path);
  TuneConfig config = LoadStoredTuneConfig(result, path);
  RelabelMembers(config.problem, &result);
  // simulation.method = auto: the report integrates with the tuning's choice.
  if (config.problem.simulation.method == IntegrationMethod::kAuto) {
    config.problem.simulation.method = result.simulation_method;
  }
  // --gains FILE[:SET]: reference sets from other tunings, read and checked before any run.
  std::vector<std::pair<GainSetResult, std::string>> chosen;
  for (const auto& spec : imports) {
    const auto [file, set_name] = SplitGainSetSpec(spec);
    const TuningResult from =
        ParseTuningResult(ReadInputFile(file, "--gains", std::size_t{256} << 20), file);
    chosen.emplace_back(FindGainSet(from, set_name, file), file);
    for (const auto& g : result.gain_sets) {
      if (g.name == "imported_" + chosen.back().first.name) {
        throw ConfigError("--gains = " + spec + " violates: " + dir + " already has a set named " +
                          g.name);
      }
    }
  }
  for (const auto& [set, file] : chosen) {
    result.gain_sets.push_back(ImportedGainSet(config.problem, config.options, result, set, file));
  }
  Progress progress(err, result.plant, quiet);
  const ReportProgress on_step = [&](const std::string& step, int done, int total) {
    progress.OnReportStep(step, done, total);
  };
  ReportData data = BuildReport(config.problem, config.options, result, on_step);
  // DIR/seed_study.json: shown only if it studied this tuning's config.
  const std::string study_path = dir + "/seed_study.json";
  if (std::filesystem::exists(study_path)) {
    const StoredSeedStudy stored = ParseSeedStudy(
        ReadInputFile(study_path, "seed_study.json", std::size_t{16} << 20), study_path);
    // Both with their defaults: a study (or tuning) written before a key existed lacks it. A
    // study whose config is not valid here any more is not shown; the report is still written.
    const std::string inapplicable = SeedStudyInapplicable(config.effective);
    std::string mismatch;
    try {
      mismatch = SeedStudyMismatch(CompletedEffectiveConfig(stored.effective_config, study_path),
                                   config.effective);
    } catch (const ConfigError& e) {
      mismatch = e.what();
    }
    // Each studied set's gains (where the file records them) must be the tuning's set's gains,
    // in any order (a file re-written by another tool may sort its keys).
    const auto sorted = [](std::vector<std::string> names) {
      std::sort(names.begin(), names.end());
      return names;
    };
    for (const auto& set : stored.study.sets) {
      for (const auto& g : result.gain_sets) {
        if (mismatch.empty() && g.name == set.name && !set.gain_names.empty() &&
            sorted(set.gain_names) != sorted(g.gain_names)) {
          mismatch = set.name + " has the gains " + JoinNames(set.gain_names) +
                     " in the study, " + JoinNames(g.gain_names) + " in the tuning";
        }
      }
    }
    if (!inapplicable.empty()) {
      data.seed_study_note = study_path + " is not shown: " + inapplicable;
    } else if (mismatch.empty()) {
      data.has_seed_study = true;
      data.seed_study = stored.study;
    } else {
      data.seed_study_note = study_path + " is not shown: it studied another config (" + mismatch +
                             "); run `smctune seed-study " + result.config_source + "` again";
    }
  }
  const RenderedFigures rendered = WriteReport(data, dir, on_step);
  progress.OnStageEnd();
  const auto& skipped = rendered.skipped;
  if (!skipped.empty()) {
    err << "smctune report: " << skipped.size() << " figures skipped: "
        << (rendered.gnuplot.empty() ? "gnuplot not found (apt-get install gnuplot-nox)"
                                     : "gnuplot failed")
        << "\n";
  }
  if (!quiet) {
    out << "wrote " << dir << "/report.md, " << dir << "/held_out.csv and " << data.figures.size()
        << " figures in " << dir << "/figures (" << data.figures.size() - skipped.size()
        << " rendered) in "
        << FormatSignificant(
               std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 3)
        << " s\n";
  }
  return data.all_nominal_ok() ? kExitOk : kExitFailure;
}

int ReportCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  po::options_description options(
      "smctune report DIR [--gains FILE[:SET]]... [--quiet]\n\n"
      "Writes DIR/report.md, DIR/report.html, DIR/held_out.csv and DIR/figures/ from\n"
      "DIR/gains.json of `smctune tune`: every gain set re-simulated on the nominal scenarios\n"
      "(figures, RMSE per state, effort) and on a held-out scenario set, plus convergence and\n"
      "sensitivity. --gains adds a set of another gains.json (default: its winner) as a\n"
      "reference, imported_<SET>, evaluated on DIR's tuning set.\n"
      "Figures need gnuplot (without it the tables are still written).\n\noptions");
  options.add_options()("help,h", "show this help")("dir", po::value<std::string>(),
                                                     "folder with gains.json")(
      "gains", po::value<std::vector<std::string>>()->composing(),
      "FILE[:SET]: another tuning's gain set as a reference")(
      "quiet,q", "print nothing on success");
  po::positional_options_description positional;
  positional.add("dir", 1);
  const CommandLine cl = ParseCommand("report", args, options, positional);
  if (ShowHelp(cl, options, out)) return kExitOk;
  const std::string dir = Positional(cl, "dir", "report", "DIR", options);
  // A folder that does not exist is not created: ReportDirectory says gains.json is missing.
  std::optional<FolderLock> lock;
  if (std::filesystem::is_directory(dir)) lock.emplace(LockOutputFolder(dir, "DIR"));
  return ReportDirectory(
      dir, cl.vm.count("quiet") > 0, out, err,
      cl.vm.count("gains") ? cl.vm["gains"].as<std::vector<std::string>>() : std::vector<std::string>{});
}

}  // namespace smctune
