#pragma once
// The numerical check of a plant file (`smctune check-plant FILE`), as a value: the chain form
// against central differences of the truth dynamics at random states, f and B finite with B
// non-singular, and each scenario's reference derivatives against central differences.

#include <string>
#include <vector>

namespace smctune {

struct PlantCheckOptions {
  // Random states (and inputs) inside the declared ranges; >= 1.
  int samples = 200;
  // Seed of the sampling (std::mt19937_64 through the platform-independent Uniform).
  unsigned seed = 1;
  // Largest accepted relative mismatch |a - b| / (|b| + RMS of b over the samples), > 0. A
  // central difference with a step moving each state by ~1e-6 of its scale has truncation and
  // round-off errors near 1e-10..1e-8 relative; 1e-6 leaves two decades for curvature.
  double tolerance = 1e-6;
};

// One row of the check: the worst mismatch over the samples and where it occurred.
struct PlantCheckRow {
  std::string name;     // e.g. "d/dt x^(0) = x^(1) [chain]"
  double worst = 0;     // relative mismatch
  std::string at;       // "t = ..., x = [...]" of the worst sample
  bool ok = false;      // worst <= tolerance
};

struct PlantCheckResult {
  std::string path;
  std::string plant;  // plant.name of the file
  int order = 0;
  PlantCheckOptions options;
  // Samples where the derivatives ([dynamics]), the chain state, f or B were not finite or B was
  // singular, and the first of them: "dynamics.v = inf at t = ..., x = [...]" (the section and
  // expression that failed first).
  int form_failures = 0;
  std::string first_form_failure;
  std::vector<PlantCheckRow> chain;      // one per channel and chain derivative
  std::vector<PlantCheckRow> reference;  // one per scenario, channel and derivative
  bool passed = false;
};

// Loads the plant file (LoadPlantFile: throws ConfigError if it is invalid) and checks it.
PlantCheckResult CheckPlant(const std::string& path, const PlantCheckOptions& options);

}  // namespace smctune
