#pragma once
// The seed study of a tuning: how much its answer depends on the search seed. The whole
// pipeline (Tune) runs at seeds 1..N, plus optionally once at a multiple of the global budget
// (the reference: the best value a much longer search finds), and each tuned set's robust cost
// is recorded per seed, with the accuracy guard's check of it (when the tuning's
// tune.accuracy_check is on): a cost the integrator got wrong is flagged, not silently ranked.
// The adversarial check and the Pareto sweep are off: they do not change the tuned gains.

#include <atomic>
#include <string>
#include <vector>

#include "smctune/core/config_entry.h"
#include "smctune/tuning/accuracy_guard.h"
#include "smctune/tuning/tune.h"

namespace smctune {

struct SeedStudyOptions {
  int seeds = 5;  // seeds 1..seeds, >= 2
  // The reference run: seed 1 with every controller's global.max_evaluations x this factor
  // (>= 1); 0: none.
  double reference_factor = 10;
};

struct SeedStudySet {
  std::string name;                // tuned_intsmc, ...
  std::vector<double> costs;       // robust cost J per seed (seed 1 first)
  std::vector<long> evaluations;   // objective evaluations per seed
  // This set's global budget (its controller's global.max_evaluations) and the reference run's
  // (0: none); a file written before they were recorded gives the study's.
  long global_evaluations = 0;
  long reference_global_evaluations = 0;
  // The tuned gains per seed, in gain_names' order (empty in a file written before they were
  // recorded), and the reference run's: where each seed ended, not only how high.
  std::vector<std::string> gain_names;
  std::vector<Gains> gains;
  double reference_cost = 0;       // the reference run's J (when run)
  long reference_evaluations = 0;
  Gains reference_gains;
  // The accuracy guard on each seed's tuned set (empty: not checked) and on the reference's.
  std::vector<AccuracyCheck> accuracy;
  AccuracyCheck reference_accuracy;
  bool flagged() const;            // any of them flagged
  // The lowest of costs and the reference that the accuracy guard checked and did not flag (a
  // cost it could not confirm does not set the bar); the lowest of all if it confirmed none
  // (best_confirmed() false: every one flagged, or the guard off).
  double best() const;
  bool best_confirmed() const;
  bool all_checked() const;        // the guard checked every seed's cost and the reference's
  double spread() const;           // max / min - 1 over the seeds
  // max over the seeds of J_seed / best() - 1: how far the default budget may end above the
  // best value known.
  double worst_gap() const;

 private:
  void Lowest(double* confirmed, double* any) const;
};

struct SeedStudyResult {
  std::string plant;
  std::vector<unsigned> seeds;
  // The default stages' budget studied (global.max_evaluations) and the reference run's (0:
  // none); a controller with its own stages has its own (SeedStudySet).
  long global_evaluations = 0;
  long reference_global_evaluations = 0;
  std::vector<SeedStudySet> sets;
  double wall_time_s = 0;                 // not reproducible
  bool interrupted = false;
};

// "" if a study run on `study_config` applies to a tuning of `tuning_config` (both effective
// configs, every key): equal in every key that can change the tuned gains (not the seed, the
// thread count, the adversarial check, the accuracy guard, the Pareto sweep or the held-out
// set); else the first difference, "KEY = A in the study, B in the tuning".
std::string SeedStudyMismatch(const std::vector<ConfigEntry>& study_config,
                              const std::vector<ConfigEntry>& tuning_config);

// Why no seed study applies to a tuning of `tuning_config` whatever its config ("" if one can):
// with adversarial.mode = refine the tuning re-tunes on the adversary's cases, and a study's runs
// have the adversarial loop off.
std::string SeedStudyInapplicable(const std::vector<ConfigEntry>& tuning_config);

// Throws ConfigError for invalid options. `stop` interrupts (the result says so).
SeedStudyResult RunSeedStudy(const TuningProblem& problem, const TuningOptions& options,
                             const SeedStudyOptions& study, TuningObserver* observer = nullptr,
                             const std::atomic<bool>* stop = nullptr);

}  // namespace smctune
