#include "src/cli/commands.h"

#include <cmath>
#include <ostream>

#include "src/cli/cli.h"
#include "src/cli/plant_file.h"
#include "src/core/atomic_file.h"
#include "src/report/trajectory_csv.h"
#include "src/report/validate.h"
#include "src/sim/simulate.h"

namespace smctune {
namespace {

std::string Sig(double v, int digits = 4) { return FormatSignificant(v, digits); }

}  // namespace

SimulationResult SimulateRun(const RunConfig& run) {
  return Simulate(*run.plants.truth, *run.plants.nominal, *run.controller, run.gains, run.scenario,
                  run.simulation);
}

int RunSimulateCommand(const RunConfig& run, const std::string& dir, bool quiet,
                       std::ostream& out, std::ostream& err) {
  const SimulationResult result = SimulateRun(run);
  const Plant& plant = *run.plants.truth;
  const TrackingMetrics metrics = ComputeMetrics(result.trajectory, plant, run.window);
  WriteFileAtomically(dir + "/trajectory.csv",
                      TrajectoryCsv(result.trajectory, plant, *run.controller));
  WriteFileAtomically(dir + "/summary.json",
                      SimulationSummaryJson(run.effective, plant, *run.controller, run.gains,
                                            result, metrics));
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
          << " " << in.unit << "/s, saturated " << Sig(100 * e.saturated_fraction, 3) << " %\n";
    }
    const auto& st = result.stats;
    out << "CVODE: " << st.steps << " steps, " << st.total_rhs_evals() << " RHS evaluations, "
        << st.restarts << " restarts, " << Sig(1e3 * st.wall_time_s, 3) << " ms\n";
    out << "wrote " << dir << "/trajectory.csv, " << dir << "/summary.json\n";
  }
  if (!result.ok()) {
    err << "smctune simulate: the simulation did not finish: " << result.message << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

int RunValidateCommand(const std::vector<std::string>& plants, const std::string& dir,
                       std::ostream& out, std::ostream& err) {
  // Build every run first: a bad case is a bug, found before anything is written.
  std::vector<ValidationRow> rows;
  std::vector<SweepRow> sweeps;
  bool all_ok = true;
  for (const auto& plant_name : plants) {
    for (const auto& c : PaperValidationCases(plant_name)) {
      const RunConfig run = LoadNamedRun(c.plant, c.controller, c.scenario,
                                         {"scenario.horizon_s=" + FormatNumber(c.horizon_s)});
      const SimulationResult result = SimulateRun(run);
      if (!result.ok()) {
        err << "smctune validate: " << c.plant << "/" << c.controller << "/" << c.scenario << ": "
            << result.message << "\n";
        all_ok = false;
      }
      for (const auto& window : c.windows) {
        const TrackingMetrics m = ComputeMetrics(result.trajectory, *run.plants.truth, window);
        for (const auto& [signal, paper] : c.paper) {
          const int column = ErrorColumn(*run.plants.truth, signal);
          ValidationRow row{c.plant, c.controller, c.scenario, window, signal,
                            ErrorSignalOfColumn(*run.plants.truth, column).unit, paper,
                            m.error_rmse[static_cast<std::size_t>(column)], ""};
          row.note = ExplainDifference(row);
          rows.push_back(row);
        }
      }
    }
    for (const auto& s : AssumptionSweeps(plant_name)) {
      const RunConfig run = LoadNamedRun(s.plant, s.controller, s.scenario, s.overrides);
      const SimulationResult result = SimulateRun(run);
      const TrackingMetrics m = ComputeMetrics(result.trajectory, *run.plants.truth, s.window);
      sweeps.push_back({s, m.error_rmse[static_cast<std::size_t>(ErrorColumn(*run.plants.truth, s.signal))],
                        std::string(ToString(result.status))});
    }
  }
  const std::string markdown = ValidateMarkdown(rows, sweeps);
  WriteFileAtomically(dir + "/validate.csv", ValidateCsv(rows));
  WriteFileAtomically(dir + "/validate.md", markdown);
  out << markdown << "\nwrote " << dir << "/validate.csv, " << dir << "/validate.md\n";
  return all_ok ? kExitOk : kExitFailure;
}

int RunValidatePlantFileCommand(const std::string& path, const std::string& dir,
                                 std::ostream& out, std::ostream& err) {
  const PlantEntry& plant = LoadPlantFile(path);
  // Build every run first (nothing is written if one is invalid).
  std::vector<RunConfig> runs;
  for (const auto& preset : plant.presets) {
    for (const auto& scenario : plant.scenarios) {
      runs.push_back(LoadRunConfig("", {"plant.file=" + path, "controller.name=" + preset.controller,
                                        "scenario.name=" + scenario.name}));
    }
  }
  std::vector<ValidationRow> rows;
  bool all_ok = true;
  std::string md = "# " + plant.name + ": preset gains, published vs reproduced RMSE\n\n"
                   "Generated by `smctune validate --plant-file " + path + "`: every [preset] on "
                   "every scenario with the file's recommended simulation settings, RMSE over the "
                   "whole horizon ([published] values where the file gives them).\n\n"
                   "| controller | scenario | signal | published | reproduced | ratio |\n"
                   "|---|---|---|---|---|---|\n";
  for (const auto& run : runs) {
    const SimulationResult result = SimulateRun(run);
    if (!result.ok()) {
      err << "smctune validate: " << run.controller_name << "/" << run.scenario_name << ": "
          << result.message << "\n";
      all_ok = false;
    }
    const TrackingMetrics m = ComputeMetrics(result.trajectory, *run.plants.truth, run.window);
    for (std::size_t c = 0; c < m.error_rmse.size(); ++c) {
      const SignalInfo s = ErrorSignalOfColumn(*run.plants.truth, static_cast<int>(c));
      double paper = std::nan("");
      for (const auto& p : plant.published) {
        if (p.controller == run.controller_name && p.scenario == run.scenario_name && p.signal == s.name) {
          paper = p.value;
        }
      }
      rows.push_back({plant.name, run.controller_name, run.scenario_name, run.window, s.name, s.unit,
                      paper, m.error_rmse[c], ""});
      md += "| " + run.controller_name + " | " + run.scenario_name + " | " + s.name + " (" + s.unit +
            ") | " + (std::isnan(paper) ? "—" : Sig(paper)) + " | " + Sig(m.error_rmse[c]) + " | " +
            (std::isnan(paper) ? "—" : FormatFixed(m.error_rmse[c] / paper, 2)) + " |\n";
    }
  }
  WriteFileAtomically(dir + "/validate.csv", ValidateCsv(rows));
  WriteFileAtomically(dir + "/validate.md", md);
  out << md << "\nwrote " << dir << "/validate.csv, " << dir << "/validate.md\n";
  return all_ok ? kExitOk : kExitFailure;
}

int RunListCommand(std::ostream& out) {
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
