#pragma once
// Options of the control laws that are not tuned (config section [controller]).

#include <string>
#include <string_view>
#include <vector>

#include "smctune/core/enum_names.h"
#include "smctune/core/violations.h"

namespace smctune {

// Which INTSMC surface (docs/models.md, INTSMC) a 3rd- or higher-order law uses. For n = 2 both are
// Eq. 3.
enum class IntsmcSurface {
  kPublished,    // s = e + z, law of Eq. 14 with the eps_s guard on |e^(n-1)|^(1-alpha1)
  kNonsingular,  // s = e^(n-2) + z, the exact analogue of Eq. 5 (no singular factor)
};

struct ControllerOptions {
  // eps_sigma: width of the switching term, sgn(sigma) -> tanh(sigma / smoothing_width), in the
  // unit of the sliding variable. The paper writes "tanh(sigma)", so the default is 1 [A]; the
  // same width is used by INTSMC and NTSMC. Must be > 0.
  double smoothing_width = 1.0;
  // eps_s: guard of Eq. 14, |e^(n-1)|^(1-alpha1) -> max(|e^(n-1)|, eps_s)^(1-alpha1), in the unit
  // of e^(n-1). 1e-9 [A] changes the factor by < 2.1 % at alpha1 = 1.001. 0 disables the guard
  // (the published law, singular at e^(n-1) = 0). Must be >= 0.
  double singularity_guard = 1e-9;
  // INTSMC surface for n >= 3 (config values: published, nonsingular).
  IntsmcSurface surface = IntsmcSurface::kPublished;
  // T_f [s]: time constant of the PID's first-order filter on the measured error rate e'. It is
  // an option, not a gain: without measurement noise in the simulation the tuner would drive it
  // to its lower bound. Must be > 0.
  double derivative_filter = 1e-3;
};

Violations FindViolations(const ControllerOptions& options, const std::string& section);

template <>
struct EnumTable<IntsmcSurface> {
  static constexpr EnumName<IntsmcSurface> kNames[] = {
      {IntsmcSurface::kPublished, "published"}, {IntsmcSurface::kNonsingular, "nonsingular"}};
};

}  // namespace smctune
