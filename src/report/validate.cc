#include "smctune/report/validate.h"

#include "smctune/core/violations.h"

namespace smctune {
namespace {

std::string Fixed(double v, int digits = 4) { return FormatFixed(v, digits); }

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
    // Table 6 [P] (tracking) and the text of §III-B (regulation: x_p only).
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

std::string ExplainDifference(const ValidationRow& row) {
  const double ratio = row.rmse_reproduced / row.rmse_paper;
  const bool close = ratio > 0.8 && ratio < 1.25;
  if (row.plant == "robot_2dof") {
    std::string note = "E17: Table 3 cannot be reached with the published gains";
    if (row.window.start_s == 0) {
      note += "; e(0) = [1.93, 1.49] rad dominates any window containing t = 0";
    }
    note += row.controller == "intsmc"
                ? "; after sigma -> 0 the slow sliding mode c2/(1+c1) = 0.091 1/s keeps "
                  "0.04-0.05 rad after 5 s"
                : "; with eps_sigma = 1 the NTSMC's boundary layer leaves about 0.06 rad after "
                  "5 s (smaller eps_sigma: see the sweep)";
    return note + "; the paper states no window";
  }
  std::string note;
  if (row.scenario == "regulation") {
    note = "§4.7 [A]: the paper states no horizon and the regulation RMSE depends strongly on it "
           "(10 s vs 40 s rows)";
  } else if (close) {
    note = "within 25 %: E1 corrected; Cs, leakages, initial pressures, tanh width and sample "
           "rate are not in the paper (E15), [LUT]/[A] values used";
  } else {
    note = "E15: Cs, leakages, initial pressures, tanh width and sample rate are not in the "
           "paper; [LUT]/[A] values used";
  }
  if (row.controller == "ntsmc") {
    note += "; §1.4 [A]: the paper does not say how [20] was extended to 3rd order, k0 = c3 = "
            "1.5 assumed and the NTSMC RMSE is sensitive to k0 (see the sweep)";
  }
  return note;
}

std::vector<SweepCase> AssumptionSweeps(const std::string& plant) {
  std::vector<SweepCase> sweeps;
  if (plant == "robot_2dof") {
    for (const char* controller : {"intsmc", "ntsmc"}) {
      for (const char* width : {"1", "0.1", "0.01"}) {
        for (const char* signal : {"e_q1", "e_q2"}) {
          sweeps.push_back({"robot_2dof", controller, "tracking",
                            std::string("eps_sigma = ") + width,
                            {std::string("controller.smoothing_width=") + width}, {5, 20}, signal});
        }
      }
    }
  }
  if (plant == "hydraulic_axis") {
    for (const char* k0 : {"0.3", "1", "1.5", "3"}) {
      sweeps.push_back({"hydraulic_axis", "ntsmc", "tracking", std::string("k0 = ") + k0 + " 1/s",
                        {std::string("controller.k0=") + k0}, {0, 10}, "e_x_p"});
    }
    for (const char* controller : {"intsmc", "ntsmc"}) {
      sweeps.push_back({"hydraulic_axis", controller, "tracking", "continuous control",
                        {"simulation.control_period_s=0"}, {0, 10}, "e_x_p"});
      sweeps.push_back({"hydraulic_axis", controller, "tracking", "delta = 0 kg",
                        {"scenario.delta=0"}, {0, 10}, "e_x_p"});
    }
    sweeps.push_back({"hydraulic_axis", "intsmc", "tracking", "non-singular surface (spec 1.2)",
                      {"controller.surface=nonsingular"}, {0, 10}, "e_x_p"});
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
                             const std::vector<SweepRow>& sweeps) {
  std::string out =
      "# Published gains: paper vs reproduced RMSE\n\n"
      "Generated by `smctune validate`. Gains: Tables 2 and 4 (presets `paper`); NTSMC with "
      "1/beta = c1, p/q = alpha1 and, for the hydraulic axis, k0 = c3 (spec §1.4). Settings: "
      "the plants' recommended simulation settings (robot continuous control, hydraulic 1 kHz "
      "zero-order hold), eps_sigma = 1, delta = 60 kg. RMSE on the 1 kHz grid, windows closed.\n\n"
      "| plant | controller | scenario | window | signal | paper | reproduced | ratio | why they "
      "differ |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    out += "| " + r.plant + " | " + r.controller + " | " + r.scenario + " | " +
           WindowText(r.window) + " | " + r.signal + " (" + r.unit + ") | " +
           Fixed(r.rmse_paper) + " | " + Fixed(r.rmse_reproduced) + " | " +
           Fixed(r.rmse_reproduced / r.rmse_paper, 2) + " | " + r.note + " |\n";
  }
  if (!sweeps.empty()) {
    out += "\n## Sensitivity of the reproduction to the assumptions\n\n"
           "| plant | controller | scenario | setting | window | signal | reproduced | status |\n"
           "|---|---|---|---|---|---|---|---|\n";
    for (const auto& s : sweeps) {
      out += "| " + s.sweep.plant + " | " + s.sweep.controller + " | " + s.sweep.scenario + " | " +
             s.sweep.setting + " | " + WindowText(s.sweep.window) + " | " + s.sweep.signal +
             " | " + Fixed(s.rmse) + " | " + s.status + " |\n";
    }
  }
  return out;
}

}  // namespace smctune
