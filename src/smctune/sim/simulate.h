#pragma once
// Closed-loop simulation with SUNDIALS: CVODE (Adams, BDF) or ARKODE's explicit Runge-Kutta
// stepper (ERK); simulate.cc is the only unit that includes SUNDIALS.
//
// Never throws for numerical trouble: the result carries a status, the time reached and the
// statistics. The integrator restarts (CVodeReInit, ERKStepReset) at every discontinuity: each
// control sample of a zero-order hold and each switching time of the plant (e.g. a disturbance
// window).

#include <Eigen/Core>
#include <limits>
#include <string>
#include <string_view>

#include "smctune/model/controller.h"
#include "smctune/core/violations.h"
#include "smctune/model/plant.h"
#include "smctune/model/scenario.h"
#include "smctune/sim/simulation_options.h"

namespace smctune {

enum class SimulationStatus {
  kOk,
  kDiverged,         // |y_i| exceeded divergence_bound * scale_i
  kTooMuchWork,      // more than max_num_steps CVODE steps
  kSolverFailure,    // any other CVODE failure (flag name in cvode_flag)
  kNonFiniteState,   // the right-hand side or the state became NaN/inf
  kSingularControl,  // the law or the nominal inverse is singular (e.g. Eq. 14 unguarded)
  kStateLimit,       // a state left the plant's failure limits (PlantShape::state_limit_*)
  kAbandoned,        // the caller's sink wanted no more of the run (OutputSink::Wanted)
  kNotRun,
};
std::string_view ToString(SimulationStatus status);

// The rows of the uniform output grid t_k = k * output_interval_s (k = 0, 1, ...) on
// [0, horizon_s], the last within 1e-9 of a step of the horizon.
long OutputRows(double horizon_s, const SimulationOptions& options);

struct SimulationStats {
  long steps = 0;                 // integrator steps, summed over restarts
  long rhs_evals = 0;             // right-hand-side evaluations by the integrator
  long jacobian_rhs_evals = 0;    // extra evaluations for difference-quotient Jacobians (BDF)
  long error_test_failures = 0;
  long nonlinear_iterations = 0;
  long nonlinear_failures = 0;
  long jacobian_evals = 0;
  long restarts = 0;              // restarts (samples and plant switching times)
  long control_samples = 0;       // zero-order-hold updates (0 for continuous control)
  long max_call_steps = 0;        // most steps in one integrator call (one output interval or stop)
  // Where ERK handed the run to BDF (SimulationOptions::stiff_switch_steps), s; NaN: it did not.
  double bdf_from_s = std::numeric_limits<double>::quiet_NaN();
  double wall_time_s = 0;         // not reproducible; kept apart in reports
  long total_rhs_evals() const { return rhs_evals + jacobian_rhs_evals; }
};

// Samples on the uniform output grid t_k = k * output_interval_s.
struct Trajectory {
  Eigen::VectorXd time;       // s
  Eigen::MatrixXd states;     // [plant states, controller states] per row
  Eigen::MatrixXd reference;  // y_d per channel
  Eigen::MatrixXd errors;     // e^(k), channel-major: column i*n + k
  Eigen::MatrixXd inputs;     // applied (saturated) input per channel
  Eigen::MatrixXd commands;   // the law's command u_cmd before saturation (held like u)
  // The extremes of u_cmd over each output interval [t_k, t_k+1): the sample at t_k and every
  // BetweenSample after it (accepted integrator steps, hold samples off the grid). Equal to
  // `commands` where nothing lies between the samples. The applied input's extremes are these,
  // saturated (the saturation is a clamp to the input range).
  Eigen::MatrixXd command_min, command_max;
  Eigen::MatrixXd sliding;    // sliding variable (sigma for INTSMC, s for NTSMC) per channel
  Eigen::Index num_samples() const { return time.size(); }
};

struct SimulationResult {
  SimulationStatus status = SimulationStatus::kNotRun;
  std::string message = "Simulate was not called";
  double t_reached = 0;     // s; the horizon when ok
  std::string cvode_flag;   // CVODE's flag name on kSolverFailure/kTooMuchWork
  SimulationStats stats;
  Trajectory trajectory;    // up to t_reached
  IntegrationMethod method = IntegrationMethod::kAdams;  // the method that integrated it
  std::string method_choice;  // SimulationOptions::method = auto: MethodChoice::reason
  bool ok() const { return status == SimulationStatus::kOk; }
};

// One sample of the uniform output grid, as Simulate records it (views valid during the call).
struct OutputSample {
  double t = 0;                       // s
  const double* states = nullptr;     // [plant states, controller states]
  const double* reference = nullptr;  // y_d per channel
  const double* errors = nullptr;     // e^(k), channel-major (channel i, k at i*n + k)
  // The law's signals per channel; nullptr when the sink does not read them (ReadsLaw).
  const double* inputs = nullptr;     // applied (saturated) input
  const double* commands = nullptr;   // the law's command u_cmd before saturation
  const double* sliding = nullptr;    // sliding variable
};

// A point between two output samples at which the law's command is known: the end of an
// accepted integrator step under continuous control, or a hold sample that is not on the output
// grid. An input leaves its range between samples only at such points (a spike of the command
// shorter than the output interval still spans integrator steps: the error test resolves the
// state it drives). Views valid during the call.
struct BetweenSample {
  double t = 0;                       // s
  const double* commands = nullptr;   // u_cmd before saturation (the applied u is it, clamped)
};

// Receives the output grid while a simulation runs, so that a caller that needs a few metrics
// (the tuning objective) need not store the trajectory.
class OutputSink {
 public:
  virtual ~OutputSink() = default;
  // Whether Record reads the law's signals. Under continuous control they cost one evaluation of
  // the law and the nominal inverse at every output point (most of a robot run, whose output
  // grid is 10x denser than its steps); without them the law is evaluated only inside the
  // right-hand side, which still catches a singular law or inverse wherever it is integrated.
  virtual bool ReadsLaw() const = 0;
  virtual void Record(const OutputSample& sample) = 0;
  // Only for a sink that reads the law: every BetweenSample, in time order, between the Records
  // of the output samples around it (none after the last one).
  virtual void RecordBetween(const BetweenSample& /*sample*/) {}
  // Whether the rest of the run is still wanted after the output point at t (asked after each
  // Record): false ends the run there, status kAbandoned with t_reached = t. A caller that knows
  // the rest cannot change what it computes saves it (RobustObjective::Cost beside a failed
  // member). Simulate with method auto completes its runs whatever this says.
  virtual bool Wanted(double /*t*/) const { return true; }
};

// The rule of simulation.method = auto, from one run with each of two methods at the same
// tolerances. The non-stiff candidate is NonStiffMethod: ERK under a zero-order hold (a one-step
// method restarts at each sample without CVODE's order-1 ramp: on the hydraulic axis's 1 kHz
// hold 1 step per sample instead of 5.5, and 3e-8 instead of 2e-4 from Adams at 1e-10, both at
// rel_tol 1e-6), Adams under continuous control (ERK needs 10x its right-hand sides on the
// robot, whose law is evaluated in them). It is kept unless it fails where BDF succeeds or BDF
// needs fewer than 1 / kStiffnessRatio of its right-hand sides (difference-quotient Jacobians
// included), or the ERK run handed over to BDF (SimulationOptions::stiff_switch_steps) where BDF
// succeeds: the plant is stiff. The non-stiff method is preferred at equal cost because BDF's
// Newton iteration relies on difference-quotient Jacobians, which the |x|^(alpha-1) terms of
// the laws can spoil (docs/accuracy.md); the accuracy guard cross-checks BDF and ERK with Adams.
inline constexpr double kStiffnessRatio = 3;
struct MethodChoice {
  IntegrationMethod method = IntegrationMethod::kAdams;
  long nonstiff_rhs = 0, bdf_rhs = 0;  // total right-hand sides of each run
  std::string reason;  // "adams (simulation.method = auto, not stiff: adams 3136 ..., BDF ...)"
};
IntegrationMethod NonStiffMethod(const SimulationOptions& options);
MethodChoice ChooseMethod(const SimulationResult& nonstiff, const SimulationResult& bdf);

// Simulates [0, scenario.horizon_s]. With method = auto, both candidates run on the first
// AutoProbeHorizon seconds, ChooseMethod picks one of the two probes, and that method runs the
// whole horizon; where it fails, the other runs the whole horizon too and ChooseMethod decides
// on the two whole runs. Preconditions (checked, internal invariants): the plants are
// two instances of one plant type, the controller's order equals the chain order, gains have the
// controller's size (their admissibility is the caller's job), options are valid.
SimulationResult Simulate(const Plant& truth, const Plant& nominal, const Controller& controller,
                          const Gains& gains, const Scenario& scenario,
                          const SimulationOptions& options);
// The same run, its output grid sent to `sink` instead of stored (result.trajectory stays
// empty). With method = auto the runs are stored and the chosen one is replayed.
SimulationResult Simulate(const Plant& truth, const Plant& nominal, const Controller& controller,
                          const Gains& gains, const Scenario& scenario,
                          const SimulationOptions& options, OutputSink& sink);

// The rule of method = auto on two whole runs (options.method is ignored): what a tuning uses for
// its one choice (tune.cc ChooseTuningMethod), where the extra run is one of thousands.
SimulationResult SimulateWithBothMethods(const Plant& truth, const Plant& nominal,
                                         const Controller& controller, const Gains& gains,
                                         const Scenario& scenario,
                                         const SimulationOptions& options);
// The probe window of method = auto: kAutoProbeFraction of the horizon, rounded down to whole
// output intervals, at least one interval and at most the horizon. The probes cost about that
// fraction of a whole run with each method (measured: docs/accuracy.md#the-auto-rule).
inline constexpr double kAutoProbeFraction = 0.1;
double AutoProbeHorizon(double horizon_s, const SimulationOptions& options);

// Bytes of the trajectory Simulate stores over [0, horizon_s]: every output sample of every
// signal (time, plant and controller states, reference, errors, input, command, sliding).
double TrajectoryBytes(const Plant& plant, const Controller& controller, double horizon_s,
                       const SimulationOptions& options);
// The most one run may store: half of this machine's physical memory (sysconf).
double MemoryLimitBytes();
// Violations (keys "scenario.horizon_s" and "simulation.output_interval_s") if `copies`
// trajectories held at once (one per thread of a tuning, plus the report's) would exceed
// MemoryLimitBytes(): a refusal before the run instead of std::bad_alloc in it. `copies_why`
// says where the copies come from (e.g. "tune.threads = 2, plus 3 for the report").
Violations FindMemoryViolations(const Plant& plant, const Controller& controller,
                                double horizon_s, const SimulationOptions& options,
                                int copies = 1, const std::string& copies_why = "");

// "CVODE 6.4.1" (for result files).
std::string SundialsVersion();

}  // namespace smctune
