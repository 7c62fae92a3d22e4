#pragma once
// Numerical error bounds at the default integrator tolerances (rel_tol 1e-6, abs_tol 1e-8),
// established by tests/sim/convergence_test.cc and used by the tests that compare against other
// numbers (oracle, acceptance).

#include <string>

namespace smctune::test {

// Largest relative change of any RMSE, max |u| or RMS u of the seed cases between the default
// tolerances and 100x tighter ones. Measured (convergence_test.cc output):
//   robot, continuous control (~2000 steps):          Adams <= 4.2e-6, BDF <= 1.9e-6,
//                                                      ERK <= 3.5e-7
//   hydraulic axis, 1 kHz hold (10^4 restarts, each
//   restarting CVODE at order 1; x_p'' is a difference
//   of two large pressure forces):                     Adams <= 1.2e-3, BDF <= 5.5e-3
//   the same with ERK (one step per sample, the step
//   set by the sample period, not by the tolerance):   ERK <= 1e-12
// ERK's bound on the hold is rel_tol itself: each accepted step's error estimate is below it,
// and with one step per sample tightening the tolerances hardly changes the steps. Adams
// (continuous
// control) and ERK (the hold) are what simulation.method = auto picks; BDF is the cross-check of
// docs/accuracy.md.
inline double DefaultToleranceBound(const std::string& plant, const std::string& method) {
  if (plant == "robot_2dof") return 1e-5;
  if (method == "erk") return 1e-6;
  return method == "bdf" ? 1e-2 : 2e-3;
}

}  // namespace smctune::test
