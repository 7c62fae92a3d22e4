#pragma once
// Shared helpers of the test suite.

#include <string>
#include <vector>

#include "smctune/config/run_config.h"
#include "smctune/sim/simulate.h"

namespace smctune::test {

// A fresh, empty folder below the build tree (never results/).
std::string FreshOutputDir(const std::string& name);
std::string ConfigPath(const std::string& file);  // <source>/configs/<file>
// The file names of every plant file shipped in <source>/problems (*.plant.ini), sorted.
std::vector<std::string> ShippedPlantFiles();
// The whole content of a file ("" if it cannot be read).
std::string ReadFile(const std::string& path);

// The smctune binary as a child process: started with `args`, stdout and stderr to `log`.
// `write_pause_s` > 0: every output file is written in two halves this far apart
// (SMCTUNE_TEST_WRITE_PAUSE_S), so that a kill often lands mid-write. `cwd` (not empty): its
// working folder.
int SpawnSmctune(const std::vector<std::string>& args, const std::string& log = "/dev/null",
                 double write_pause_s = 0, const std::string& cwd = "");
// Waits for the child; its exit code, or 128 + the signal that ended it.
int WaitExit(int pid);

// Writes a plant file of the double integrator y'' = b u (y in m, u in N within +-input_limit,
// y(0) = y0, y'(0) = v0) tracking the reference y_d = `reference` (an expression of t with its
// two derivatives) into a fresh folder named after `tag`; returns its path.
struct DoubleIntegratorSpec {
  double input_gain = 1;  // b: y'' = b u
  double input_limit = 1000;
  double y0 = 0.3, v0 = -0.2;
  std::string reference[3] = {"0", "0", "0"};  // y_d, y_d', y_d''
  double horizon_s = 5;
};
std::string WriteDoubleIntegratorPlant(const std::string& tag, const DoubleIntegratorSpec& spec);

// A validated run of the paper's presets: "plant.name=...", "controller.name=..." plus extras.
RunConfig PaperRun(const std::string& plant, const std::string& controller,
                   const std::string& scenario, std::vector<std::string> overrides = {});
SimulationResult SimulateRun(const RunConfig& run);
// RMSE of an error signal ("e_q1") over [start, end].
double ErrorRmse(const RunConfig& run, const SimulationResult& result, const std::string& signal,
                 double start_s, double end_s);

}  // namespace smctune::test

namespace smctune::test {

// The rate of a law's sliding variable along the exact closed-loop error flow of one channel:
// e^(k)' = e^(k+1) for k < n-1, e^(n-1)' = nu - y_d^(n) (no disturbance), z' from the law.
// Central difference along that flow with step h (s).
double SlidingRateAlongFlow(const Controller& law, const Gains& gains, const std::vector<double>& e,
                            const std::vector<double>& z, double yd_n, double h);

}  // namespace smctune::test
