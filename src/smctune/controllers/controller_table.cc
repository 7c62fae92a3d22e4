#include "smctune/controllers/controller_table.h"

#include "smctune/controllers/baselines.h"
#include "smctune/controllers/intsmc.h"
#include "smctune/controllers/ntsmc.h"
#include "smctune/controllers/pid.h"
#include "smctune/core/config_error.h"
#include "smctune/core/param_spec.h"

namespace smctune {
namespace {

template <typename T>
std::unique_ptr<Controller> Make(const LawContext& context, const ControllerOptions& options) {
  return std::make_unique<T>(context.order, options, context.output_unit());
}

template <bool kFeedforward>
std::unique_ptr<Controller> MakePid(const LawContext& context, const ControllerOptions& options) {
  return std::make_unique<Pid>(context, options, kFeedforward);
}

// The INTSMC with the non-singular surface s = e^(n-2) + z (docs/models.md, INTSMC) as an entry of
// its own,
// so that a plant file can carry its preset ([preset.intsmc_ns]) and its gain sets are named
// apart from the published surface's. For n = 2 both surfaces coincide.
std::unique_ptr<Controller> MakeIntsmcNs(const LawContext& context,
                                         const ControllerOptions& options) {
  ControllerOptions o = options;
  o.surface = IntsmcSurface::kNonsingular;
  return std::make_unique<Intsmc>(context.order, o, context.output_unit(), "intsmc_ns");
}

}  // namespace

Violations FindViolations(const ControllerOptions& options, const std::string& section) {
  Violations v;
  v.RequirePositive(section + ".smoothing_width", options.smoothing_width);
  v.RequireNonNegative(section + ".singularity_guard", options.singularity_guard);
  v.RequirePositive(section + ".derivative_filter", options.derivative_filter);
  return v;
}

const std::vector<ControllerEntry>& ControllerTable() {
  static const std::vector<ControllerEntry> table = {
      {"intsmc", "integral non-singular terminal SMC (the seed paper, Eqs. 3-14)", &Make<Intsmc>},
      {"intsmc_ns",
       "the INTSMC with the non-singular surface s = e^(n-2) + z (docs/models.md; "
       "controller.surface is fixed)",
       &MakeIntsmcNs},
      {"ntsmc", "non-singular terminal SMC of Feng, Yu, Man (2002), the baseline", &Make<Ntsmc>},
      {"pid", "PID on the tracking error, acting on the input directly (anti-windup)",
       &MakePid<false>},
      {"pid_ff", "the PID plus feedforward of the reference's derivatives", &MakePid<true>},
      {"smc_bl", "conventional SMC: linear surface, switching gain, boundary layer sat(s/phi)",
       &Make<SmcBoundaryLayer>},
      {"sta", "super-twisting algorithm (Levant 1993) on the linear surface", &Make<SuperTwisting>},
  };
  return table;
}

LawContext GenericLawContext(int order, const std::string& output_unit) {
  LawContext context;
  context.order = order;
  context.outputs = {{"y", output_unit}};
  context.inputs = {{"u", "u"}};
  return context;
}

std::vector<std::string> ControllerNames() {
  std::vector<std::string> names;
  for (const auto& entry : ControllerTable()) names.emplace_back(entry.name);
  return names;
}

const ControllerEntry& FindController(std::string_view name, const std::string& key) {
  for (const auto& entry : ControllerTable()) {
    if (entry.name == name) return entry;
  }
  throw ConfigError(key + " = " + std::string(name) +
                    " violates: valid choices are: " + JoinNames(ControllerNames()));
}

}  // namespace smctune
