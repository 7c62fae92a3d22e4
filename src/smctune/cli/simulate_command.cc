// `smctune simulate CONFIG`: one closed-loop run.

#include <cmath>
#include <ostream>

#include "smctune/cli/command_line.h"
#include "smctune/config/gain_set_run.h"
#include "smctune/config/run_config.h"
#include "smctune/core/config_error.h"
#include "smctune/core/ini_file.h"
#include "smctune/core/atomic_file.h"
#include "smctune/report/json_io.h"
#include "smctune/report/trajectory_csv.h"

namespace smctune {
namespace {

std::string Sig(double v, int digits = 4) { return FormatSignificant(v, digits); }

// Simulates the run, writes DIR/trajectory.csv and DIR/summary.json, prints a summary.
// `check`: the accuracy guard on the run (CheckRunAccuracy), printed and in summary.json.
int WriteRun(const RunConfig& run, const std::string& dir, bool quiet, bool check,
             std::ostream& out, std::ostream& err) {
  const SimulationResult result = SimulateRun(run);
  const Plant& plant = *run.plants.truth;
  const TrackingMetrics metrics = ComputeMetrics(result.trajectory, plant, run.window);
  AccuracyCheck accuracy;
  if (check) accuracy = CheckRunAccuracy(run, result);
  WriteFileAtomically(dir + "/trajectory.csv",
                      TrajectoryCsv(result.trajectory, plant, *run.controller));
  WriteFileAtomically(dir + "/summary.json",
                      SimulationSummaryJson(StoredInFolder(run.effective, dir), plant,
                                            *run.controller, run.gains, result, metrics,
                                            check ? &accuracy : nullptr));
  if (check && accuracy.flagged) {
    err << "smctune simulate: warning: the accuracy check does not confirm this run: "
        << accuracy.note << "\n";
  }
  if (!quiet) {
    out << plant.name() << " / " << run.controller->name() << " / " << run.scenario_name
        << ": " << result.message << "\n";
    out << "RMSE over " << run.window.start_s << "-" << run.window.end_s << " s:";
    for (std::size_t c = 0; c < metrics.error_rmse.size(); ++c) {
      const auto s = ErrorSignalOfColumn(plant, static_cast<int>(c));
      out << "  " << s.name << " = " << Sig(metrics.error_rmse[c]) << " " << s.unit;
    }
    out << "\n";
    for (int j = 0; j < plant.num_inputs(); ++j) {
      const auto& in = plant.shape().inputs[static_cast<std::size_t>(j)];
      const auto& e = metrics.effort[static_cast<std::size_t>(j)];
      out << in.name << ": max |u| = " << Sig(e.max_abs) << " " << in.unit
          << ", RMS = " << Sig(e.rms) << " " << in.unit << ", TV = " << Sig(e.total_variation_per_s)
          << " " << in.unit << "/s, saturated " << Sig(100 * e.saturated_fraction, 3)
          << " %, u_cmd in [" << Sig(e.command_min) << ", " << Sig(e.command_max) << "] " << in.unit
          << " (at every integrator step or hold sample), beyond the range by "
          << Sig(e.command_excess) << " " << in.unit << "\n";
    }
    const auto& st = result.stats;
    out << "CVODE: " << st.steps << " steps, " << st.total_rhs_evals() << " RHS evaluations, "
        << st.restarts << " restarts, " << Sig(1e3 * st.wall_time_s, 3) << " ms";
    if (std::isfinite(st.bdf_from_s)) out << ", BDF from t = " << Sig(st.bdf_from_s) << " s";
    out << "\n";
    if (check) {
      out << "accuracy check: largest relative difference " << Sig(accuracy.max_relative_difference)
          << " (" << accuracy.where << ", against " << accuracy.reference << "; bound "
          << Sig(accuracy.bound) << "): " << (accuracy.flagged ? "NOT confirmed" : "confirmed")
          << "\n";
    }
    out << "wrote " << dir << "/trajectory.csv, " << dir << "/summary.json\n";
  }
  if (!result.ok()) {
    err << "smctune simulate: the simulation did not finish: " << result.message << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

int SimulateCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  po::options_description options(
      "smctune simulate CONFIG [--gains FILE[:SET]] [--set KEY=VALUE]... [--out DIR]\n"
      "smctune simulate --gains FILE[:SET] [--scenario NAME] [--set KEY=VALUE]... [--out DIR]\n\n"
      "Runs one closed loop and writes DIR/trajectory.csv and DIR/summary.json.\n"
      "CONFIG is an INI file (see configs/); --set overrides any of its keys.\n"
      "--gains takes the controller and gains of a gain set of a tune's gains.json (SET: its\n"
      "name, default the winner); without CONFIG the whole run is the report's nominal case\n"
      "of --scenario (default the first tuned scenario), which it reproduces exactly.\n\noptions");
  options.add_options()("help,h", "show this help")(
      "config", po::value<std::string>(), "INI config file")(
      "gains", po::value<std::string>(), "FILE[:SET]: a gain set of a tune's gains.json")(
      "scenario", po::value<std::string>(), "with --gains and no CONFIG: the tuned scenario")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override a key, e.g. --set simulation.rel_tol=1e-8 (repeatable)")(
      "out", po::value<std::string>(), "output folder (default out/simulate/<config name>)")(
      "quiet,q", "print nothing but errors")(
      "check", "the accuracy guard: simulate again at 100x tighter tolerances (and with Adams "
               "unless the run uses it) and compare every RMSE and effort measure (bound 1e-3); "
               "always done for BDF under a hold");
  po::positional_options_description positional;
  positional.add("config", 1);
  const CommandLine cl = ParseCommand("simulate", args, options, positional);
  if (ShowHelp(cl, options, out)) return kExitOk;
  const bool gains = cl.vm.count("gains") > 0;
  const std::string config =
      gains && cl.vm.count("config") == 0 ? std::string()
                                          : Positional(cl, "config", "simulate", "CONFIG", options);
  if (cl.vm.count("scenario") && !config.empty()) {
    throw ConfigError("--scenario violates: it selects the tuned scenario of --gains without "
                      "CONFIG; with CONFIG use --set scenario.name=...");
  }
  std::vector<std::string> keys;
  std::string stem, gains_plant, gains_file;
  if (gains) {
    const auto [file, set_name] = SplitGainSetSpec(cl.vm["gains"].as<std::string>());
    const TuningResult result = ParseTuningResult(
        ReadInputFile(file, "--gains", std::size_t{256} << 20), file);
    const GainSetResult& set = FindGainSet(result, set_name, file);
    gains_plant = result.plant;
    gains_file = file;
    if (config.empty()) {
      keys = NominalRunKeys(
          result, cl.vm.count("scenario") ? cl.vm["scenario"].as<std::string>() : "", file);
    }
    for (auto& k : GainSetKeys(set)) keys.push_back(std::move(k));
    stem = set.name;
  }
  const auto sets = cl.Sets();
  keys.insert(keys.end(), sets.begin(), sets.end());
  std::string dir;
  if (cl.vm.count("out")) {
    dir = cl.vm["out"].as<std::string>();
  } else {
    if (!config.empty()) {
      stem = config.substr(config.find_last_of('/') + 1);
      stem = stem.substr(0, stem.rfind(".ini"));
    }
    dir = "out/simulate/" + stem;
  }
  CheckOutputFolder(dir, "--out");
  RunConfig run = LoadRunConfig(config, keys);
  if (gains && run.plant->name != gains_plant) {
    throw ConfigError("--gains " + gains_file + " violates: its gains were tuned for plant " +
                      gains_plant + ", and " + config + " simulates plant " + run.plant->name);
  }
  const FolderLock lock = LockOutputFolder(dir, "--out");
  // BDF under a hold restarts at every sample, where its first steps are of order one: its
  // error there is not bounded by the tolerances (up to 0.66 % on the hydraulic axis at the
  // defaults), so such a run is always checked.
  const bool bdf_under_hold =
      run.simulation.method == IntegrationMethod::kBdf && run.simulation.control_period_s > 0;
  return WriteRun(run, dir, cl.Has("quiet"), cl.Has("check") || bdf_under_hold, out, err);
}

}  // namespace smctune
