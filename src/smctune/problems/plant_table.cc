#include "smctune/problems/plant_table.h"

#include <algorithm>
#include <cmath>

#include "smctune/problems/hydraulic_axis.h"
#include "smctune/problems/robot_2dof.h"
#include "smctune/core/config_error.h"

namespace smctune {
namespace {

constexpr double kPi = 3.14159265358979323846;
const double kInf = HUGE_VAL;

// ---- robot_2dof ------------------------------------------------------------------------------

std::unique_ptr<Plant> MakeRobot(const ParamValues& params, const ParamValues& truth) {
  return std::make_unique<Robot2Dof>(Robot2Dof::FromValues(params, truth));
}

// Eq. 18: q_d = c + a (1 - cos(phi - w t)) = (c + a) - a sin(w t + pi/2 - phi).
Sinusoid PaperJointReference(double c, double a, double w, double phi) {
  return Sinusoid{c + a, -a, w, kPi / 2 - phi};
}

Scenario MakeRobotScenario(const std::string& name, const ParamValues& values, const Plant&) {
  Scenario s;
  s.name = name;
  s.horizon_s = Get(values, "horizon_s");
  s.x0.resize(4);
  s.x0 << Get(values, "q1_0"), Get(values, "q2_0"), Get(values, "dq1_0"), Get(values, "dq2_0");
  s.reference = std::make_shared<SinusoidReference>(std::vector<Sinusoid>{
      PaperJointReference(-kPi / 2, 0.92, 0.5, 1.26), PaperJointReference(-kPi / 5, 0.92, 1.0, 1.26)});
  return s;
}

std::vector<ParamSpec> RobotScenarioSpecs() {
  return {
      {"horizon_s", 20, "s", "simulated time span", "[A] covers transient, disturbance, recovery",
       0, kInf, true},
      // Held-out evaluation [A]: initial states perturbed around the paper's.
      WithHeldOut({"q1_0", 1.0, "rad", "initial joint angle 1", "[P]"}, 0.8, 1.2),
      WithHeldOut({"q2_0", 1.5, "rad", "initial joint angle 2", "[P]"}, 1.3, 1.7),
      WithHeldOut({"dq1_0", 0.0, "rad/s", "initial joint rate 1", "[P]"}, -0.2, 0.2),
      WithHeldOut({"dq2_0", 0.0, "rad/s", "initial joint rate 2", "[P]"}, -0.2, 0.2),
  };
}

// ---- hydraulic_axis ---------------------------------------------------------------------------

std::unique_ptr<Plant> MakeHydraulic(const ParamValues& params, const ParamValues& truth) {
  return std::make_unique<HydraulicAxis>(HydraulicAxis::FromValues(params, truth));
}

Scenario MakeHydraulicScenario(const std::string& name, const ParamValues& values,
                               const Plant& truth) {
  const auto& axis = dynamic_cast<const HydraulicAxis&>(truth);
  const double stroke = axis.params().stroke;
  Violations v;
  v.RequireInRange("scenario.x0_position", Get(values, "x0_position"), 0.0, stroke);
  v.RequireInRange("scenario.reference_offset", Get(values, "reference_offset"), 0.0, stroke);
  v.ThrowIfAny();
  Scenario s;
  s.name = name;
  s.horizon_s = Get(values, "horizon_s");
  s.x0 = axis.InitialState(Get(values, "x0_position"), Get(values, "x0_velocity"),
                           Get(values, "x0_acceleration"), Get(values, "x0_pressure_offset"));
  // Both chambers between tank and supply pressure, or the orifice flows have no meaning.
  const double pa = axis.params().tank_pressure, ps = axis.params().supply_pressure;
  for (int chamber : {1, 2}) {
    const double p = s.x0[chamber + 1];
    if (!(p > pa && p < ps)) {
      v.Add("scenario.x0_pressure_offset", Get(values, "x0_pressure_offset"),
            "must keep p" + std::to_string(chamber) + "(0) = " + FormatNumber(p) +
                " Pa strictly between the tank pressure " + FormatNumber(pa) +
                " Pa and the supply pressure " + FormatNumber(ps) + " Pa");
    }
  }
  v.ThrowIfAny();
  s.reference = std::make_shared<SinusoidReference>(std::vector<Sinusoid>{
      Sinusoid{Get(values, "reference_offset"), Get(values, "reference_amplitude"),
               Get(values, "reference_omega"), 0.0}});
  return s;
}

// Held-out evaluation [A]: another initial position (0.3-0.5 m instead of 0.4 m) and, for a
// moving reference, amplitude and frequency within a factor of about 1.3-2 of the paper's.
std::vector<ParamSpec> HydraulicScenarioSpecs(double offset, double amplitude, double omega,
                                              const std::string& reference_source) {
  ParamSpec amplitude_spec{"reference_amplitude", amplitude, "m", "reference amplitude",
                           reference_source};
  ParamSpec omega_spec{"reference_omega", omega, "rad/s", "reference angular frequency",
                       reference_source, 0, kInf};
  if (amplitude > 0) {
    amplitude_spec = WithHeldOut(amplitude_spec, 0.1, 0.2);
    omega_spec = WithHeldOut(omega_spec, 1.0, 3.0);
  }
  return {
      {"horizon_s", 10, "s", "simulated time span", "[A] (the paper states none)", 0, kInf, true},
      WithHeldOut({"x0_position", 0.4, "m", "initial piston position x1(0)", "[P] X0"}, 0.3, 0.5),
      {"x0_velocity", 0.005, "m/s", "initial velocity x2(0)", "[P] X0"},
      {"x0_acceleration", 0.0, "m/s^2",
       "initial acceleration x3(0); pressures follow (docs/models.md)", "[P] X0"},
      {"x0_pressure_offset", 0.0, "Pa",
       "raises p2(0) by this and p1(0) by A2/A1 of it (same force balance, x3(0) unchanged)",
       "[A] (E15: the paper gives no initial pressures)"},
      {"reference_offset", offset, "m", "x_d = offset + amplitude sin(omega t)", reference_source},
      amplitude_spec,
      omega_spec,
  };
}

std::vector<PlantEntry> BuildTable() {
  std::vector<PlantEntry> table;
  {
    PlantEntry e;
    e.name = "robot_2dof";
    e.chain_order = 2;      // joint angles, 2nd order (docs/models.md, NTSMC)
    e.outputs = {{"q1", "rad"}, {"q2", "rad"}};
    e.inputs = {{"tau1", "N*m"}, {"tau2", "N*m"}};  // joint torques
    e.output_unit = "rad";
    e.summary = "2-DoF planar manipulator, per-joint 2nd-order SMC (paper Eqs. 16-18)";
    e.params = Robot2Dof::ParamSpecs();
    e.truth = Robot2Dof::TruthSpecs();
    e.scenarios = {{"tracking", "Eq. 18 joint trajectories from x0 = [1, 1.5, 0, 0]",
                    RobotScenarioSpecs()}};
    e.presets = {
        {"intsmc", "paper", "Table 2",
         {{"c1", 0.1}, {"c2", 0.1}, {"alpha1", 1.001}, {"lambda", 10}, {"K", 50}}},
        {"ntsmc", "paper", "Table 2 with 1/beta = c1, p/q = alpha1 (E10), same K",
         {{"beta", 10}, {"p_over_q", 1.001}, {"K", 50}}},
    };
    // Not stiff: Adams (docs/accuracy.md), control evaluated continuously.
    e.recommended = {{"simulation.method", "auto"}, {"simulation.control_period_s", "0"}};
    e.paper_figures = {{"tracking_outputs", "paper Fig. 2"},
                       {"tracking_errors", "paper Fig. 3"},
                       {"tracking_inputs", "paper Fig. 4"},
                       {"tracking_sliding", "paper Fig. 5"}};
    e.make_plant = &MakeRobot;
    e.make_scenario = &MakeRobotScenario;
    table.push_back(std::move(e));
  }
  {
    PlantEntry e;
    e.name = "hydraulic_axis";
    e.chain_order = 3;      // position, controlled in 3rd-order form (docs/models.md)
    e.outputs = {{"x_p", "m"}};
    e.inputs = {{"u", "V"}};  // valve command
    e.output_unit = "m";
    e.summary = "valve-controlled single-rod cylinder, 3rd-order SMC (paper Eqs. 19-30)";
    e.params = HydraulicAxis::ParamSpecs();
    e.truth = HydraulicAxis::TruthSpecs();
    e.scenarios = {
        {"tracking", "x_d = 0.3 + 0.15 sin 2t (E1 corrected) from X0",
         HydraulicScenarioSpecs(0.3, 0.15, 2.0, "[P*] Eq. 30, E1")},
        {"regulation", "x_d = 0 from X0 = [0.4, 0.005, 0]",
         HydraulicScenarioSpecs(0.0, 0.0, 0.0, "[P]")},
    };
    e.presets = {
        {"intsmc", "paper", "Table 4",
         {{"c1", 2.1}, {"c2", 4.7}, {"c3", 1.5}, {"alpha1", 1.001}, {"lambda", 3}, {"K", 10}}},
        {"ntsmc", "paper", "Table 4 with 1/beta = c1, p/q = alpha1, k0 = c3 [A]",
         {{"beta", 1.0 / 2.1}, {"p_over_q", 1.001}, {"k0", 1.5}, {"K", 10}}},
    };
    // 1 kHz zero-order hold as on the LUT dSPACE (docs/models.md, hydraulic axis). The axis is
    // moderately stiff
    // (eigenvalues to -830 1/s), but the hold restarts the integrator every 1 ms, which bounds
    // the step so that |h lambda| stays small: Adams is then faster than BDF at equal accuracy
    // (measured: tests/sim/convergence_test.cc, tests/bench). BDF remains selectable and every
    // plant x controller is cross-checked BDF vs Adams vs fixed-step RK4 (docs/accuracy.md).
    e.recommended = {{"simulation.method", "auto"}, {"simulation.control_period_s", "0.001"}};
    e.paper_figures = {{"regulation_states", "paper Figs. 7 and 9"},
                       {"regulation_inputs", "paper Fig. 8"},
                       {"tracking_outputs", "paper Fig. 10"},
                       {"tracking_errors", "paper Fig. 11"},
                       {"tracking_inputs", "paper Fig. 12 (control)"},
                       {"tracking_sliding", "paper Fig. 12 (sliding surface)"},
                       {"tracking_states", "paper Fig. 13 (pressures)"}};
    e.make_plant = &MakeHydraulic;
    e.make_scenario = &MakeHydraulicScenario;
    table.push_back(std::move(e));
  }
  // Sorted by name, as the table's contract says.
  std::sort(table.begin(), table.end(),
            [](const PlantEntry& a, const PlantEntry& b) { return a.name < b.name; });
  return table;
}

}  // namespace

const std::vector<PlantEntry>& PlantTable() {
  static const std::vector<PlantEntry> table = BuildTable();
  return table;
}

std::vector<std::string> PlantNames() {
  std::vector<std::string> names;
  for (const auto& e : PlantTable()) names.push_back(e.name);
  return names;
}

const PlantEntry& FindPlant(std::string_view name, const std::string& key) {
  for (const auto& e : PlantTable()) {
    if (e.name == name) return e;
  }
  throw ConfigError(key + " = " + std::string(name) +
                    " violates: valid choices are: " + JoinNames(PlantNames()));
}

}  // namespace smctune
