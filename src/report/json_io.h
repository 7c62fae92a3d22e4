#pragma once
// JSON documents written by smctune (the only unit that includes nlohmann-json).

#include <map>
#include <string>
#include <vector>

#include "src/model/controller.h"
#include "src/model/plant.h"
#include "src/objective/metrics.h"
#include "src/objective/robust_objective.h"
#include "src/optim/global_search.h"
#include "src/optim/local_refine.h"
#include "src/optim/sensitivity.h"
#include "src/sim/simulate.h"

namespace smctune {

// One key of the effective configuration (defaults included), e.g. {"simulation.rel_tol",
// "1e-06", true}. Numeric values are written as JSON numbers, the others as strings.
struct ConfigEntry {
  std::string key;
  std::string value;
  bool numeric = false;
};

// summary.json of `smctune simulate`: status, metrics, statistics, gains, effective config and
// library versions. Wall time is kept in its own field ("timing") so the rest is reproducible.
std::string SimulationSummaryJson(const std::vector<ConfigEntry>& effective_config,
                                  const Plant& plant, const Controller& controller,
                                  const Gains& gains, const SimulationResult& result,
                                  const TrackingMetrics& metrics);

// "smctune 0.1.0"
std::string SmctuneVersion();

// gains.json of `smctune tune`.
struct GainSetReport {
  std::string name;        // published_intsmc, tuned_ntsmc, ...
  std::string controller;
  std::vector<std::string> gain_names;
  std::vector<std::string> gain_units;
  Gains gains;
  GainEvaluation evaluation;  // at the default simulation settings
  bool tuned = false;
  GlobalSearchResult global;
  LocalRefineResult local;
  bool local_run = false;
  SensitivityResult sensitivity;  // at the tuned gains (local-stage tolerances)
  bool sensitivity_run = false;
  long evaluations = 0;       // objective evaluations of both stages
  double wall_time_s = 0;
};

struct TuneReport {
  std::string plant;
  std::string config_source;  // the tune config file (or "--set")
  bool interrupted = false;
  std::vector<std::string> scenario_labels;
  std::vector<std::string> scenario_names;
  std::vector<std::map<std::string, double>> scenario_truth;
  std::vector<std::pair<double, double>> scenario_windows;
  std::vector<std::vector<double>> normalisation;
  int nominal_member = 0;
  std::vector<std::string> input_names, input_units, output_names, output_units;
  EffortLimits limits;
  std::vector<GainSetReport> gain_sets;
  std::vector<ConfigEntry> effective_config;
  unsigned seed = 0;
  double wall_time_s = 0;
};

std::string TuneReportJson(const TuneReport& report);
// The inverse of TuneReportJson (what `smctune report` reads). Sensitivity directions are
// restored for the poorly determined ones only (the others are not stored). Throws ConfigError
// naming `source` if the text is not such a document.
TuneReport ParseTuneReport(const std::string& text, const std::string& source);

}  // namespace smctune
