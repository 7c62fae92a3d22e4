// SUNDIALS driver of the closed loop (CVODE Adams/BDF, ARKODE ERKStep). The only translation
// unit that includes SUNDIALS.
//
// Lifecycle per simulation (RAII handles below): context -> vectors -> the integrator: CVODE
// memory with (BDF) a dense matrix and linear solver or (Adams) a fixed-point nonlinear solver,
// or ERKStep memory. The loop integrates from one discontinuity to the next with a stop time,
// records the uniform output grid by the integrator's interpolation in between, and restarts
// at each discontinuity (CVodeReInit resets CVODE's counters, ERKStepReset does not; each
// Integrator adds what accumulated since its last restart).

#include "smctune/sim/simulate.h"

#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_version.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "smctune/core/config_error.h"
#include "smctune/core/violations.h"
#include "smctune/sim/closed_loop.h"
#include "smctune/sim/vector_kernels.h"

namespace smctune {
namespace {

// ---- RAII handles ---------------------------------------------------------------------------
struct ContextDeleter {
  void operator()(SUNContext ctx) const { SUNContext_Free(&ctx); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix m) const { SUNMatDestroy(m); }
};
struct LinearSolverDeleter {
  void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); }
};
struct NonlinearSolverDeleter {
  void operator()(SUNNonlinearSolver s) const { SUNNonlinSolFree(s); }
};
struct CvodeDeleter {
  void operator()(void* mem) const { CVodeFree(&mem); }
};
struct ErkDeleter {
  void operator()(void* mem) const { ERKStepFree(&mem); }
};
using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using LinearSolverPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinearSolverDeleter>;
using NonlinearSolverPtr =
    std::unique_ptr<std::remove_pointer_t<SUNNonlinearSolver>, NonlinearSolverDeleter>;
using CvodePtr = std::unique_ptr<void, CvodeDeleter>;
using ErkPtr = std::unique_ptr<void, ErkDeleter>;

// ---- Vector kernels --------------------------------------------------------------------------
// The serial vectors' scaling, linear sum, weighted RMS norm and fused linear combination
// (sim/vector_kernels.h): the same arithmetic in the same order as SUNDIALS' serial kernels,
// without their calls through helpers; the serial linear combination does the cases it leaves.
void Scale(sunrealtype c, N_Vector x, N_Vector z) {
  ScaleInOrder(c, NV_DATA_S(x), NV_LENGTH_S(x), NV_DATA_S(z));
}

void LinearSum(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y, N_Vector z) {
  LinearSumInOrder(a, NV_DATA_S(x), b, NV_DATA_S(y), NV_LENGTH_S(x), NV_DATA_S(z));
}

sunrealtype WrmsNorm(N_Vector x, N_Vector w) {
  return WrmsNormInOrder(NV_DATA_S(x), NV_DATA_S(w), NV_LENGTH_S(x));
}

int LinearCombination(int nvec, sunrealtype* c, N_Vector* X, N_Vector z) {
  // nvec 1 and 2: the serial kernel's N_VScale_Serial and N_VLinearSum_Serial.
  if (nvec == 1) {
    Scale(c[0], X[0], z);
    return 0;
  }
  if (nvec == 2) {
    LinearSum(c[0], X[0], c[1], X[1], z);
    return 0;
  }
  const double* x[kMaxLinearCombination];
  if (nvec <= kMaxLinearCombination) {
    for (int i = 0; i < nvec; ++i) x[i] = NV_DATA_S(X[i]);
    if (LinearCombinationInOrder(nvec, c, x, NV_LENGTH_S(z), NV_DATA_S(z))) return 0;
  }
  return N_VLinearCombination_Serial(nvec, c, X, z);
}

// ---- Callbacks ------------------------------------------------------------------------------
struct RhsData {
  ClosedLoop* loop = nullptr;
  const double* u_held = nullptr;  // nullptr: continuous control
  int size = 0;
  ControlStatus control_status = ControlStatus::kOk;
  bool non_finite = false;  // a non-finite derivative since the last successful CVode call
  long non_finite_count = 0;
  double failure_time = 0;
  std::string cvode_message;
  std::string exception;  // what the model threw inside the callback ("" if nothing)
};

int Rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* data = static_cast<RhsData*>(user_data);
  double* out = NV_DATA_S(ydot);  // serial vectors: the macro, not a call through the table
  // Poison the output (Ceres' InvalidateArray): an entry the model forgot to write is caught.
  std::fill(out, out + data->size, std::numeric_limits<double>::quiet_NaN());
  ControlStatus status = ControlStatus::kOk;
  // No exception may unwind through CVODE's C frames: it becomes a failed run.
  try {
    status = data->loop->CalcDerivatives(t, NV_DATA_S(y), data->u_held, out);
  } catch (const std::exception& e) {
    data->exception = e.what();
    data->failure_time = t;
    return -1;
  } catch (...) {
    data->exception = "an exception that is not a std::exception";
    data->failure_time = t;
    return -1;
  }
  if (status != ControlStatus::kOk) {
    data->control_status = status;
    data->failure_time = t;
    return -1;  // unrecoverable: the law itself is undefined here
  }
  for (int i = 0; i < data->size; ++i) {
    if (!std::isfinite(out[i])) {
      data->non_finite = true;
      data->failure_time = t;
      // Recoverable: CVODE retries with a smaller step (a trial point may have overshot). A
      // model that stays non-finite would otherwise creep towards the bad point in ever smaller
      // steps until max_num_steps; after kMaxNonFinite evaluations the failure is final.
      constexpr long kMaxNonFinite = 100;
      return ++data->non_finite_count < kMaxNonFinite ? 1 : -1;
    }
  }
  return 0;
}

void SilentErrorHandler(int /*error_code*/, const char* /*module*/, const char* function,
                        char* message, void* user_data) {
  auto* data = static_cast<RhsData*>(user_data);
  data->cvode_message = std::string(function) + ": " + message;
}

// ---- Integrators -----------------------------------------------------------------------------
// The loop drives one of two SUNDIALS integrators through this narrow interface. Their return
// flags share values (SUCCESS 0, TSTOP_RETURN 1, TOO_MUCH_WORK -1; every failure < 0).
static_assert(CV_SUCCESS == ARK_SUCCESS && CV_TSTOP_RETURN == ARK_TSTOP_RETURN &&
              CV_TOO_MUCH_WORK == ARK_TOO_MUCH_WORK);

class Integrator {
 public:
  virtual ~Integrator() = default;
  // Integrates towards tout (never past the stop time); y is the solution at *t_returned.
  virtual int Advance(double tout, N_Vector y, double* t_returned) = 0;
  // One internal step towards tout (never past the stop time); y is the solution at the step's
  // end *t_returned, or at the stop time with the stop-time flag. The steps are Advance's.
  virtual int Step(double tout, N_Vector y, double* t_returned) = 0;
  // The steps one Advance may take before it fails with the too-much-work flag.
  virtual long MaxStepsPerCall() const = 0;
  // y(t) for t inside the last step, from the integrator's interpolant.
  virtual int Interpolate(double t, N_Vector y) = 0;
  virtual double CurrentTime() = 0;  // the end of the last internal step
  virtual int SetStopTime(double t) = 0;
  // After a discontinuity: the solution is y at t, and no history before t is valid.
  // `held_input_only`: only the held input jumped (a zero-order-hold sample), so the step size
  // that suited the last segment may suit the next; otherwise the plant itself switched.
  virtual int Restart(double t, N_Vector y, bool held_input_only) = 0;
  virtual long Steps() = 0;  // since the last Restart
  virtual void AddStats(SimulationStats* stats) = 0;  // the counters since the last Restart
  virtual std::string FlagName(int flag) = 0;
};

std::string OwnedName(char* name, const char* unknown) {
  std::string result = name != nullptr ? name : unknown;
  std::free(name);
  return result;
}

// CVODE: Adams-Moulton with fixed-point iteration, or BDF with Newton and a dense solver.
// CVodeReInit resets its counters, so AddStats is called before each Restart.
class CvodeIntegrator final : public Integrator {
 public:
  // Returns the first failing flag (CV_SUCCESS when set up).
  // The run starts at t0 with state y.
  int Create(bool bdf, SUNContext context, N_Vector y, N_Vector abs_tol, RhsData* data,
             const SimulationOptions& options, double t0) {
    bdf_ = bdf;
    mem_.reset(CVodeCreate(bdf ? CV_BDF : CV_ADAMS, context));
    if (!mem_) return CV_MEM_FAIL;
    void* mem = mem_.get();
    int flag = CVodeInit(mem, Rhs, t0, y);
    if (flag == CV_SUCCESS) flag = CVodeSetUserData(mem, data);
    if (flag == CV_SUCCESS) flag = CVodeSetErrHandlerFn(mem, SilentErrorHandler, data);
    if (flag == CV_SUCCESS) flag = CVodeSVtolerances(mem, options.rel_tol, abs_tol);
    max_steps_per_call_ = options.max_num_steps;
    if (flag == CV_SUCCESS) flag = CVodeSetMaxNumSteps(mem, options.max_num_steps);
    if (flag == CV_SUCCESS && options.max_step_s > 0) flag = CVodeSetMaxStep(mem, options.max_step_s);
    const int n = static_cast<int>(N_VGetLength(y));
    if (flag == CV_SUCCESS && bdf) {
      matrix_.reset(SUNDenseMatrix(n, n, context));
      linear_solver_.reset(SUNLinSol_Dense(y, matrix_.get(), context));
      flag = CVodeSetLinearSolver(mem, linear_solver_.get(), matrix_.get());
      if (flag == CV_SUCCESS) flag = CVodeSetNonlinConvCoef(mem, options.newton_coef);
    } else if (flag == CV_SUCCESS) {
      nonlinear_solver_.reset(SUNNonlinSol_FixedPoint(y, 0, context));
      flag = CVodeSetNonlinearSolver(mem, nonlinear_solver_.get());
    }
    return flag;
  }
  int Advance(double tout, N_Vector y, double* t_returned) override {
    return CVode(mem_.get(), tout, y, t_returned, CV_NORMAL);
  }
  int Step(double tout, N_Vector y, double* t_returned) override {
    return CVode(mem_.get(), tout, y, t_returned, CV_ONE_STEP);
  }
  long MaxStepsPerCall() const override { return max_steps_per_call_; }
  int Interpolate(double t, N_Vector y) override { return CVodeGetDky(mem_.get(), t, 0, y); }
  double CurrentTime() override {
    double t = 0;
    CVodeGetCurrentTime(mem_.get(), &t);
    return t;
  }
  int SetStopTime(double t) override { return CVodeSetStopTime(mem_.get(), t); }
  int Restart(double t, N_Vector y, bool /*held_input_only*/) override {
    return CVodeReInit(mem_.get(), t, y);  // order 1, the step estimated afresh
  }
  long Steps() override {
    long steps = 0;
    CVodeGetNumSteps(mem_.get(), &steps);
    return steps;
  }
  void AddStats(SimulationStats* stats) override {
    void* mem = mem_.get();
    long value = 0;
    if (CVodeGetNumSteps(mem, &value) == CV_SUCCESS) stats->steps += value;
    if (CVodeGetNumRhsEvals(mem, &value) == CV_SUCCESS) stats->rhs_evals += value;
    if (CVodeGetNumErrTestFails(mem, &value) == CV_SUCCESS) stats->error_test_failures += value;
    if (CVodeGetNumNonlinSolvIters(mem, &value) == CV_SUCCESS) stats->nonlinear_iterations += value;
    if (CVodeGetNumNonlinSolvConvFails(mem, &value) == CV_SUCCESS) {
      stats->nonlinear_failures += value;
    }
    if (bdf_) {
      if (CVodeGetNumLinRhsEvals(mem, &value) == CV_SUCCESS) stats->jacobian_rhs_evals += value;
      if (CVodeGetNumJacEvals(mem, &value) == CV_SUCCESS) stats->jacobian_evals += value;
    }
  }
  std::string FlagName(int flag) override {
    return OwnedName(CVodeGetReturnFlagName(flag), "CV_UNKNOWN");
  }

 private:
  bool bdf_ = false;
  long max_steps_per_call_ = 0;
  MatrixPtr matrix_;
  LinearSolverPtr linear_solver_;
  NonlinearSolverPtr nonlinear_solver_;
  CvodePtr mem_;
};

// ARKODE ERKStep with the Dormand-Prince 5(4) pair: a one-step method, so a restart costs one
// step-size guess and no order ramp (CVODE restarts at order 1 with a tiny step: 5.5 steps per
// 1 ms sample of the hydraulic hold). Each restart starts from the last accepted step size,
// which stays valid across a jump of the held input because nothing but the state is carried.
// ERKStepReset does not reset the counters: AddStats adds what accumulated since the last call.
constexpr int kErkMaxErrorTestFailures = 50;

// Whether every output point is a stop time of the loop: a hold whose sample grid contains the
// output grid (output_interval_s a whole multiple of control_period_s).
bool OutputsAtStops(const SimulationOptions& o) {
  if (!(o.control_period_s > 0)) return false;
  const double m = o.output_interval_s / o.control_period_s;
  const double whole = std::round(m);
  return whole >= 1 && std::abs(m - whole) <= 1e-12 * whole;
}

class ErkIntegrator final : public Integrator {
 public:
  int Create(SUNContext context, N_Vector y, N_Vector abs_tol, RhsData* data,
             const SimulationOptions& options) {
    mem_.reset(ERKStepCreate(Rhs, 0.0, y, context));
    if (!mem_) return ARK_MEM_FAIL;
    void* mem = mem_.get();
    int flag = ERKStepSetUserData(mem, data);
    if (flag == ARK_SUCCESS) flag = ERKStepSetErrHandlerFn(mem, SilentErrorHandler, data);
    if (flag == ARK_SUCCESS) flag = ERKStepSVtolerances(mem, options.rel_tol, abs_tol);
    if (flag == ARK_SUCCESS) flag = ERKStepSetTableNum(mem, ARKODE_DORMAND_PRINCE_7_4_5);
    // Per call: with stiff_switch_steps, a call that needs more returns ARK_TOO_MUCH_WORK with
    // the state at the last accepted step (arkEvolve), from where Run::Execute goes on with BDF.
    const long per_call = options.stiff_switch_steps > 0
                              ? std::min(options.stiff_switch_steps, options.max_num_steps)
                              : options.max_num_steps;
    max_steps_per_call_ = per_call;
    if (flag == ARK_SUCCESS) flag = ERKStepSetMaxNumSteps(mem, per_call);
    if (flag == ARK_SUCCESS && options.max_step_s > 0) flag = ERKStepSetMaxStep(mem, options.max_step_s);
    // Where the right-hand side jumps (|x|^(alpha-1) at x = 0, docs/accuracy.md; a switching plant)
    // the
    // step must shrink by orders of magnitude to pass; ARKODE's default of 7 failures (each
    // shrinking the step at most 0.3x) ends the run before it does. CVODE's 7 suffice there
    // because it also drops to order 1.
    if (flag == ARK_SUCCESS) flag = ERKStepSetMaxErrTestFails(mem, kErkMaxErrorTestFailures);
    // ARKODE returns the state at a stop time through its interpolant: a step towards a stop is
    // clipped to end 4 rounding units short of it (arkode.c), and ERKStepEvolve then evaluates
    // the interpolant at the stop. Its default Hermite degree for this table (4) costs one
    // right-hand side per evaluation, 1 of the 8 per hold sample. So far past the step's end
    // every degree returns the step's end state to rounding, so where no output point lies
    // between stops the cubic (no extra right-hand side) is used: measured with both laws on the
    // hydraulic runs (holds of 1 and 0.5 ms, published and tuned gains) and the robot under a
    // 1 ms hold, trajectories and RMSEs are the same bit for bit with 7 right-hand sides per
    // sample (and tests/sim/simulate_test.cc).
    if (flag == ARK_SUCCESS && OutputsAtStops(options)) flag = ERKStepSetInterpolantDegree(mem, 3);
    return flag;
  }
  int Advance(double tout, N_Vector y, double* t_returned) override {
    return ERKStepEvolve(mem_.get(), tout, y, t_returned, ARK_NORMAL);
  }
  int Step(double tout, N_Vector y, double* t_returned) override {
    return ERKStepEvolve(mem_.get(), tout, y, t_returned, ARK_ONE_STEP);
  }
  long MaxStepsPerCall() const override { return max_steps_per_call_; }
  int Interpolate(double t, N_Vector y) override { return ERKStepGetDky(mem_.get(), t, 0, y); }
  double CurrentTime() override {
    double t = 0;
    ERKStepGetCurrentTime(mem_.get(), &t);
    return t;
  }
  int SetStopTime(double t) override { return ERKStepSetStopTime(mem_.get(), t); }
  int Restart(double t, N_Vector y, bool held_input_only) override {
    // The step the controller would take next (not the last one, which the stop time clipped);
    // 0 lets ARKODE estimate it where the plant switched.
    double h = 0;
    if (!held_input_only || ERKStepGetCurrentStep(mem_.get(), &h) != ARK_SUCCESS || !(h > 0)) {
      h = 0;
    }
    ERKStepSetInitStep(mem_.get(), h);
    steps_at_restart_ = TotalSteps();
    return ERKStepReset(mem_.get(), t, y);
  }
  long Steps() override { return TotalSteps() - steps_at_restart_; }
  void AddStats(SimulationStats* stats) override {
    void* mem = mem_.get();
    long steps = 0, rhs = 0, fails = 0;
    ERKStepGetNumSteps(mem, &steps);
    ERKStepGetNumRhsEvals(mem, &rhs);
    ERKStepGetNumErrTestFails(mem, &fails);
    stats->steps += steps - added_.steps;
    stats->rhs_evals += rhs - added_.rhs_evals;
    stats->error_test_failures += fails - added_.error_test_failures;
    added_.steps = steps;
    added_.rhs_evals = rhs;
    added_.error_test_failures = fails;
  }
  std::string FlagName(int flag) override {
    return OwnedName(ERKStepGetReturnFlagName(flag), "ARK_UNKNOWN");
  }

 private:
  long TotalSteps() {
    long steps = 0;
    ERKStepGetNumSteps(mem_.get(), &steps);
    return steps;
  }
  ErkPtr mem_;
  long max_steps_per_call_ = 0;
  long steps_at_restart_ = 0;
  SimulationStats added_;  // the counters AddStats has already added
};

std::string_view ControlStatusText(ControlStatus status) {
  return status == ControlStatus::kSingularLaw
             ? "the control law is singular (non-finite nu)"
             : "the nominal inverse u = b^-1 (nu - f) is singular or non-finite";
}

// ---- Output sinks ----------------------------------------------------------------------------
// Stores every signal of the output grid (Simulate without a sink of the caller's).
class TrajectorySink final : public OutputSink {
 public:
  TrajectorySink(long rows, int num_states, int channels, int order)
      : num_states_(num_states), channels_(channels), order_(order) {
    traj_.time.resize(rows);
    traj_.states.resize(rows, num_states);
    traj_.reference.resize(rows, channels);
    traj_.errors.resize(rows, channels * order);
    traj_.inputs.resize(rows, channels);
    traj_.commands.resize(rows, channels);
    traj_.command_min.resize(rows, channels);
    traj_.command_max.resize(rows, channels);
    traj_.sliding.resize(rows, channels);
  }
  bool ReadsLaw() const override { return true; }
  void Record(const OutputSample& s) override {
    using Row = Eigen::Map<const Eigen::RowVectorXd>;
    traj_.time[row_] = s.t;
    traj_.states.row(row_) = Row(s.states, num_states_);
    traj_.reference.row(row_) = Row(s.reference, channels_);
    traj_.errors.row(row_) = Row(s.errors, channels_ * order_);
    traj_.inputs.row(row_) = Row(s.inputs, channels_);
    traj_.commands.row(row_) = Row(s.commands, channels_);
    traj_.command_min.row(row_) = traj_.commands.row(row_);
    traj_.command_max.row(row_) = traj_.commands.row(row_);
    traj_.sliding.row(row_) = Row(s.sliding, channels_);
    ++row_;
  }
  void RecordBetween(const BetweenSample& s) override {
    SMCTUNE_CHECK(row_ > 0);
    for (int c = 0; c < channels_; ++c) {
      traj_.command_min(row_ - 1, c) = std::min(traj_.command_min(row_ - 1, c), s.commands[c]);
      traj_.command_max(row_ - 1, c) = std::max(traj_.command_max(row_ - 1, c), s.commands[c]);
    }
  }
  // The rows that were filled.
  Trajectory Take() {
    traj_.time.conservativeResize(row_);
    traj_.states.conservativeResize(row_, Eigen::NoChange);
    traj_.reference.conservativeResize(row_, Eigen::NoChange);
    traj_.errors.conservativeResize(row_, Eigen::NoChange);
    traj_.inputs.conservativeResize(row_, Eigen::NoChange);
    traj_.commands.conservativeResize(row_, Eigen::NoChange);
    traj_.command_min.conservativeResize(row_, Eigen::NoChange);
    traj_.command_max.conservativeResize(row_, Eigen::NoChange);
    traj_.sliding.conservativeResize(row_, Eigen::NoChange);
    return std::move(traj_);
  }

 private:
  int num_states_, channels_, order_;
  Trajectory traj_;
  long row_ = 0;
};

// Sends a stored trajectory to a sink, sample by sample, as the run that made it would have; the
// extremes of the command between two samples as two between samples at the first one's time.
void Replay(const Trajectory& traj, OutputSink& sink) {
  Eigen::RowVectorXd states, reference, errors, inputs, commands, sliding, extreme;
  const bool law = sink.ReadsLaw();
  for (Eigen::Index k = 0; k < traj.num_samples(); ++k) {
    states = traj.states.row(k);
    reference = traj.reference.row(k);
    errors = traj.errors.row(k);
    inputs = traj.inputs.row(k);
    commands = traj.commands.row(k);
    sliding = traj.sliding.row(k);
    OutputSample s;
    s.t = traj.time[k];
    s.states = states.data();
    s.reference = reference.data();
    s.errors = errors.data();
    if (law) {
      s.inputs = inputs.data();
      s.commands = commands.data();
      s.sliding = sliding.data();
    }
    sink.Record(s);
    if (!law) continue;
    for (const Eigen::MatrixXd* m : {&traj.command_min, &traj.command_max}) {
      if (m->row(k) == traj.commands.row(k)) continue;
      extreme = m->row(k);
      sink.RecordBetween({traj.time[k], extreme.data()});
    }
  }
}

// The simulation proper; a class only to share state between the loop's small steps.
class Run {
 public:
  Run(const Plant& truth, const Plant& nominal, const Controller& controller, const Gains& gains,
      const Scenario& scenario, const SimulationOptions& options, OutputSink& sink)
      : truth_(truth),
        scenario_(scenario),
        options_(options),
        sink_(sink),
        loop_(truth, nominal, controller, gains, *scenario.reference,
              controller.commands_input() ? InputDirections(nominal, scenario.x0)
                                          : Eigen::VectorXd()) {}

  SimulationResult Execute();

 private:
  bool Setup();
  bool SwitchToBdf(double t, double stop);
  int AdvanceByStep(double target, double* t_returned);
  bool StepEnd(double t, const double* y);
  void FlushBetween(double t);
  bool Record(double t, const double* y);
  bool Sample(double t, const double* y);
  bool CheckState(double t, const double* y);
  void Fail(SimulationStatus status, double t, const std::string& message);
  void FailFromFlag(int flag, double t);
  double NextEvent(double t) const;

  const Plant& truth_;
  const Scenario& scenario_;
  const SimulationOptions& options_;
  OutputSink& sink_;
  ClosedLoop loop_;
  SimulationResult result_;
  RhsData data_;
  ContextPtr context_;
  VectorPtr y_;
  VectorPtr abs_tol_;
  std::unique_ptr<Integrator> integrator_;
  bool erk_ = false;  // integrator_ is ERK (before any switch to BDF)
  // Continuous control and a sink that reads the law: the integrator goes one step at a time
  // and the law is evaluated at every accepted step's end (AdvanceByStep).
  bool step_by_step_ = false;
  // A step end past the output sample the last AdvanceByStep returned at, sent before the next
  // Record (FlushBetween).
  bool between_pending_ = false;
  double between_t_ = 0;
  Eigen::VectorXd between_command_;
  // An AdvanceByStep whose last step ended at the stop time before its target: the next one
  // returns the stop time's state without stepping.
  bool stop_reached_ = false;
  double stop_t_ = 0;
  Eigen::VectorXd u_held_, u_row_, command_held_, reference_row_, scales_;
  std::vector<double> switching_times_;  // plant discontinuities inside (0, T), sorted
  std::size_t next_switch_ = 0;
  long next_sample_ = 1;                  // index k of the next sample time k * h
  double last_recorded_t_ = 0;
  double time_eps_ = 0;
};

void Run::Fail(SimulationStatus status, double t, const std::string& message) {
  result_.status = status;
  result_.t_reached = t;
  result_.message = std::string(ToString(status)) + " at t = " + FormatNumber(t) + " s: " + message;
}

void Run::FailFromFlag(int flag, double t) {
  result_.cvode_flag = integrator_ ? integrator_->FlagName(flag) : std::to_string(flag);
  if (!data_.exception.empty()) {
    Fail(SimulationStatus::kSolverFailure, data_.failure_time,
         "the model's right-hand side threw: " + data_.exception);
  } else if (data_.control_status != ControlStatus::kOk) {
    Fail(SimulationStatus::kSingularControl, data_.failure_time,
         std::string(ControlStatusText(data_.control_status)));
  } else if (data_.non_finite) {
    Fail(SimulationStatus::kNonFiniteState, data_.failure_time,
         "the right-hand side is not finite (" + result_.cvode_flag + ")");
  } else if (flag == CV_TOO_MUCH_WORK) {
    Fail(SimulationStatus::kTooMuchWork, t,
         "more than simulation.max_num_steps = " + std::to_string(options_.max_num_steps) +
             " steps (" + result_.cvode_flag + ")");
  } else {
    Fail(SimulationStatus::kSolverFailure, t, result_.cvode_flag + ": " + data_.cvode_message);
  }
}

bool Run::CheckState(double t, const double* y) {
  const PlantShape& shape = truth_.shape();
  for (int i = 0; i < loop_.num_plant_states(); ++i) {
    const double lower = shape.state_limit_lower[i], upper = shape.state_limit_upper[i];
    if (y[i] < lower || y[i] > upper) {
      const auto& s = shape.states[static_cast<std::size_t>(i)];
      Fail(SimulationStatus::kStateLimit, t,
           s.name + " = " + FormatNumber(y[i]) + " " + s.unit + " left its limits [" +
               FormatNumber(lower) + ", " + FormatNumber(upper) + "] " + s.unit + " at t = " +
               FormatNumber(t) + " s (the plant's failure region)");
      return false;
    }
  }
  for (int i = 0; i < loop_.num_states(); ++i) {
    if (!std::isfinite(y[i])) {
      Fail(SimulationStatus::kNonFiniteState, t, "state " + std::to_string(i) + " is not finite");
      return false;
    }
    if (std::abs(y[i]) > options_.divergence_bound * scales_[i]) {
      Fail(SimulationStatus::kDiverged, t,
           "|y[" + std::to_string(i) + "]| = " + FormatNumber(std::abs(y[i])) +
               " > simulation.divergence_bound * scale = " +
               FormatNumber(options_.divergence_bound * scales_[i]));
      return false;
    }
  }
  return true;
}

bool Run::Sample(double t, const double* y) {
  const ControlStatus status = loop_.CalcControl(t, y, u_held_.data());
  command_held_ = loop_.command();
  ++result_.stats.control_samples;
  if (status != ControlStatus::kOk) {
    Fail(SimulationStatus::kSingularControl, t, std::string(ControlStatusText(status)));
    return false;
  }
  return true;
}

// The steps, the interpolation and the flags of Integrator::Advance: CVODE and ARKODE take the
// same steps in their one-step mode, Advance returns the interpolant at tout once a step has
// passed it, and fails with too-much-work after MaxStepsPerCall steps that did not reach it, with
// the state at the last step's end (tests/sim/simulate_test.cc compares the two bit for bit).
int Run::AdvanceByStep(double target, double* t_returned) {
  if (stop_reached_) {
    const bool at_stop = target >= stop_t_;
    *t_returned = at_stop ? stop_t_ : target;
    if (at_stop) stop_reached_ = false;
    const int flag = integrator_->Interpolate(*t_returned, y_.get());
    return flag < 0 ? flag : at_stop ? CV_TSTOP_RETURN : CV_SUCCESS;
  }
  const double* y = N_VGetArrayPointer(y_.get());
  for (long steps = 0;; ++steps) {
    if (steps >= integrator_->MaxStepsPerCall()) return CV_TOO_MUCH_WORK;
    const int flag = integrator_->Step(target, y_.get(), t_returned);
    if (flag < 0) return flag;
    const double t_end = *t_returned;
    if (t_end < target) {  // a step inside the output interval
      if (!StepEnd(t_end, y)) return CV_SUCCESS;  // the failure is result_'s
      continue;
    }
    if (flag == CV_TSTOP_RETURN && t_end > target) {
      stop_reached_ = true;
      stop_t_ = t_end;
    }
    if (!StepEnd(t_end, y)) return CV_SUCCESS;
    if (t_end == target) return flag;  // an output sample or event on the step's end
    // The step end stays pending until the output samples before it are recorded.
    *t_returned = target;
    const int interpolated = integrator_->Interpolate(target, y_.get());
    return interpolated < 0 ? interpolated : CV_SUCCESS;
  }
}

// The law at an accepted step's end, for the sink: sent at once, or kept (between_pending_)
// where the step passed the output sample it was taken towards.
bool Run::StepEnd(double t, const double* y) {
  if (between_pending_) sink_.RecordBetween({between_t_, between_command_.data()});
  const ControlStatus status = loop_.CalcControl(t, y, u_row_.data());
  if (status != ControlStatus::kOk) {
    Fail(SimulationStatus::kSingularControl, t, std::string(ControlStatusText(status)));
    return false;
  }
  between_command_ = loop_.command();
  between_t_ = t;
  between_pending_ = true;
  return true;
}

// Before the output sample at t: sends the pending step end if it lies before t, drops it if it
// is that sample's point, and keeps it if it lies after t (a step past several output samples).
void Run::FlushBetween(double t) {
  if (!between_pending_ || between_t_ > t + time_eps_) return;
  between_pending_ = false;
  if (between_t_ < t - time_eps_) sink_.RecordBetween({between_t_, between_command_.data()});
}

bool Run::Record(double t, const double* y) {
  FlushBetween(t);
  if (!CheckState(t, y)) return false;
  OutputSample sample;
  if (sink_.ReadsLaw()) {
    const bool continuous = options_.control_period_s == 0;
    // Under a hold the applied input is u_held_; only the law's diagnostics are needed here (at
    // a sample time the loop keeps those the sample has just evaluated at this (t, y)).
    const ControlStatus status =
        continuous ? loop_.CalcControl(t, y, u_row_.data()) : loop_.EvaluateLaw(t, y);
    if (continuous && status != ControlStatus::kOk) {
      Fail(SimulationStatus::kSingularControl, t, std::string(ControlStatusText(status)));
      return false;
    }
    sample.inputs = continuous ? u_row_.data() : u_held_.data();
    sample.commands = continuous ? loop_.command().data() : command_held_.data();
    sample.sliding = loop_.sliding().data();
  } else {
    loop_.EvaluateErrors(t, y);
  }
  const int n = loop_.order();
  for (int i = 0; i < loop_.num_channels(); ++i) reference_row_[i] = loop_.reference()[i * (n + 1)];
  sample.t = t;
  sample.states = y;
  sample.reference = reference_row_.data();
  sample.errors = loop_.errors().data();
  sink_.Record(sample);
  last_recorded_t_ = t;
  if (t < scenario_.horizon_s - time_eps_ && !sink_.Wanted(t)) {  // the last row ends it anyway
    Fail(SimulationStatus::kAbandoned, t, "the caller wanted no more of the run");
    return false;
  }
  return true;
}

double Run::NextEvent(double t) const {
  double next = scenario_.horizon_s;
  if (next_switch_ < switching_times_.size()) next = std::min(next, switching_times_[next_switch_]);
  if (options_.control_period_s > 0) {
    next = std::min(next, static_cast<double>(next_sample_) * options_.control_period_s);
  }
  SMCTUNE_CHECK(next > t);
  return next;
}

bool Run::Setup() {
  const int n = loop_.num_states();
  data_.loop = &loop_;
  data_.size = n;
  SUNContext raw_context = nullptr;
  if (SUNContext_Create(nullptr, &raw_context) != 0) {
    Fail(SimulationStatus::kSolverFailure, 0, "SUNContext_Create failed");
    return false;
  }
  context_.reset(raw_context);
  y_.reset(N_VNew_Serial(n, context_.get()));
  abs_tol_.reset(N_VNew_Serial(n, context_.get()));
  // Fused vector kernels (off by default for serial vectors): CVODE's vectors are cloned from y,
  // and the interpolation at each output point is one linear combination of the Nordsieck array.
  // Its linear combination, scaling, linear sum and norm are smctune's kernels, the serial ones'
  // arithmetic without their overheads on these short vectors (the integrators' clones copy the
  // operation table).
  if (y_) {
    N_VEnableFusedOps_Serial(y_.get(), SUNTRUE);
    y_->ops->nvlinearcombination = LinearCombination;
    y_->ops->nvscale = Scale;
    y_->ops->nvlinearsum = LinearSum;
    y_->ops->nvwrmsnorm = WrmsNorm;
  }
  if (!y_ || !abs_tol_) {
    Fail(SimulationStatus::kSolverFailure, 0, "SUNDIALS vector allocation failed");
    return false;
  }
  Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(y_.get()), n) = loop_.InitialState(scenario_.x0);
  scales_ = Eigen::VectorXd::Ones(n);
  scales_.head(loop_.num_plant_states()) = truth_.shape().state_scales;
  Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(abs_tol_.get()), n) = options_.abs_tol * scales_;

  int flag = CV_SUCCESS;
  if (options_.method == IntegrationMethod::kErk) {
    auto erk = std::make_unique<ErkIntegrator>();
    flag = erk->Create(context_.get(), y_.get(), abs_tol_.get(), &data_, options_);
    integrator_ = std::move(erk);
    erk_ = true;
  } else {
    auto cvode = std::make_unique<CvodeIntegrator>();
    flag = cvode->Create(options_.method == IntegrationMethod::kBdf, context_.get(), y_.get(),
                         abs_tol_.get(), &data_, options_, 0.0);
    integrator_ = std::move(cvode);
  }
  if (flag != CV_SUCCESS) {
    FailFromFlag(flag, 0);
    return false;
  }
  return true;
}

// The rest of the run with BDF, from y_ at t (ERK's last accepted step), towards `stop`.
bool Run::SwitchToBdf(double t, double stop) {
  integrator_->AddStats(&result_.stats);
  data_.non_finite = false;  // ERK's call ended on its step count, not on a non-finite state
  data_.cvode_message.clear();
  result_.stats.bdf_from_s = t;
  stop_reached_ = false;
  // BDF's per-call limit is what is left of the run's (the loop checks the total after each call).
  SimulationOptions rest = options_;
  rest.max_num_steps = options_.max_num_steps - result_.stats.steps;
  auto bdf = std::make_unique<CvodeIntegrator>();
  int flag = bdf->Create(true, context_.get(), y_.get(), abs_tol_.get(), &data_, rest, t);
  integrator_ = std::move(bdf);
  erk_ = false;
  if (flag == CV_SUCCESS) flag = integrator_->SetStopTime(stop);
  if (flag != CV_SUCCESS) {
    Fail(SimulationStatus::kSolverFailure, t,
         "the switch to BDF failed (" + integrator_->FlagName(flag) + "): " + data_.cvode_message);
    return false;
  }
  return true;
}

// Long (about 100 lines): the CVODE driving loop (hold samples, stop times, restarts, output
// grid, status mapping) reads best as one sequence; its helpers are the members above.
SimulationResult Run::Execute() {
  const auto start = std::chrono::steady_clock::now();
  const double horizon = scenario_.horizon_s;
  const double dt = options_.output_interval_s;
  const long last_row = OutputRows(horizon, options_) - 1;
  time_eps_ = 1e-10 * std::max(1.0, horizon);
  for (double ts : truth_.DiscontinuityTimes()) {
    if (ts > time_eps_ && ts < horizon - time_eps_) switching_times_.push_back(ts);
  }
  std::sort(switching_times_.begin(), switching_times_.end());

  const int channels = loop_.num_channels();
  reference_row_ = Eigen::VectorXd::Zero(channels);
  u_held_ = Eigen::VectorXd::Zero(channels);
  command_held_ = Eigen::VectorXd::Zero(channels);
  u_row_ = Eigen::VectorXd::Zero(channels);
  const bool sampled = options_.control_period_s > 0;
  data_.u_held = sampled ? u_held_.data() : nullptr;
  step_by_step_ = !sampled && sink_.ReadsLaw();

  bool ok = Setup();
  double* y = ok ? N_VGetArrayPointer(y_.get()) : nullptr;
  if (ok && sampled) ok = Sample(0.0, y);
  if (ok) ok = Record(0.0, y);
  double segment_end = ok ? NextEvent(0.0) : 0.0;
  if (ok && integrator_->SetStopTime(segment_end) != CV_SUCCESS) ok = false;
  long next_row = 1;
  while (ok && next_row <= last_row) {
    const double t_out = static_cast<double>(next_row) * dt;
    const bool reaches_event = t_out >= segment_end - time_eps_;
    const double target = reaches_event ? segment_end : t_out;
    double t_returned = target;
    // Output points inside the step CVODE has already taken are interpolated directly, which
    // skips CVode's per-call bookkeeping (the robot has ~10 outputs per step).
    int flag = CV_SUCCESS;
    if (!reaches_event && t_out <= integrator_->CurrentTime()) {
      flag = integrator_->Interpolate(t_out, y_.get());  // no step: nothing to count
    } else {
      const long steps_before = integrator_->Steps();
      flag = step_by_step_ ? AdvanceByStep(target, &t_returned)
                           : integrator_->Advance(target, y_.get(), &t_returned);
      if (result_.status != SimulationStatus::kNotRun) break;  // failed at a step's end
      result_.stats.max_call_steps =
          std::max(result_.stats.max_call_steps, integrator_->Steps() - steps_before);
    }
    if (flag == CV_TOO_MUCH_WORK && erk_ && options_.stiff_switch_steps > 0 &&
        result_.stats.steps + integrator_->Steps() < options_.max_num_steps) {
      // ERK's per-call limit (stiff_switch_steps), not the run's: go on from t_returned with BDF.
      if (!SwitchToBdf(t_returned, segment_end)) break;
      continue;
    }
    if (flag < 0) {
      FailFromFlag(flag, t_returned);
      break;
    }
    data_.non_finite = false;
    if (result_.stats.steps + integrator_->Steps() > options_.max_num_steps) {
      FailFromFlag(CV_TOO_MUCH_WORK, t_returned);
      break;
    }
    if (!reaches_event) {
      ok = Record(t_out, y);
      ++next_row;
      continue;
    }
    // At a discontinuity: apply the events at this time, record, restart.
    const double t = segment_end;
    if (sampled && std::abs(t - next_sample_ * options_.control_period_s) <= time_eps_ &&
        t < horizon - time_eps_) {
      ok = Sample(t, y);
      ++next_sample_;
      // A sample off the output grid (a hold faster than it): its command is held until the next.
      if (ok && sink_.ReadsLaw() && std::abs(t_out - t) > time_eps_) {
        sink_.RecordBetween({t, command_held_.data()});
      }
    }
    bool plant_switched = false;
    while (next_switch_ < switching_times_.size() &&
           switching_times_[next_switch_] <= t + time_eps_) {
      ++next_switch_;
      plant_switched = true;
    }
    if (ok && std::abs(t_out - t) <= time_eps_) {
      ok = Record(t_out, y);
      ++next_row;
    }
    if (!ok || next_row > last_row || t >= horizon - time_eps_) break;
    integrator_->AddStats(&result_.stats);
    ++result_.stats.restarts;
    stop_reached_ = false;
    segment_end = NextEvent(t);
    if (integrator_->Restart(t, y_.get(), !plant_switched) != CV_SUCCESS ||
        integrator_->SetStopTime(segment_end) != CV_SUCCESS) {
      Fail(SimulationStatus::kSolverFailure, t, "restart failed: " + data_.cvode_message);
      ok = false;
    }
  }
  if (integrator_) integrator_->AddStats(&result_.stats);
  if (std::isfinite(result_.stats.bdf_from_s) && result_.status != SimulationStatus::kNotRun) {
    result_.message += " (BDF from t = " + FormatNumber(result_.stats.bdf_from_s) +
                       " s, where one ERK call took more than simulation.stiff_switch_steps = " +
                       std::to_string(options_.stiff_switch_steps) + " steps)";
  }
  if (result_.status == SimulationStatus::kNotRun && ok) {
    result_.status = SimulationStatus::kOk;
    result_.t_reached = last_recorded_t_;
    result_.message = "ok";
  }
  result_.stats.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return std::move(result_);
}

}  // namespace

double TrajectoryBytes(const Plant& plant, const Controller& controller, double horizon_s,
                       const SimulationOptions& options) {
  const double samples = std::floor(horizon_s / options.output_interval_s) + 1;
  const int channels = plant.num_channels(), n = plant.chain_order();
  // time, states, reference, errors, input, command and its two extremes, sliding variable
  const double columns = 1 + plant.num_states() + channels * controller.num_internal_states() +
                         channels + channels * n + 4 * plant.num_inputs() + channels;
  return samples * columns * sizeof(double);
}

double MemoryLimitBytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? 0.5 * static_cast<double>(pages) * static_cast<double>(page)
                               : 4.0 * 1024 * 1024 * 1024;  // unknown: 4 GiB
}

Violations FindMemoryViolations(const Plant& plant, const Controller& controller,
                                double horizon_s, const SimulationOptions& options, int copies,
                                const std::string& copies_why) {
  Violations v;
  const double one = TrajectoryBytes(plant, controller, horizon_s, options);
  const double bytes = one * copies;
  const double limit = MemoryLimitBytes();
  if (!(bytes <= limit)) {
    const double gib = 1024.0 * 1024 * 1024;
    const std::string what =
        copies == 1 ? "the trajectory would need " + FormatSignificant(bytes / gib, 3) + " GiB"
                    : std::to_string(copies) + " trajectories held at once (" + copies_why +
                          ") would need " + FormatSignificant(bytes / gib, 3) + " GiB (" +
                          FormatSignificant(one / gib, 3) + " GiB each)";
    v.AddMessage("scenario.horizon_s = " + FormatNumber(horizon_s) +
                 " with simulation.output_interval_s = " + FormatNumber(options.output_interval_s) +
                 " violates: " + what + ", more than the limit of " + FormatSignificant(limit / gib, 3) +
                 " GiB (half of this machine's memory); shorten the horizon or raise "
                 "simulation.output_interval_s");
  }
  return v;
}

long OutputRows(double horizon_s, const SimulationOptions& options) {
  return static_cast<long>(std::floor(horizon_s / options.output_interval_s + 1e-9)) + 1;
}

std::string_view ToString(SimulationStatus status) {
  switch (status) {
    case SimulationStatus::kOk: return "ok";
    case SimulationStatus::kDiverged: return "diverged";
    case SimulationStatus::kTooMuchWork: return "too_much_work";
    case SimulationStatus::kSolverFailure: return "solver_failure";
    case SimulationStatus::kNonFiniteState: return "non_finite_state";
    case SimulationStatus::kSingularControl: return "singular_control";
    case SimulationStatus::kStateLimit: return "state_limit";
    case SimulationStatus::kAbandoned: return "abandoned";
    case SimulationStatus::kNotRun: return "not_run";
  }
  return "unknown";
}

namespace {

void CheckArguments(const Plant& truth, const Plant& nominal, const Scenario& scenario,
                    const SimulationOptions& options) {
  SMCTUNE_CHECK(FindViolations(options, "simulation").empty());
  SMCTUNE_CHECK(scenario.reference != nullptr && scenario.horizon_s > 0);
  SMCTUNE_CHECK(scenario.x0.size() == truth.num_states());
  SMCTUNE_CHECK(truth.name() == nominal.name());
}

// The run ChooseMethod picks of two whole runs, with its reason.
SimulationResult Chosen(SimulationResult nonstiff, SimulationResult bdf) {
  const MethodChoice choice = ChooseMethod(nonstiff, bdf);
  SimulationResult& chosen = choice.method == IntegrationMethod::kBdf ? bdf : nonstiff;
  chosen.method_choice = choice.reason;
  return std::move(chosen);
}

}  // namespace

SimulationResult Simulate(const Plant& truth, const Plant& nominal, const Controller& controller,
                          const Gains& gains, const Scenario& scenario,
                          const SimulationOptions& options, OutputSink& sink) {
  CheckArguments(truth, nominal, scenario, options);
  if (options.method != IntegrationMethod::kAuto) {
    SimulationResult result =
        Run(truth, nominal, controller, gains, scenario, options, sink).Execute();
    result.method = options.method;
    return result;
  }
  SimulationResult chosen = Simulate(truth, nominal, controller, gains, scenario, options);
  Replay(chosen.trajectory, sink);
  chosen.trajectory = Trajectory();
  return chosen;
}

SimulationResult Simulate(const Plant& truth, const Plant& nominal, const Controller& controller,
                          const Gains& gains, const Scenario& scenario,
                          const SimulationOptions& options) {
  CheckArguments(truth, nominal, scenario, options);
  if (options.method != IntegrationMethod::kAuto) {
    TrajectorySink sink(OutputRows(scenario.horizon_s, options), truth.num_states() +
                            truth.num_channels() * controller.num_internal_states(),
                        truth.num_channels(), truth.chain_order());
    SimulationResult result =
        Run(truth, nominal, controller, gains, scenario, options, sink).Execute();
    result.trajectory = sink.Take();
    result.method = options.method;
    return result;
  }
  const double probe_s = AutoProbeHorizon(scenario.horizon_s, options);
  if (!(probe_s < scenario.horizon_s)) {
    return SimulateWithBothMethods(truth, nominal, controller, gains, scenario, options);
  }
  // Both candidates on the probe window, the chosen one over the whole horizon.
  Scenario probe = scenario;
  probe.horizon_s = probe_s;
  SimulationOptions with = options;
  with.method = NonStiffMethod(options);
  const SimulationResult nonstiff_probe = Simulate(truth, nominal, controller, gains, probe, with);
  with.method = IntegrationMethod::kBdf;
  const SimulationResult bdf_probe = Simulate(truth, nominal, controller, gains, probe, with);
  const MethodChoice choice = ChooseMethod(nonstiff_probe, bdf_probe);
  with.method = choice.method;
  SimulationResult chosen = Simulate(truth, nominal, controller, gains, scenario, with);
  if (chosen.ok()) {
    chosen.method_choice = choice.reason + " over the first " + FormatNumber(probe_s) + " s";
    return chosen;
  }
  // The probe's choice fails later in the run: the rule on two whole runs decides.
  with.method = choice.method == IntegrationMethod::kBdf ? NonStiffMethod(options)
                                                          : IntegrationMethod::kBdf;
  SimulationResult other = Simulate(truth, nominal, controller, gains, scenario, with);
  const bool bdf_first = choice.method == IntegrationMethod::kBdf;
  return Chosen(bdf_first ? std::move(other) : std::move(chosen),
                bdf_first ? std::move(chosen) : std::move(other));
}

SimulationResult SimulateWithBothMethods(const Plant& truth, const Plant& nominal,
                                         const Controller& controller, const Gains& gains,
                                         const Scenario& scenario,
                                         const SimulationOptions& options) {
  CheckArguments(truth, nominal, scenario, options);
  SimulationOptions with = options;
  with.method = NonStiffMethod(options);
  SimulationResult nonstiff = Simulate(truth, nominal, controller, gains, scenario, with);
  with.method = IntegrationMethod::kBdf;
  SimulationResult bdf = Simulate(truth, nominal, controller, gains, scenario, with);
  return Chosen(std::move(nonstiff), std::move(bdf));
}

double AutoProbeHorizon(double horizon_s, const SimulationOptions& options) {
  const double intervals =
      std::max(1.0, std::floor(kAutoProbeFraction * horizon_s / options.output_interval_s));
  return std::min(horizon_s, intervals * options.output_interval_s);
}

IntegrationMethod NonStiffMethod(const SimulationOptions& options) {
  return options.control_period_s > 0 ? IntegrationMethod::kErk : IntegrationMethod::kAdams;
}

MethodChoice ChooseMethod(const SimulationResult& nonstiff, const SimulationResult& bdf) {
  MethodChoice c;
  c.nonstiff_rhs = nonstiff.stats.total_rhs_evals();
  c.bdf_rhs = bdf.stats.total_rhs_evals();
  const std::string name(ToString(nonstiff.method));
  const auto outcome = [](const SimulationResult& r, long rhs) {
    return r.ok() ? std::to_string(rhs) + " right-hand sides" : std::string(ToString(r.status));
  };
  std::string why;
  if (!nonstiff.ok() && bdf.ok()) {
    c.method = IntegrationMethod::kBdf;
    why = name + " fails";
  } else if (std::isfinite(nonstiff.stats.bdf_from_s) && bdf.ok()) {
    // Most of that run was BDF's already (simulation.stiff_switch_steps).
    c.method = IntegrationMethod::kBdf;
    why = "stiff: " + name + " handed over to BDF at t = " + FormatNumber(nonstiff.stats.bdf_from_s) +
          " s";
  } else if (nonstiff.ok() && bdf.ok() && kStiffnessRatio * static_cast<double>(c.bdf_rhs) <
                                              static_cast<double>(c.nonstiff_rhs)) {
    c.method = IntegrationMethod::kBdf;
    why = "stiff: BDF needs less than 1/" + FormatNumber(kStiffnessRatio) + " of " + name +
          "'s work";
  } else {
    c.method = nonstiff.method;
    why = nonstiff.ok() ? "not stiff" : "both fail";
  }
  c.reason = std::string(ToString(c.method)) + " (simulation.method = auto, " + why + ": " + name +
             " " + outcome(nonstiff, c.nonstiff_rhs) + ", BDF " + outcome(bdf, c.bdf_rhs) + ")";
  return c;
}

std::string SundialsVersion() {
  char version[64];
  SUNDIALSGetVersion(version, sizeof(version));
  return std::string("SUNDIALS ") + version;
}

}  // namespace smctune
