#pragma once
// Options of one closed-loop simulation (config section [simulation]).

#include <string>
#include <string_view>
#include <vector>

#include "smctune/core/enum_names.h"
#include "smctune/core/config_entry.h"
#include "smctune/core/violations.h"

namespace smctune {

enum class IntegrationMethod {
  kBdf,    // CVODE BDF + Newton with a dense direct solver: stiff plants
  kAdams,  // CVODE Adams-Moulton + fixed-point iteration: non-stiff plants (docs/accuracy.md)
  kErk,    // ARKODE explicit Runge-Kutta (Dormand-Prince 5(4)): non-stiff, cheap restarts
  // ERK under a zero-order hold, Adams under continuous control, unless the plant is stiff:
  // that method and BDF run and ChooseMethod (simulate.h) picks one.
  // Simulate applies the rule to each run; Tune applies it once, on the first member of the
  // tuning set with the first controller's start gains, and integrates everything with it.
  kAuto,
};

struct SimulationOptions {
  // Config values "auto", "adams", "bdf", "erk"; a plant may recommend one (its file's
  // [simulation]).
  IntegrationMethod method = IntegrationMethod::kAuto;
  // Integrator relative tolerance, 0 < rel_tol <= kMaxTolerance (1e-3). Against 100x tighter
  // tolerances, 1e-6 changes
  // every RMSE and input peak of the seed cases by < 1e-5 (robot) and < 2e-3 (hydraulic axis
  // under its 1 kHz hold) relative (tests/sim/convergence_test.cc).
  double rel_tol = 1e-6;
  // Absolute tolerance of state i is abs_tol * state_scale_i (the plant's typical magnitude:
  // 1 rad, 1 m, 1 m/s, Ps for pressures; 1 for controller states); 0 < abs_tol <= 1e-3.
  double abs_tol = 1e-8;
  // BDF only: CVODE's nonlinear convergence coefficient (CVodeSetNonlinConvCoef), the bound on
  // the Newton iteration's error as a fraction of the local error test's; 0 < newton_coef <= 1.
  // CVODE's default 0.1 lets Newton stop early where the |x|^(alpha-1) terms of the laws make
  // the difference-quotient Jacobian poor (docs/accuracy.md). Measured on the hydraulic tracking
  // case
  // with continuous control and c = (1, 3, 2), alpha1 = 1.05, lambda = 4, K = 8, x RMSE
  // against Adams at 1e-10: at rel_tol 1e-6 the error is 4.2 % with 0.1, 7e-6 with 1e-3 and
  // < 1e-6 with 1e-4; at rel_tol 1e-5, 6 % with 1e-3 and 1.5e-5 with 1e-4 (the Newton error,
  // not the truncation error, dominates). 1e-4 costs 1.9x the right-hand sides of 0.1 there.
  double newton_coef = 1e-4;
  // Largest integrator step in s; 0 = no limit. Must be >= 0.
  double max_step_s = 0;
  // Total integrator steps allowed over the whole run (summed over restarts); beyond it the run
  // ends
  // with kTooMuchWork. CVODE's default (500 per output) is far too low for switching laws; the
  // seed cases need 2e3 (robot) to 1.5e5 (hydraulic, BDF at 1e-8) steps.
  long max_num_steps = 500000;
  // ERK only: once one call of the integrator (one output interval, or up to the next hold sample
  // or switching time) takes more than this many steps, the rest of the run is integrated with
  // BDF from where ERK stopped; 0 = never. ERK's step is bounded by stability where the loop is
  // stiff: on the hydraulic axis under the 1 kHz hold a chamber pressure that approaches a supply
  // or tank pressure (the valve's inverse turning singular) took ERK 500 000 steps, 1.5-3 s per
  // trial point, to fail with too_much_work just before the instant at which BDF reaches the
  // singular law in 0.2-0.5 s. A run none of whose calls takes more is unchanged to the bit (the
  // hydraulic runs that succeed take at most 31 steps in one sample; README, Integrator). The
  // count is per call, so under continuous control it depends on output_interval_s. Must be >= 0.
  long stiff_switch_steps = 1000;
  // Control sample period in s for a zero-order hold (the integrator restarts at every sample);
  // 0 = continuous control evaluated in the right-hand side. Must be >= 0.
  double control_period_s = 0;
  // Period of the stored uniform trajectory grid in s; RMSEs are computed on it. Must be > 0.
  double output_interval_s = 1e-3;
  // The run ends as kDiverged once |y_i| > divergence_bound * state_scale_i at an output.
  double divergence_bound = 1e4;
};

// The loosest rel_tol and abs_tol accepted (FindViolations gives the reason).
inline constexpr double kMaxTolerance = 1e-3;
// The rules of an integrator's relative and absolute tolerance (0 < tol <= kMaxTolerance, with
// the reasons), for simulation.* and for any other pair of tolerance keys (local.*).
void RequireTolerances(const std::string& rel_key, double rel_tol, const std::string& abs_key,
                       double abs_tol, Violations* v);

inline constexpr const char* kStiffSwitchKey = "simulation.stiff_switch_steps";

Violations FindViolations(const SimulationOptions& options, const std::string& section);

template <>
struct EnumTable<IntegrationMethod> {
  static constexpr EnumName<IntegrationMethod> kNames[] = {
      {IntegrationMethod::kAuto, "auto"}, {IntegrationMethod::kAdams, "adams"},
      {IntegrationMethod::kBdf, "bdf"}, {IntegrationMethod::kErk, "erk"}};
};

}  // namespace smctune
