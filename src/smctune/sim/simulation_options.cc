#include "smctune/sim/simulation_options.h"

#include <algorithm>

#include "smctune/core/config_error.h"
#include "smctune/core/param_spec.h"

namespace smctune {

void RequireTolerances(const std::string& rel_key, double rel_tol, const std::string& abs_key,
                       double abs_tol, Violations* v) {
  // Upper bounds: a looser tolerance no longer controls the error the results are reported to.
  // The accuracy guard flags a relative difference of 1e-3 from 100x tighter tolerances, and the
  // global error of an adaptive integrator is at least of the order of its local tolerance; the
  // absolute one is relative to each state's scale (its typical magnitude), so above 1e-3 a state
  // that stays small (a tracking error of 1e-3 of its range) goes uncontrolled (at 1e12 the robot's
  // RMSE read 18.19 rad instead of 0.211, status ok).
  if (!(rel_tol > 0 && rel_tol <= kMaxTolerance)) {
    v->Add(rel_key, rel_tol,
           "0 < " + rel_key + " <= 1e-3 (looser, the integration error is no longer below the "
           "1e-3 the results are checked to)");
  }
  if (!(abs_tol > 0 && abs_tol <= kMaxTolerance)) {
    v->Add(abs_key, abs_tol,
           "0 < " + abs_key + " <= 1e-3 (it is relative to each state's scale; looser, small "
           "states such as tracking errors are not integrated to any accuracy)");
  }
}

Violations FindViolations(const SimulationOptions& o, const std::string& section) {
  Violations v;
  RequireTolerances(section + ".rel_tol", o.rel_tol, section + ".abs_tol", o.abs_tol, &v);
  v.RequireInRange(section + ".newton_coef", o.newton_coef, 0.0, 1.0, true, false);
  v.RequireNonNegative(section + ".max_step_s", o.max_step_s);
  if (o.max_num_steps < 1) {
    v.Add(section + ".max_num_steps", static_cast<double>(o.max_num_steps),
          section + ".max_num_steps >= 1");
  }
  if (o.stiff_switch_steps < 0) {
    v.Add(section + ".stiff_switch_steps", static_cast<double>(o.stiff_switch_steps),
          section + ".stiff_switch_steps >= 0 (0: never switch)");
  }
  v.RequireNonNegative(section + ".control_period_s", o.control_period_s);
  v.RequirePositive(section + ".output_interval_s", o.output_interval_s);
  v.RequirePositive(section + ".divergence_bound", o.divergence_bound);
  return v;
}

}  // namespace smctune
