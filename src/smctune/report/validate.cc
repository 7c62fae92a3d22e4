#include "smctune/report/validate.h"

#include <algorithm>
#include <cmath>

#include "smctune/core/violations.h"
#include "smctune/problems/hydraulic_axis.h"

namespace smctune {
namespace {

std::string Fixed(double v, int digits = 4) { return FormatFixed(v, digits); }

// The relative change at 100x tighter tolerances, "-" where it was not checked.
std::string TightText(double change) {
  return std::isnan(change) ? "—" : FormatSignificant(change, 2);
}

std::string WindowText(const TimeWindow& w) {
  return FormatNumber(w.start_s) + "-" + FormatNumber(w.end_s) + " s";
}

}  // namespace

std::vector<ValidationCase> PaperValidationCases(const std::string& plant) {
  if (plant == "robot_2dof") {
    // Table 3 [P]; the paper gives no window (E17).
    const std::vector<TimeWindow> windows = {{0, 20}, {5, 20}, {10, 15}};
    return {{"robot_2dof", "intsmc", "tracking", 20, windows, {{"e_q1", 0.0004}, {"e_q2", 0.0019}}},
            {"robot_2dof", "ntsmc", "tracking", 20, windows, {{"e_q1", 0.0090}, {"e_q2", 0.0260}}}};
  }
  if (plant == "hydraulic_axis") {
    // Table 6 [P] (tracking) and the text of the paper's Section III-B (regulation: x_p only).
    return {
        {"hydraulic_axis", "intsmc", "tracking", 10, {{0, 10}},
         {{"e_x_p", 0.0236}, {"de_x_p", 0.0334}, {"dde_x_p", 0.0528}}},
        {"hydraulic_axis", "ntsmc", "tracking", 10, {{0, 10}},
         {{"e_x_p", 0.1312}, {"de_x_p", 0.1452}, {"dde_x_p", 0.1637}}},
        {"hydraulic_axis", "intsmc", "regulation", 40, {{0, 10}, {0, 40}}, {{"e_x_p", 0.08}}},
        {"hydraulic_axis", "ntsmc", "regulation", 40, {{0, 10}, {0, 40}}, {{"e_x_p", 0.11}}},
    };
  }
  return {};
}

namespace {

// Within 25 % of the paper: the band within which a row counts as a reproduction.
bool Close(double ratio) { return ratio > 0.8 && ratio < 1.25; }

// Distance of a reproduced RMSE from the paper's on a log scale (2x too large = 2x too small).
double LogDistance(double reproduced, double paper) { return std::abs(std::log(reproduced / paper)); }

// What the sweeps of the row's case measured (empty if none covers the row).
std::string SweepFinding(const ValidationRow& row, const std::vector<SweepRow>& sweeps) {
  int count = 0;
  double max_change = 0, best_distance = LogDistance(row.rmse_reproduced, row.rmse_paper);
  const double own_distance = best_distance;
  std::string best_setting;
  double best_value = row.rmse_reproduced;
  for (const auto& s : sweeps) {
    const SweepCase& c = s.sweep;
    if (c.plant != row.plant || c.controller != row.controller || c.scenario != row.scenario ||
        c.window.start_s != row.window.start_s || c.window.end_s != row.window.end_s ||
        s.status != "ok") {
      continue;
    }
    for (std::size_t i = 0; i < c.signals.size() && i < s.rmse.size(); ++i) {
      if (c.signals[i] != row.signal || !std::isfinite(s.rmse[i])) continue;
      ++count;
      max_change = std::max(max_change, std::abs(s.rmse[i] / row.rmse_reproduced - 1));
      const double distance = LogDistance(s.rmse[i], row.rmse_paper);
      if (distance < best_distance) {
        best_distance = distance;
        best_setting = c.setting;
        best_value = s.rmse[i];
      }
    }
  }
  if (count == 0) return "";
  std::string text = "the " + std::to_string(count) + " assumption sweeps of this case move it by "
                     "at most " + FormatFixed(100 * max_change, 1) + " %";
  const double own_ratio = row.rmse_reproduced / row.rmse_paper;
  const double best_ratio = best_value / row.rmse_paper;
  if (best_setting.empty() || own_distance - best_distance < 1e-3) {
    text += ", none toward the paper";
  } else {
    text += "; closest to the paper: " + best_setting + " (ratio " + Fixed(best_ratio, 2) + ")";
  }
  if (!Close(own_ratio) && !Close(best_ratio)) text += "; the rest of the gap is unexplained";
  return text;
}

std::string Join(const std::string& a, const std::string& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  return a + "; " + b;
}

}  // namespace

std::string ExplainDifference(const ValidationRow& row, const std::vector<SweepRow>& sweeps) {
  const double ratio = row.rmse_reproduced / row.rmse_paper;
  const std::string finding = SweepFinding(row, sweeps);
  if (row.plant == "robot_2dof") {
    std::string note = "E17: Table 3 cannot be reached with the published gains";
    if (row.window.start_s == 0) {
      note += "; e(0) = [1.93, 1.49] rad dominates any window containing t = 0";
    }
    note += row.controller == "intsmc"
                ? "; after sigma -> 0 the slow sliding mode c2/(1+c1) = 0.091 1/s keeps "
                  "0.04-0.05 rad after 5 s"
                : "; with eps_sigma = 1 the NTSMC's boundary layer leaves about 0.06 rad after "
                  "5 s";
    return Join(note + "; the paper states no window", finding);
  }
  std::string note;
  if (row.scenario == "regulation") {
    note = "assumption [A] (docs/models.md): the paper states no horizon and the regulation RMSE "
           "depends strongly on it (10 s vs 40 s rows)";
  } else {
    note = std::string(Close(ratio) ? "within 25 %: E1 corrected; " : "") +
           "E15: Cs, leakages, initial pressures, tanh width and sample rate are not in the "
           "paper ([LUT]/[A] values used)";
  }
  if (row.controller == "ntsmc") {
    note += "; assumption [A] (docs/models.md): the paper does not say how [20] was extended to "
            "3rd order, k0 = c3 = "
            "1.5 assumed";
  }
  return Join(note, finding);
}

std::vector<SweepCase> AssumptionSweeps(const std::string& plant) {
  std::vector<SweepCase> sweeps;
  if (plant == "robot_2dof") {
    for (const char* controller : {"intsmc", "ntsmc"}) {
      for (const char* width : {"1", "0.1", "0.01"}) {
        sweeps.push_back({"robot_2dof", controller, "tracking", std::string("eps_sigma = ") + width,
                          {std::string("controller.smoothing_width=") + width}, {5, 20},
                          {"e_q1", "e_q2"}});
      }
    }
  }
  if (plant == "hydraulic_axis") {
    // Every value the paper leaves out (E15, E14, E16) or that the reproduction had to choose,
    // varied one at a time around the [LUT]/[A] value used. Cs and the leakages enter both the
    // plant and the controller's model (they are plant parameters, not truth deviations).
    const HydraulicAxis::Params d;
    const std::vector<std::pair<std::string, std::vector<std::string>>> settings = {
        {"Cs x 0.5", {"plant.flow_coefficient=" + FormatNumber(0.5 * d.flow_coefficient)}},
        {"Cs x 2", {"plant.flow_coefficient=" + FormatNumber(2 * d.flow_coefficient)}},
        {"Ki x 0.1", {"plant.internal_leakage=" + FormatNumber(0.1 * d.internal_leakage)}},
        {"Ki x 10", {"plant.internal_leakage=" + FormatNumber(10 * d.internal_leakage)}},
        {"KE1, KE2 x 10", {"plant.external_leakage1=" + FormatNumber(10 * d.external_leakage1),
                           "plant.external_leakage2=" + FormatNumber(10 * d.external_leakage2)}},
        {"no leakage", {"plant.internal_leakage=0", "plant.external_leakage1=0",
                        "plant.external_leakage2=0"}},
        {"p(0) - 1 MPa (pre-load)", {"scenario.x0_pressure_offset=-1e6"}},
        {"p(0) + 3 MPa (pre-load)", {"scenario.x0_pressure_offset=3e6"}},
        {"Pa = 0.3 MPa (E14)", {"plant.tank_pressure=3e5"}},
        {"orifice dpt = 1 kPa (E16)", {"plant.orifice_transition_pa=1e3"}},
        {"eps_sigma = 0.1", {"controller.smoothing_width=0.1"}},
        {"eps_sigma = 0.01", {"controller.smoothing_width=0.01"}},
        {"continuous control", {"simulation.control_period_s=0"}},
        {"2 kHz hold", {"simulation.control_period_s=0.0005"}},
        {"500 Hz hold", {"simulation.control_period_s=0.002"}},
        {"delta = 0 kg", {"scenario.delta=0"}},
    };
    const std::vector<std::string> signals = {"e_x_p", "de_x_p", "dde_x_p"};
    for (const char* controller : {"intsmc", "ntsmc"}) {
      for (const auto& [setting, overrides] : settings) {
        sweeps.push_back({"hydraulic_axis", controller, "tracking", setting, overrides, {0, 10},
                          signals});
      }
    }
    sweeps.push_back({"hydraulic_axis", "intsmc", "tracking",
                      "non-singular surface (docs/models.md)", {"controller.surface=nonsingular"},
                      {0, 10}, signals});
    for (const char* k0 : {"0.3", "0.5", "1", "3"}) {
      sweeps.push_back({"hydraulic_axis", "ntsmc", "tracking", std::string("k0 = ") + k0 + " 1/s",
                        {std::string("controller.k0=") + k0}, {0, 10}, signals});
    }
  }
  return sweeps;
}

std::string ValidateCsv(const std::vector<ValidationRow>& rows) {
  std::string out =
      "plant,controller,scenario,window_start_s,window_end_s,signal,rmse_paper,rmse_reproduced\n";
  for (const auto& r : rows) {
    out += r.plant + "," + r.controller + "," + r.scenario + "," + FormatNumber(r.window.start_s) +
           "," + FormatNumber(r.window.end_s) + "," + r.signal + "," + FormatNumber(r.rmse_paper) +
           "," + FormatNumber(r.rmse_reproduced) + "\n";
  }
  return out;
}

std::string ValidateMarkdown(const std::vector<ValidationRow>& rows,
                             const std::vector<SweepRow>& sweeps, const std::string& gains) {
  std::string out =
      gains.empty()
          ? std::string("# Published gains: paper vs reproduced RMSE\n\n")
          : "# " + gains + " on the paper's cases: the paper's RMSE (of its published gains) vs "
                           "this set's\n\nThe gains of every row are " + gains +
                ", not the paper's; the paper's column is what it claims for its own gains, "
                "so the ratio says how this set compares with that claim. The rest of this "
                "note describes the cases.\n\n";
  out +=
      "Generated by `smctune validate`. Gains: Tables 2 and 4 (presets `paper`); NTSMC with "
      "1/beta = c1, p/q = alpha1 and, for the hydraulic axis, k0 = c3 (docs/models.md). Settings: "
      "the plants' recommended simulation settings (robot continuous control, hydraulic 1 kHz "
      "zero-order hold), eps_sigma = 1, delta = 60 kg. RMSE on the 1 kHz grid, windows closed.\n\n";
  // Every reproduced number was re-simulated at 100x tighter tolerances: say how far it moved.
  double worst = 0;
  bool checked = false;
  for (const auto& r : rows) {
    if (!std::isnan(r.tight_change)) checked = true, worst = std::max(worst, r.tight_change);
  }
  for (const auto& s : sweeps) worst = std::max(worst, s.tight_change);
  if (checked) {
    out += "Every RMSE below was simulated again at 100x tighter tolerances (rel_tol and "
           "abs_tol x 0.01); the largest relative change of any of them is " +
           FormatSignificant(worst, 2) + " (column \"tight\").\n\n";
  }
  out += "| plant | controller | scenario | window | signal | paper | reproduced | ratio | tight | "
         "why they differ |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    out += "| " + r.plant + " | " + r.controller + " | " + r.scenario + " | " +
           WindowText(r.window) + " | " + r.signal + " (" + r.unit + ") | " +
           Fixed(r.rmse_paper) + " | " + Fixed(r.rmse_reproduced) + " | " +
           Fixed(r.rmse_reproduced / r.rmse_paper, 2) + " | " + TightText(r.tight_change) +
           " | " + r.note + " |\n";
  }
  if (!sweeps.empty()) {
    out += "\n## Sensitivity of the reproduction to the assumptions\n\n"
           "Each run changes one assumption of the reproduction above; in brackets the change "
           "against the row above with the same case, window and signal.\n\n"
           "| plant | controller | scenario | setting | window | reproduced RMSE | tight | status |\n"
           "|---|---|---|---|---|---|---|---|\n";
    for (const auto& s : sweeps) {
      std::string values;
      for (std::size_t i = 0; i < s.sweep.signals.size() && i < s.rmse.size(); ++i) {
        if (!values.empty()) values += ", ";
        values += s.sweep.signals[i] + " " + Fixed(s.rmse[i]);
        for (const auto& r : rows) {
          if (r.plant == s.sweep.plant && r.controller == s.sweep.controller &&
              r.scenario == s.sweep.scenario && r.signal == s.sweep.signals[i] &&
              r.window.start_s == s.sweep.window.start_s &&
              r.window.end_s == s.sweep.window.end_s) {
            const double change = 100 * (s.rmse[i] / r.rmse_reproduced - 1);
            values += std::string(" (") + (change >= 0 ? "+" : "") + Fixed(change, 1) + " %)";
          }
        }
      }
      out += "| " + s.sweep.plant + " | " + s.sweep.controller + " | " + s.sweep.scenario + " | " +
             s.sweep.setting + " | " + WindowText(s.sweep.window) + " | " + values + " | " +
             TightText(s.tight_change) + " | " + s.status + " |\n";
    }
  }
  return out;
}

}  // namespace smctune
