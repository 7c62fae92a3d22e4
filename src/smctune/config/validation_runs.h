#pragma once
// `smctune validate` as values: the published gains simulated on the paper's cases (and under
// changed assumptions), or a plant file's presets on its scenarios against its [published]
// RMSEs. Every run is loaded (validated) before the first simulation.

#include <functional>
#include <string>
#include <vector>

#include "smctune/report/validate.h"
#include "smctune/tuning/tune.h"

namespace smctune {

struct ValidationReport {
  std::vector<ValidationRow> rows;
  std::vector<SweepRow> sweeps;
  std::string markdown;               // validate.md
  std::vector<std::string> failures;  // "plant/controller/scenario: status message"
  bool ok() const { return failures.empty(); }
};

// The paper's cases of the given compiled plants (PaperValidationCases, AssumptionSweeps).
// With `gains` (validate --gains): only the cases of its controller, run with its gains instead
// of the presets, and no assumption sweeps (they explain the published gains' differences);
// `label` names the set in validate.md.
// `progress` (may be empty) is told (runs done, runs in all) as the runs start and finish.
using ValidationProgress = std::function<void(int done, int total)>;
ValidationReport ValidatePaperCases(const std::vector<std::string>& plants,
                                    const GainSetResult* gains = nullptr,
                                    const std::string& label = "",
                                    const ValidationProgress& progress = {});

// Every preset of a plant file on every scenario, over the whole horizon. Throws ConfigError if
// the file is invalid.
ValidationReport ValidatePlantFile(const std::string& path, const ValidationProgress& progress = {});

}  // namespace smctune
