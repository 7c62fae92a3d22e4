#pragma once
// JSON documents written by smctune (the only unit that includes nlohmann-json).

#include <map>
#include <string>
#include <vector>

#include "smctune/core/config_entry.h"
#include "smctune/model/controller.h"
#include "smctune/model/plant.h"
#include "smctune/objective/metrics.h"
#include "smctune/objective/robust_objective.h"
#include "smctune/optim/global_search.h"
#include "smctune/optim/local_refine.h"
#include "smctune/optim/sensitivity.h"
#include "smctune/report/journal_file.h"
#include "smctune/sim/simulate.h"
#include "smctune/tuning/seed_study.h"
#include "smctune/tuning/tune.h"

namespace smctune {

// The format of the documents smctune writes (gains.json, summary.json, seed_study.json and the
// journal's header), written as "format_version". 1 (no format_version): a relative plant.file
// is relative to the working folder the run was started in. 2: relative to the document's own
// folder, so that a result folder reads the same from any working folder, and moves with its
// plant file. A reader converts older versions here, and refuses newer ones.
inline constexpr int kFormatVersion = 2;
// `entries` as a document in `folder` stores them: a plant.file relative to `folder`.
std::vector<ConfigEntry> StoredInFolder(std::vector<ConfigEntry> entries, const std::string& folder);
// `entries` read from the document `source` of format `version`: a relative plant.file made
// absolute (relative to `source`'s folder, or for version 1 to the working folder).
std::vector<ConfigEntry> ResolveStoredPaths(std::vector<ConfigEntry> entries, int version,
                                            const std::string& source);

// summary.json of `smctune simulate`: status, metrics, statistics, gains, effective config and
// library versions. Wall time is kept in its own field ("timing") so the rest is reproducible.
// `accuracy`: the accuracy guard's check of the run (simulate --check), if run.
std::string SimulationSummaryJson(const std::vector<ConfigEntry>& effective_config,
                                  const Plant& plant, const Controller& controller,
                                  const Gains& gains, const SimulationResult& result,
                                  const TrackingMetrics& metrics,
                                  const AccuracyCheck* accuracy = nullptr);

// "smctune 0.1.0"
std::string SmctuneVersion();

// gains.json of `smctune tune`.
std::string TuningResultJson(const TuningResult& report);
// The inverse of TuningResultJson (what `smctune report` reads). Sensitivity directions are
// restored for the poorly determined ones only (the others are not stored). Throws ConfigError
// naming `source` if the text is not such a document.
TuningResult ParseTuningResult(const std::string& text, const std::string& source);

// DIR/seed_study.json of `smctune seed-study`, and its inverse (throws ConfigError naming
// `source`). `effective_config` is the tune config the study ran (every key, as in gains.json;
// tune.seed is the study's first seed).
std::string SeedStudyJson(const SeedStudyResult& study, const std::string& config_source,
                          const std::vector<ConfigEntry>& effective_config);
struct StoredSeedStudy {
  SeedStudyResult study;
  std::string config_source;
  std::vector<ConfigEntry> effective_config;
};
StoredSeedStudy ParseSeedStudy(const std::string& text, const std::string& source);

// One line of DIR/journal.jsonl (journal_file.h), without its newline; and its inverse, which
// throws ConfigError saying what is wrong. Numbers are written exactly (shortest round trip),
// so that a point read back has the bits it was evaluated at.
std::string JournalLineJson(const JournalLine& line);
JournalLine ParseJournalLine(const std::string& text);

}  // namespace smctune
