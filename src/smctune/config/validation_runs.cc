#include "smctune/config/validation_runs.h"

#include <cmath>

#include "smctune/config/gain_set_run.h"
#include "smctune/config/run_config.h"
#include "smctune/problems/plant_file.h"

namespace smctune {
namespace {

std::string Sig(double v, int digits = 4) { return FormatSignificant(v, digits); }

}  // namespace

namespace {

// A run and the same run at 100x tighter tolerances (docs/accuracy.md: a reported number is checked
// at a tighter tolerance).
struct CheckedRun {
  SimulationResult result;
  SimulationResult tight;
};

CheckedRun SimulateChecked(const RunConfig& run) {
  SimulationOptions tight = run.simulation;
  tight.rel_tol *= 0.01;
  tight.abs_tol *= 0.01;
  return {SimulateRun(run), Simulate(*run.plants.truth, *run.plants.nominal, *run.controller,
                                     run.gains, run.scenario, tight)};
}

// RMSE of one error signal over a window, at the run's tolerances and at the tight ones (only
// that column: metrics.h's Rmse, not every metric of both trajectories).
std::pair<double, double> RmsePair(const CheckedRun& c, const Plant& truth,
                                   const TimeWindow& window, const std::string& signal) {
  const int column = ErrorColumn(truth, signal);
  const auto rmse = [&](const Trajectory& t) { return Rmse(t.time, t.errors.col(column), window); };
  return {rmse(c.result.trajectory), rmse(c.tight.trajectory)};
}

double RelativeChange(double value, double reference) {
  return std::abs(value - reference) / std::abs(reference);
}

}  // namespace

ValidationReport ValidatePaperCases(const std::vector<std::string>& plants,
                                    const GainSetResult* gains, const std::string& label,
                                    const ValidationProgress& given) {
  const ValidationProgress progress = given ? given : [](int, int) {};
  // Load every run first: a bad case is a bug, found before anything is simulated or written.
  std::vector<ValidationCase> cases;
  std::vector<SweepCase> sweep_cases;
  std::vector<RunConfig> case_runs, sweep_runs;
  for (const auto& plant_name : plants) {
    for (const auto& c : PaperValidationCases(plant_name)) {
      if (gains != nullptr && gains->controller != c.controller) continue;
      std::vector<std::string> keys = {"scenario.horizon_s=" + FormatNumber(c.horizon_s)};
      if (gains != nullptr) {
        for (auto& k : GainSetKeys(*gains)) keys.push_back(std::move(k));
      }
      cases.push_back(c);
      case_runs.push_back(LoadNamedRun(c.plant, c.controller, c.scenario, keys));
    }
    for (const auto& s : gains != nullptr ? std::vector<SweepCase>{} : AssumptionSweeps(plant_name)) {
      sweep_cases.push_back(s);
      sweep_runs.push_back(LoadNamedRun(s.plant, s.controller, s.scenario, s.overrides));
    }
  }
  ValidationReport report;
  const int total = static_cast<int>(cases.size() + sweep_cases.size());
  progress(0, total);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const ValidationCase& c = cases[i];
    const RunConfig& run = case_runs[i];
    const CheckedRun checked = SimulateChecked(run);
    progress(static_cast<int>(i + 1), total);
    for (const SimulationResult* r : {&checked.result, &checked.tight}) {
      if (!r->ok()) {
        report.failures.push_back(c.plant + "/" + c.controller + "/" + c.scenario + ": " +
                                  r->message);
      }
    }
    for (const auto& window : c.windows) {
      for (const auto& [signal, paper] : c.paper) {
        const auto [rmse, tight] = RmsePair(checked, *run.plants.truth, window, signal);
        ValidationRow row{c.plant, c.controller, c.scenario, window, signal,
                          ErrorSignalOfColumn(*run.plants.truth, ErrorColumn(*run.plants.truth,
                                                                             signal)).unit,
                          paper, rmse, ""};
        row.tight_change = RelativeChange(rmse, tight);
        report.rows.push_back(row);
      }
    }
  }
  for (std::size_t i = 0; i < sweep_cases.size(); ++i) {
    const CheckedRun checked = SimulateChecked(sweep_runs[i]);
    progress(static_cast<int>(cases.size() + i + 1), total);
    SweepRow row{sweep_cases[i], {}, std::string(ToString(checked.result.status))};
    if (checked.result.ok() && !checked.tight.ok()) {
      row.status += " (" + std::string(ToString(checked.tight.status)) + " at 100x tighter)";
    }
    for (const auto& signal : sweep_cases[i].signals) {
      const auto [rmse, tight] =
          RmsePair(checked, *sweep_runs[i].plants.truth, sweep_cases[i].window, signal);
      row.rmse.push_back(rmse);
      row.tight_change = std::max(row.tight_change, RelativeChange(rmse, tight));
    }
    report.sweeps.push_back(row);
  }
  for (auto& row : report.rows) {
    row.note = gains != nullptr ? "gains of " + label : ExplainDifference(row, report.sweeps);
  }
  report.markdown = ValidateMarkdown(report.rows, report.sweeps, gains != nullptr ? label : "");
  return report;
}

ValidationReport ValidatePlantFile(const std::string& path, const ValidationProgress& given) {
  const ValidationProgress progress = given ? given : [](int, int) {};
  ValidationReport report;
  const PlantEntry& plant = LoadPlantFile(path);
  // Build every run first (nothing is written if one is invalid).
  std::vector<RunConfig> runs;
  for (const auto& preset : plant.presets) {
    for (const auto& scenario : plant.scenarios) {
      runs.push_back(LoadRunConfig("", {"plant.file=" + path, "controller.name=" + preset.controller,
                                        "scenario.name=" + scenario.name}));
    }
  }
  std::vector<ValidationRow>& rows = report.rows;
  std::string& md = report.markdown;
  md = "# " + plant.name + ": preset gains, published vs reproduced RMSE\n\n"
                   "Generated by `smctune validate --plant-file " + path + "`: every [preset] on "
                   "every scenario with the file's recommended simulation settings, RMSE over the "
                   "whole horizon ([published] values where the file gives them).\n\n"
                   "| controller | scenario | signal | published | reproduced | ratio |\n"
                   "|---|---|---|---|---|---|\n";
  progress(0, static_cast<int>(runs.size()));
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const RunConfig& run = runs[k];
    const SimulationResult result = SimulateRun(run);
    progress(static_cast<int>(k + 1), static_cast<int>(runs.size()));
    if (!result.ok()) {
      report.failures.push_back(run.controller_name + "/" + run.scenario_name + ": " +
                                result.message);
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
  return report;
}

}  // namespace smctune
