// The CVODE driver against a closed-form solution, and its failure statuses.

#include "smctune/sim/simulate.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "smctune/config/run_config.h"
#include "smctune/objective/metrics.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// y'' = -w^2 y + u (chain order 2, y = x1); the nominal inverse is u = nu + w^2 y.
// Failure modes for the status tests.
class Oscillator final : public Plant {
 public:
  enum class Mode { kNormal, kNanAfterOneSecond, kBlowUp, kThrowAfterOneSecond };
  explicit Oscillator(Mode mode = Mode::kNormal) : Plant(Shape()), mode_(mode) {}
  std::string_view name() const override { return "oscillator"; }

 private:
  static PlantShape Shape() {
    PlantShape s;
    s.states = {{"y", "m"}, {"dy", "m/s"}};
    s.inputs = {{"u", "m/s^2"}};
    s.outputs = {{"y", "m"}};
    s.state_scales = Eigen::VectorXd::Ones(2);
    s.input_lower = Eigen::VectorXd::Constant(1, -HUGE_VAL);
    s.input_upper = Eigen::VectorXd::Constant(1, HUGE_VAL);
    return s;
  }
  void DoCalcDerivatives(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                         const Eigen::Ref<const Eigen::VectorXd>& u,
                         Eigen::Ref<Eigen::VectorXd> xdot) const override {
    xdot[0] = x[1];
    xdot[1] = mode_ == Mode::kBlowUp ? x[1] * x[1] : -kOmega2 * x[0] + u[0];
    if (mode_ == Mode::kNanAfterOneSecond && t > 1.0) xdot[1] = std::nan("");
    if (mode_ == Mode::kThrowAfterOneSecond && t > 1.0) throw std::runtime_error("model exploded");
  }
  void DoCalcChainState(double, const Eigen::Ref<const Eigen::VectorXd>& x,
                        Eigen::Ref<Eigen::VectorXd> chain) const override {
    chain = x;
  }
  bool DoCalcInput(double, const Eigen::Ref<const Eigen::VectorXd>& x,
                   const Eigen::Ref<const Eigen::VectorXd>&,
                   const Eigen::Ref<const Eigen::VectorXd>& nu,
                   Eigen::Ref<Eigen::VectorXd> u) const override {
    u[0] = nu[0] + kOmega2 * x[0];
    return true;
  }
  static constexpr double kOmega2 = 9.0;
  Mode mode_;
};

// nu = y_d'' - k1 e' - k0 e: with y_d = 0 the loop is y'' + k1 y' + k0 y = 0.
class PdLaw final : public Controller {
 public:
  std::string_view name() const override { return "pd"; }
  int order() const override { return 2; }
  const std::vector<GainSpec>& gain_specs() const override { return specs_; }
  int num_internal_states() const override { return 0; }
  int sliding_time_exponent() const override { return 0; }
  using Controller::CalcLaw;
  LawOutput CalcLaw(const LawPoint& p, const double* g, double*) const override {
    return {p.yd[2] - g[1] * p.e[1] - g[0] * p.e[0], p.e[0]};
  }

 private:
  std::vector<GainSpec> specs_ = {{"k0", "1/s^2"}, {"k1", "1/s"}};
};

struct Fixture {
  explicit Fixture(Oscillator::Mode mode = Oscillator::Mode::kNormal) : truth(mode), nominal(mode) {
    gains.resize(2);
    gains << 4.0, 0.4;  // omega_n = 2 rad/s, zeta = 0.1
    scenario.name = "decay";
    scenario.x0 = Eigen::Vector2d(1.0, 0.5);
    scenario.horizon_s = 10;
    scenario.reference = std::make_shared<SinusoidReference>(std::vector<Sinusoid>{{}});
  }
  SimulationResult Run(const SimulationOptions& options) const {
    return Simulate(truth, nominal, law, gains, scenario, options);
  }
  Oscillator truth, nominal;
  PdLaw law;
  Gains gains;
  Scenario scenario;
};

double ExactDecay(double t) {
  const double zeta = 0.1, wn = 2.0, wd = wn * std::sqrt(1 - zeta * zeta);
  return std::exp(-zeta * wn * t) * (std::cos(wd * t) + (zeta * wn + 0.5) / wd * std::sin(wd * t));
}

double MaxError(const SimulationResult& r) {
  double worst = 0;
  for (Eigen::Index k = 0; k < r.trajectory.num_samples(); ++k) {
    worst = std::max(worst, std::abs(r.trajectory.states(k, 0) - ExactDecay(r.trajectory.time[k])));
  }
  return worst;
}

// CVODE controls the local error to rel_tol |y| + abs_tol; for this stable loop over 10 s
// (about 3 time constants 1/(zeta wn) = 5 s) the global error stays within 1000 (rel_tol +
// abs_tol), and it must shrink as the tolerances do.
TEST(Simulate, MatchesTheClosedFormSolutionForEveryMethod) {
  const Fixture f;
  for (IntegrationMethod method :
       {IntegrationMethod::kAdams, IntegrationMethod::kBdf, IntegrationMethod::kErk}) {
    SimulationOptions loose, tight;
    loose.method = tight.method = method;
    loose.rel_tol = 1e-6;
    loose.abs_tol = 1e-8;
    tight.rel_tol = 1e-10;
    tight.abs_tol = 1e-12;
    const auto a = f.Run(loose), b = f.Run(tight);
    ASSERT_TRUE(a.ok() && b.ok()) << a.message << b.message;
    EXPECT_LE(MaxError(a), 1e3 * (loose.rel_tol + loose.abs_tol)) << ToString(method);
    EXPECT_LE(MaxError(b), 1e3 * (tight.rel_tol + tight.abs_tol)) << ToString(method);
    EXPECT_LT(MaxError(b), MaxError(a));
  }
}

// simulation.method = auto, the rule alone: the non-stiff method unless it fails where BDF
// succeeds or BDF needs fewer than 1 / kStiffnessRatio of its right-hand sides.
TEST(ChooseMethod, NonStiffUnlessItFailsOrBdfIsMuchCheaper) {
  const auto run = [](SimulationStatus status, long rhs, long jacobian_rhs,
                      IntegrationMethod method = IntegrationMethod::kAdams) {
    SimulationResult r;
    r.method = method;
    r.status = status;
    r.stats.rhs_evals = rhs;
    r.stats.jacobian_rhs_evals = jacobian_rhs;
    return r;
  };
  const auto ok = SimulationStatus::kOk, failed = SimulationStatus::kTooMuchWork;
  EXPECT_EQ(ChooseMethod(run(ok, 3000, 0), run(ok, 900, 100)).method, IntegrationMethod::kAdams);
  EXPECT_EQ(ChooseMethod(run(ok, 3001, 0), run(ok, 900, 100)).method, IntegrationMethod::kBdf);
  EXPECT_EQ(ChooseMethod(run(failed, 10, 0), run(ok, 900, 100)).method, IntegrationMethod::kBdf);
  EXPECT_EQ(ChooseMethod(run(ok, 1e6, 0), run(failed, 9, 1)).method, IntegrationMethod::kAdams);
  EXPECT_EQ(ChooseMethod(run(failed, 1, 0), run(failed, 1, 0)).method, IntegrationMethod::kAdams);
  const MethodChoice c = ChooseMethod(run(ok, 30000, 0), run(ok, 900, 100));
  EXPECT_EQ(c.nonstiff_rhs, 30000);
  EXPECT_EQ(c.bdf_rhs, 1000);
  EXPECT_THAT(c.reason, HasSubstr("bdf (simulation.method = auto, stiff"));
  EXPECT_THAT(c.reason, HasSubstr("adams 30000 right-hand sides, BDF 1000 right-hand sides"));
  const auto erk = IntegrationMethod::kErk, bdf = IntegrationMethod::kBdf;
  EXPECT_EQ(ChooseMethod(run(ok, 3000, 0, erk), run(ok, 900, 100, bdf)).method, erk);
  EXPECT_THAT(ChooseMethod(run(failed, 10, 0, erk), run(ok, 900, 100, bdf)).reason,
              HasSubstr("bdf (simulation.method = auto, erk fails"));
  // An ERK run that handed over to BDF was stiff, however few right-hand sides it took.
  SimulationResult switched = run(ok, 2000, 0, erk);
  switched.stats.bdf_from_s = 0.25;
  EXPECT_EQ(ChooseMethod(switched, run(ok, 900, 100, bdf)).method, bdf);
  EXPECT_THAT(ChooseMethod(switched, run(ok, 900, 100, bdf)).reason,
              HasSubstr("stiff: erk handed over to BDF at t = 0.25 s"));
  EXPECT_EQ(ChooseMethod(switched, run(failed, 9, 1, bdf)).method, erk);
}

// The non-stiff candidate: ERK under a zero-order hold, Adams under continuous control.
TEST(ChooseMethod, NonStiffCandidateIsErkUnderAHoldAndAdamsOtherwise) {
  SimulationOptions o;
  EXPECT_EQ(NonStiffMethod(o), IntegrationMethod::kAdams);
  o.control_period_s = 1e-3;
  EXPECT_EQ(NonStiffMethod(o), IntegrationMethod::kErk);
}

// A stiff 3rd-order plant file: a triple integrator behind an unmodelled 0.1 ms actuator lag
// (eigenvalue -1e4 1/s, five decades faster than the loop), under continuous control. Adams
// must keep its step near the lag's stability limit; BDF need not. Auto picks BDF, and its
// RMSEs agree with Adams at 100x tighter tolerances within the accuracy guard's bound 1e-3
// (the default TuningOptions::accuracy_bound). On the robot auto picks Adams.
constexpr const char* kStiffPlant = R"(
[plant]
name = lagged_triple_integrator
summary = triple integrator behind a 0.1 ms actuator lag (stiff test plant)
order = 3
[states]
names = x v a w
units = m m/s m/s^2 m/s^3
scales = 1 1 1 1
lower = -1 -1 -1 -10
upper = 1 1 1 10
[inputs]
names = u
units = m/s^3
[outputs]
names = x
units = m
[parameters]
tau = 1e-4 s positive
[dynamics]
x = v
v = a
a = w
w = (u - w)/tau
[chain]
x.0 = x
x.1 = v
x.2 = a
[control]
f.x = 0
b.x.u = 1
[scenario.tracking]
horizon_s = 5 s positive
[reference]
x.0 = 0.2*sin(t)
x.1 = 0.2*cos(t)
x.2 = -0.2*sin(t)
x.3 = -0.2*cos(t)
[initial]
x = 0.1
v = 0
a = 0
w = 0
[preset.intsmc]
c1 = 2
c2 = 4
c3 = 1.5
alpha1 = 1.001
lambda = 3
K = 5
)";

TEST(Simulate, AutoPicksBdfOnAStiffPlantFileAndAdamsOnTheRobot) {
  const std::string dir = test::FreshOutputDir("stiff_plant_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/stiff.plant.ini") << kStiffPlant;
  std::ofstream(dir + "/stiff.ini") << "[plant]\nfile = stiff.plant.ini\n[controller]\n"
                                       "name = intsmc\n[scenario]\nname = tracking\n"
                                       "[simulation]\ncontrol_period_s = 0\n";
  const RunConfig stiff = LoadRunConfig(dir + "/stiff.ini", {"simulation.method=auto"});
  const SimulationResult chosen = test::SimulateRun(stiff);
  ASSERT_TRUE(chosen.ok()) << chosen.message;
  EXPECT_EQ(chosen.method, IntegrationMethod::kBdf) << chosen.method_choice;
  EXPECT_THAT(chosen.method_choice, HasSubstr("stiff"));
  const RunConfig reference = LoadRunConfig(
      dir + "/stiff.ini", {"simulation.method=adams", "simulation.rel_tol=1e-8",
                           "simulation.abs_tol=1e-10"});
  const SimulationResult tight = test::SimulateRun(reference);
  ASSERT_TRUE(tight.ok()) << tight.message;
  EXPECT_GT(tight.stats.total_rhs_evals(), 10 * chosen.stats.total_rhs_evals());
  for (const char* signal : {"e_x", "de_x", "dde_x"}) {
    const double a = test::ErrorRmse(stiff, chosen, signal, 0, 5);
    const double b = test::ErrorRmse(reference, tight, signal, 0, 5);
    EXPECT_LT(std::abs(a - b) / b, 1e-3) << signal << ": " << a << " vs " << b;
  }

  const RunConfig robot = test::PaperRun("robot_2dof", "intsmc", "tracking",
                                         {"simulation.method=auto"});
  const SimulationResult r = test::SimulateRun(robot);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.method, IntegrationMethod::kAdams) << r.method_choice;
  EXPECT_THAT(r.method_choice, HasSubstr("not stiff"));
}

// method = auto compares the two methods on a probe window and runs only the chosen one over
// the horizon: its run is the chosen method's, bit for bit, and its reason names the window.
// A run that fails after the window is decided on two whole runs.
TEST(Simulate, AutoProbesTheFirstTenthAndRunsTheChosenMethodOnce) {
  const Fixture f;
  SimulationOptions o;
  o.output_interval_s = 0.01;
  EXPECT_EQ(AutoProbeHorizon(10, o), 1.0);
  EXPECT_EQ(AutoProbeHorizon(0.005, o), 0.005);  // shorter than one interval: the horizon
  o.method = IntegrationMethod::kAuto;
  const auto chosen = f.Run(o);
  ASSERT_TRUE(chosen.ok()) << chosen.message;
  EXPECT_THAT(chosen.method_choice, HasSubstr("over the first 1 s"));
  o.method = chosen.method;
  const auto alone = f.Run(o);
  EXPECT_EQ(chosen.stats.steps, alone.stats.steps);
  EXPECT_EQ(chosen.stats.total_rhs_evals(), alone.stats.total_rhs_evals());
  for (Eigen::Index k = 0; k < alone.trajectory.num_samples(); ++k) {
    ASSERT_EQ(chosen.trajectory.states(k, 0), alone.trajectory.states(k, 0)) << k;
  }

  const Fixture late(Oscillator::Mode::kNanAfterOneSecond);
  o.method = IntegrationMethod::kAuto;
  o.output_interval_s = 0.1;
  const auto failed = late.Run(o);
  EXPECT_EQ(failed.status, SimulationStatus::kNonFiniteState);
  EXPECT_THAT(failed.method_choice, HasSubstr("both fail"));
  EXPECT_THAT(failed.method_choice, Not(HasSubstr("over the first")));
}

TEST(Simulate, UniformOutputGridAndStatistics) {
  const Fixture f;
  SimulationOptions o;
  o.output_interval_s = 0.01;
  const auto r = f.Run(o);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r.trajectory.num_samples(), 1001);
  for (Eigen::Index k = 0; k < r.trajectory.num_samples(); ++k) {
    EXPECT_EQ(r.trajectory.time[k], static_cast<double>(k) * 0.01);
  }
  EXPECT_EQ(r.t_reached, 10.0);
  EXPECT_GT(r.stats.steps, 0);
  EXPECT_GE(r.stats.rhs_evals, r.stats.steps);
  EXPECT_EQ(r.stats.restarts, 0);
}

// Copies what a sink receives, with or without the law's signals.
class CopySink final : public OutputSink {
 public:
  explicit CopySink(bool reads_law) : reads_law_(reads_law) {}
  bool ReadsLaw() const override { return reads_law_; }
  void Record(const OutputSample& s) override {
    time.push_back(s.t);
    state0.push_back(s.states[0]);
    reference.push_back(s.reference[0]);
    error1.push_back(s.errors[1]);
    law_present.push_back(s.inputs != nullptr && s.commands != nullptr && s.sliding != nullptr);
    if (s.inputs != nullptr) input.push_back(s.inputs[0]);
  }
  bool reads_law_;
  std::vector<double> time, state0, reference, error1, input;
  std::vector<bool> law_present;
};

// A sink receives exactly the samples Simulate would store (the same run: bit for bit), with
// every method (auto replays the run it chose) and under continuous control and a hold; a sink
// that does not read the law gets no law signals and the same states and errors.
TEST(Simulate, ASinkReceivesExactlyTheStoredSamples) {
  const Fixture f;
  for (double period : {0.0, 0.05}) {
    for (auto method : {IntegrationMethod::kAdams, IntegrationMethod::kBdf,
                        IntegrationMethod::kErk, IntegrationMethod::kAuto}) {
      SimulationOptions o;
      o.output_interval_s = 0.01;
      o.control_period_s = period;
      o.method = method;
      const auto stored = f.Run(o);
      ASSERT_TRUE(stored.ok()) << stored.message;
      for (bool law : {true, false}) {
        SCOPED_TRACE(std::string(ToString(method)) + " period " + std::to_string(period) +
                     (law ? " with the law" : " without the law"));
        CopySink sink(law);
        const auto streamed = Simulate(f.truth, f.nominal, f.law, f.gains, f.scenario, o, sink);
        ASSERT_TRUE(streamed.ok()) << streamed.message;
        EXPECT_EQ(streamed.trajectory.num_samples(), 0);
        EXPECT_EQ(streamed.stats.steps, stored.stats.steps);
        EXPECT_EQ(streamed.t_reached, stored.t_reached);
        ASSERT_EQ(static_cast<Eigen::Index>(sink.time.size()), stored.trajectory.num_samples());
        for (Eigen::Index k = 0; k < stored.trajectory.num_samples(); ++k) {
          const auto i = static_cast<std::size_t>(k);
          ASSERT_EQ(sink.time[i], stored.trajectory.time[k]);
          ASSERT_EQ(sink.state0[i], stored.trajectory.states(k, 0)) << k;
          ASSERT_EQ(sink.reference[i], stored.trajectory.reference(k, 0)) << k;
          ASSERT_EQ(sink.error1[i], stored.trajectory.errors(k, 1)) << k;
          ASSERT_EQ(sink.law_present[i], law) << k;
          if (law) {
            ASSERT_EQ(sink.input[i], stored.trajectory.inputs(k, 0)) << k;
          }
        }
      }
    }
  }
}

// A sink that wants no more after its output point at t = 2 s ends the run there, with every
// sample up to it the stored run's, under each method and under a hold; auto runs it out.
TEST(Simulate, ASinkThatWantsNoMoreEndsTheRunAtItsOutputPoint) {
  class UntilTwoSeconds final : public OutputSink {
   public:
    bool ReadsLaw() const override { return false; }
    void Record(const OutputSample& s) override { time.push_back(s.t); }
    bool Wanted(double t) const override { return t < 2.0; }
    std::vector<double> time;
  };
  const Fixture f;
  for (double period : {0.0, 0.05}) {
    for (auto method : {IntegrationMethod::kAdams, IntegrationMethod::kBdf, IntegrationMethod::kErk}) {
      SCOPED_TRACE(std::string(ToString(method)) + " period " + std::to_string(period));
      SimulationOptions o;
      o.output_interval_s = 0.01;
      o.control_period_s = period;
      o.method = method;
      const auto stored = f.Run(o);
      UntilTwoSeconds sink;
      const auto cut = Simulate(f.truth, f.nominal, f.law, f.gains, f.scenario, o, sink);
      EXPECT_EQ(cut.status, SimulationStatus::kAbandoned);
      EXPECT_EQ(cut.t_reached, 2.0);
      ASSERT_EQ(sink.time.size(), 201u);  // t = 0, 0.01, ..., 2
      for (std::size_t k = 0; k < sink.time.size(); ++k) {
        ASSERT_EQ(sink.time[k], stored.trajectory.time[static_cast<Eigen::Index>(k)]);
      }
    }
  }
  SimulationOptions o;
  o.output_interval_s = 0.01;
  o.method = IntegrationMethod::kAuto;
  UntilTwoSeconds sink;
  EXPECT_TRUE(Simulate(f.truth, f.nominal, f.law, f.gains, f.scenario, o, sink).ok());
}

// A zero-order hold restarts CVODE at every sample and holds u in between.
TEST(Simulate, ZeroOrderHoldRestartsAtEverySample) {
  const Fixture f;
  SimulationOptions o;
  o.control_period_s = 0.05;
  const auto r = f.Run(o);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.stats.control_samples, 200);  // t = 0, 0.05, ..., 9.95
  EXPECT_EQ(r.stats.restarts, 199);
  // Held: u changes only at the samples (every 50th point of the 1 ms grid).
  for (Eigen::Index k = 1; k < r.trajectory.num_samples(); ++k) {
    if (k % 50 != 0) {
      EXPECT_EQ(r.trajectory.inputs(k, 0), r.trajectory.inputs(k - 1, 0)) << k;
    }
  }
}

// Where every output point is a hold sample, ERK returns the state at each stop through a cubic
// interpolant instead of ARKODE's default (degree 4: one right-hand side more per evaluation).
// With outputs every 1.5 ms and a 1 ms hold, some output points lie between the samples, so the
// default degree is kept; the steps are the same (the output grid does not move a stop, and the
// first step is estimated towards the same first stop), so the states recorded at the common
// times (every 3 ms) must be the same bit for bit, and the 1 ms grid must cost 6 right-hand
// sides per step plus one per restart. On the hydraulic axis with the INTSMC (whose integral state
// moves between the samples) and the NTSMC.
TEST(Simulate, ErkAtHoldSamplesRecordsTheSameStatesWithOneRhsLessPerSample) {
  for (const char* law : {"intsmc", "ntsmc"}) {
    SCOPED_TRACE(law);
    const auto Run = [&](const char* output_interval) {
      const auto run = test::PaperRun(
          "hydraulic_axis", law, "tracking",
          {"scenario.horizon_s=0.6", "simulation.method=erk", "simulation.control_period_s=0.001",
           std::string("simulation.output_interval_s=") + output_interval});
      return test::SimulateRun(run);
    };
    const auto at_samples = Run("0.001"), between = Run("0.0015");
    ASSERT_TRUE(at_samples.ok()) << at_samples.message;
    ASSERT_TRUE(between.ok()) << between.message;
    EXPECT_EQ(at_samples.stats.steps, between.stats.steps);
    EXPECT_EQ(at_samples.stats.control_samples, 600);
    // 6 stages per step (the 7th is the next step's first, FSAL) and one at every restart, plus
    // the first step's start and its size estimate (2 at most); the default degree adds one per
    // interpolation: 600 at the samples of the 1.5 ms grid's run and 200 between them.
    EXPECT_LE(at_samples.stats.rhs_evals,
              6 * at_samples.stats.steps + at_samples.stats.restarts + 1 + 2);
    EXPECT_EQ(between.stats.rhs_evals - at_samples.stats.rhs_evals, 600 + 200);
    const auto &a = at_samples.trajectory, &b = between.trajectory;
    ASSERT_EQ(a.num_samples(), 601);
    ASSERT_EQ(b.num_samples(), 401);
    for (Eigen::Index k = 0; 3 * k < a.num_samples(); ++k) {
      for (Eigen::Index j = 0; j < a.states.cols(); ++j) {
        ASSERT_EQ(a.states(3 * k, j), b.states(2 * k, j)) << "t = " << a.time[3 * k] << ", state " << j;
      }
    }
  }
}

// simulation.stiff_switch_steps: a hydraulic run that is not stiff takes one ERK step per 1 ms
// sample, never switches, and so is the same to the bit with the switch on (the default) and off.
TEST(Simulate, ARunThatIsNotStiffNeverLeavesErk) {
  for (const char* law : {"intsmc", "ntsmc"}) {
    SCOPED_TRACE(law);
    const auto Run = [&](const char* switch_steps) {
      return test::SimulateRun(test::PaperRun(
          "hydraulic_axis", law, "tracking",
          {"scenario.horizon_s=0.6", "simulation.method=erk", "simulation.control_period_s=0.001",
           std::string("simulation.stiff_switch_steps=") + switch_steps}));
    };
    const auto on = Run(std::to_string(SimulationOptions().stiff_switch_steps).c_str()), off = Run("0");
    ASSERT_TRUE(on.ok()) << on.message;
    ASSERT_TRUE(off.ok()) << off.message;
    EXPECT_TRUE(std::isnan(on.stats.bdf_from_s));
    // Measured: 8 (INTSMC) and 5 (NTSMC) steps in the first sample, whose step is estimated
    // afresh, 1 in every later one; the default threshold is 1000.
    EXPECT_LT(10 * on.stats.max_call_steps, SimulationOptions().stiff_switch_steps);
    EXPECT_GE(on.stats.max_call_steps, 1);
    EXPECT_EQ(on.stats.max_call_steps, off.stats.max_call_steps);
    EXPECT_EQ(on.stats.steps, off.stats.steps);
    EXPECT_EQ(on.stats.rhs_evals, off.stats.rhs_evals);
    ASSERT_EQ(on.trajectory.states.rows(), off.trajectory.states.rows());
    EXPECT_TRUE((on.trajectory.states.array() == off.trajectory.states.array()).all());
    EXPECT_TRUE((on.trajectory.inputs.array() == off.trajectory.inputs.array()).all());
  }
}

// A trial point of the committed hydraulic tuning's global stage (INTSMC, tracking at the nominal
// mass, 1 kHz hold, the tune config's tolerances): a chamber pressure runs into the valve's
// singular inverse at t = 2.03 s. ERK alone spends simulation.max_num_steps = 500 000 steps
// getting there and ends with too_much_work; with the switch it hands over to BDF once one
// sample takes more than 1000 steps and ends, like BDF alone, with the singular law, at the same
// hold sample, in a small fraction of the steps.
TEST(Simulate, AStiffRunIsHandedToBdfAndEndsAtTheSingularLawAsBdfDoes) {
  const std::vector<std::string> sets = {
      "controller.c1=28.70236746366843", "controller.c2=0.19530977843660458",
      "controller.c3=4.821200169416288", "controller.alpha1=1.0451423062476937",
      "controller.lambda=1.4005810825400784", "controller.K=4.397900502214843",
      "scenario.horizon_s=3", "simulation.control_period_s=0.001", "simulation.rel_tol=1e-7",
      "simulation.abs_tol=1e-9"};
  const auto Run = [&](const char* method, const char* switch_steps) {
    std::vector<std::string> s = sets;
    s.push_back(std::string("simulation.method=") + method);
    s.push_back(std::string("simulation.stiff_switch_steps=") + switch_steps);
    return test::SimulateRun(test::PaperRun("hydraulic_axis", "intsmc", "tracking", s));
  };
  const auto erk = Run("erk", "0"), switched = Run("erk", "1000"), bdf = Run("bdf", "0");
  EXPECT_EQ(erk.status, SimulationStatus::kTooMuchWork) << erk.message;
  EXPECT_EQ(bdf.status, SimulationStatus::kSingularControl) << bdf.message;
  EXPECT_EQ(switched.status, SimulationStatus::kSingularControl) << switched.message;
  EXPECT_THAT(switched.message, HasSubstr("BDF from t = "));
  EXPECT_THAT(switched.message, HasSubstr("simulation.stiff_switch_steps = 1000"));
  // The singular law is found at a hold sample: the same one as BDF's.
  EXPECT_EQ(switched.t_reached, bdf.t_reached);
  EXPECT_GT(switched.stats.bdf_from_s, 1.0);
  EXPECT_LT(switched.stats.bdf_from_s, switched.t_reached);
  EXPECT_GT(erk.stats.steps, 10 * switched.stats.steps);
  EXPECT_NEAR(erk.t_reached, bdf.t_reached, 0.01);
}

// A triple integrator behind an actuator lag of 1e-2 s until t = 1 s and 1e-6 s after
// (LateStiffPlant): ERK takes fewer than 100 steps in every call before t = 1 s and up to 163
// (outputs every 0.5 ms) or 314 (every 1 ms) after, so with stiff_switch_steps = 100 it hands
// over to BDF within the millisecond around t = 1 s. Under a 1 ms hold with outputs at the samples, under the hold with
// outputs between them (a call ends at an output point inside a segment), and under continuous
// control (calls of one output interval, no restarts), the switched run's error RMSEs, against
// ERK at 100x tighter tolerances, must be no larger than twice the larger of ERK's and BDF's own
// at the default tolerances: it is ERK's run up to t = 1 s and BDF's after, so a handover at the
// wrong time or state would show as an error far above either. Measured: under the hold 1.8e-6
// to 6.0e-6 (ERK alone 2e-13 to 1e-12, BDF alone 1.2e-5 to 2.0e-5: its restarts at order 1);
// continuous, 6.6e-9 to 9.0e-8 (ERK 7e-12 to 5e-9, BDF 2.3e-8 to 2.9e-7).
// kStiffPlant with the lag 1e-2 s before t = 1 s (an event) and 1e-6 s after, over 1.5 s.
std::string LateStiffPlant() {
  std::string text = kStiffPlant;
  const auto replace = [&text](const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    if (at == std::string::npos) throw std::logic_error("kStiffPlant has no " + from);
    text.replace(at, from.size(), to);
  };
  replace("name = lagged_triple_integrator", "name = late_stiff");
  replace("tau = 1e-4 s positive", "tau = 1e-6 s positive\nstiff_from_s = 1 s positive");
  replace("w = (u - w)/tau\n", "w = (u - w)/(t < stiff_from_s ? 1e-2 : tau)\n[events]\n"
                               "times = stiff_from_s\n");
  replace("horizon_s = 5 s", "horizon_s = 1.5 s");
  return text;
}

// A run config of LateStiffPlant (INTSMC, its preset) in a fresh folder `name`; its path.
std::string LateStiffConfig(const std::string& name) {
  const std::string dir = test::FreshOutputDir(name + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/late_stiff.plant.ini") << LateStiffPlant();
  std::ofstream(dir + "/late_stiff.ini") << "[plant]\nfile = late_stiff.plant.ini\n[controller]\n"
                                            "name = intsmc\n[scenario]\nname = tracking\n";
  return dir + "/late_stiff.ini";
}

TEST(Simulate, ASwitchedRunIsAsAccurateAsErkAndBdfAlone) {
  const std::string config = LateStiffConfig("stiff_switch");
  const std::vector<std::pair<const char*, const char*>> layouts = {
      {"0.001", "0.001"}, {"0.001", "0.0005"}, {"0", "0.001"}};
  for (const auto& [period, output] : layouts) {
    SCOPED_TRACE(std::string("control_period_s = ") + period + ", output_interval_s = " + output);
    const auto Load = [&](std::vector<std::string> sets) {
      sets.push_back(std::string("simulation.control_period_s=") + period);
      sets.push_back(std::string("simulation.output_interval_s=") + output);
      return LoadRunConfig(config, sets);
    };
    const RunConfig run = Load({"simulation.method=erk", "simulation.stiff_switch_steps=100"});
    const RunConfig erk_run = Load({"simulation.method=erk", "simulation.stiff_switch_steps=0"});
    const RunConfig bdf_run = Load({"simulation.method=bdf"});
    const RunConfig ref_run = Load({"simulation.method=erk", "simulation.stiff_switch_steps=0",
                                    "simulation.rel_tol=1e-8", "simulation.abs_tol=1e-10"});
    const SimulationResult switched = test::SimulateRun(run), erk = test::SimulateRun(erk_run),
                           bdf = test::SimulateRun(bdf_run), ref = test::SimulateRun(ref_run);
    for (const auto* r : {&switched, &erk, &bdf, &ref}) ASSERT_TRUE(r->ok()) << r->message;
    EXPECT_GE(switched.stats.bdf_from_s, 0.999);
    EXPECT_LT(switched.stats.bdf_from_s, 1.001);
    EXPECT_TRUE(std::isnan(erk.stats.bdf_from_s));
    EXPECT_GT(erk.stats.max_call_steps, 100);  // ERK alone would have switched
    for (const char* signal : {"e_x", "de_x", "dde_x"}) {
      const double c = test::ErrorRmse(ref_run, ref, signal, 0, 1.5);
      const double a = std::abs(test::ErrorRmse(run, switched, signal, 0, 1.5) / c - 1);
      const double e = std::abs(test::ErrorRmse(erk_run, erk, signal, 0, 1.5) / c - 1);
      const double b = std::abs(test::ErrorRmse(bdf_run, bdf, signal, 0, 1.5) / c - 1);
      EXPECT_LE(a, 2 * std::max(e, b)) << signal << ": switched " << a << ", ERK " << e << ", BDF " << b;
    }
  }
}

// The switch spends no more than the run's budget: a call that reaches max_num_steps ends the
// run with too_much_work, switch or not, and a threshold above the budget never switches.
TEST(Simulate, TheSwitchKeepsTheRunsStepBudget) {
  const std::string config = LateStiffConfig("stiff_budget");
  const auto Run = [&](const char* max_steps, const char* switch_steps) {
    return test::SimulateRun(LoadRunConfig(
        config,
        {"simulation.method=erk", "simulation.control_period_s=0.001",
         std::string("simulation.max_num_steps=") + max_steps,
         std::string("simulation.stiff_switch_steps=") + switch_steps}));
  };
  const SimulationResult unbounded = Run("500000", "5");
  ASSERT_TRUE(unbounded.ok()) << unbounded.message;
  // Fewer steps than the switched run needs in all: it must stop at the budget.
  const long budget = unbounded.stats.steps / 2;
  const SimulationResult capped = Run(std::to_string(budget).c_str(), "5");
  EXPECT_EQ(capped.status, SimulationStatus::kTooMuchWork) << capped.message;
  EXPECT_LE(capped.stats.steps, budget + capped.stats.max_call_steps);  // checked after each call
  const SimulationResult above = Run("100", "1000");
  EXPECT_EQ(above.status, SimulationStatus::kTooMuchWork) << above.message;
  EXPECT_TRUE(std::isnan(above.stats.bdf_from_s));
}

// u_cmd, the law's command before saturation, is recorded beside the applied input: on the
// hydraulic axis with the valve limited to 1 V the command leaves the range, the applied input
// is its clamp at every sample, and both are held between the 1 kHz samples.
TEST(Simulate, TheCommandBeforeSaturationIsRecorded) {
  for (const char* period : {"0.001", "0"}) {
    SCOPED_TRACE(std::string("control_period_s = ") + period);
    const auto run = test::PaperRun("hydraulic_axis", "intsmc", "tracking",
                                    {"plant.max_input=1", "scenario.horizon_s=1",
                                     std::string("simulation.control_period_s=") + period});
    const auto r = test::SimulateRun(run);
    ASSERT_TRUE(r.ok()) << r.message;
    const auto& t = r.trajectory;
    ASSERT_EQ(t.commands.rows(), t.inputs.rows());
    double peak = 0;
    for (Eigen::Index k = 0; k < t.num_samples(); ++k) {
      EXPECT_EQ(t.inputs(k, 0), std::clamp(t.commands(k, 0), -1.0, 1.0)) << k;
      peak = std::max(peak, std::abs(t.commands(k, 0)));
    }
    EXPECT_GT(peak, 1.0);
    const TrackingMetrics m = ComputeMetrics(t, *run.plants.truth, {0, 1});
    EXPECT_EQ(m.effort[0].command_excess, peak - 1.0);
    EXPECT_EQ(m.effort[0].command_excess_fraction, (peak - 1.0) / 1.0);  // RangeScale(-1, 1) = 1
  }
}

// A sink that keeps every sample it is sent: the output samples' commands and the between
// samples (time, command), in the order they arrive.
class BetweenSink final : public OutputSink {
 public:
  bool ReadsLaw() const override { return true; }
  void Record(const OutputSample& s) override {
    EXPECT_TRUE(times.empty() || s.t > times.back());
    times.push_back(s.t);
    commands.push_back(s.commands[0]);
    on_grid.push_back(true);
  }
  void RecordBetween(const BetweenSample& s) override {
    EXPECT_TRUE(!times.empty() && s.t >= times.back());  // after the sample whose interval it is in
    times.push_back(s.t);
    commands.push_back(s.commands[0]);
    on_grid.push_back(false);
  }
  std::vector<double> times, commands;
  std::vector<bool> on_grid;
};

// A command spike shorter than the output interval is seen. The loop y'' + k1 y' + k0 y = 0 rings
// at 1250 Hz (zeta = 0.1) from y = 0, y' = 1 m/s: u = -(k0 - 9) y - k1 y' peaks 0.2 ms after the
// start and has decayed to under half by the first 1 ms output sample, so the output grid alone
// misses its peak. With every accepted step's command (each method), the recorded commands agree
// with the closed form to the integration error (rel_tol 1e-9: below 1e-4 of the peak), and their
// maximum is within the sampling error of the recorded times around the true peak: near a peak
// u(t*) - u(t) <= u''/2 (t - t*)^2 with |u''| <= omega_n^2 max|u| for this ring-down.
TEST(Simulate, TheCommandIsTrackedAtEveryIntegratorStepBetweenTheOutputSamples) {
  const double zeta = 0.1, wn = 2 * M_PI * 1250, wd = wn * std::sqrt(1 - zeta * zeta);
  Fixture f;
  f.gains << wn * wn, 2 * zeta * wn;
  f.scenario.x0 = Eigen::Vector2d(0.0, 1.0);
  f.scenario.horizon_s = 0.01;
  const auto exact = [&](double t) {
    const double decay = std::exp(-zeta * wn * t);
    const double y = decay * std::sin(wd * t) / wd;
    const double dy = decay * (std::cos(wd * t) - zeta * wn / wd * std::sin(wd * t));
    return -(f.gains[0] - 9.0) * y - f.gains[1] * dy;
  };
  double peak = 0, t_peak = 0;  // of -u (u starts negative), on a 10 ns grid
  for (int k = 0; k <= 1000000; ++k) {
    const double t = k * 1e-8;
    if (-exact(t) > peak) peak = -exact(t), t_peak = t;
  }
  ASSERT_GT(t_peak, 1e-4);
  ASSERT_LT(t_peak, 4e-4);  // between the first two output samples
  for (auto method : {IntegrationMethod::kAdams, IntegrationMethod::kBdf, IntegrationMethod::kErk}) {
    SCOPED_TRACE(ToString(method));
    SimulationOptions o;
    o.method = method;
    o.rel_tol = 1e-9;
    o.abs_tol = 1e-14;
    BetweenSink sink;
    const auto r = Simulate(f.truth, f.nominal, f.law, f.gains, f.scenario, o, sink);
    ASSERT_TRUE(r.ok()) << r.message;
    double grid_min = 0, all_min = 0, before = 0, after = 1;
    long between = 0;
    for (std::size_t i = 0; i < sink.times.size(); ++i) {
      const double t = sink.times[i], u = sink.commands[i];
      EXPECT_NEAR(u, exact(t), 1e-4 * peak) << "t = " << t;
      all_min = std::min(all_min, u);
      if (sink.on_grid[i]) grid_min = std::min(grid_min, u);
      if (!sink.on_grid[i]) ++between;
      if (t <= t_peak) before = std::max(before, t);
      if (t >= t_peak) after = std::min(after, t);
    }
    EXPECT_EQ(between, r.stats.steps - 1);  // every step end but the last, at the horizon
    EXPECT_LT(-grid_min, 0.6 * peak);        // what the grid alone would report
    const double gap = after - before;
    const double sampling = 0.5 * wn * wn * peak * std::pow(0.5 * gap, 2);
    EXPECT_GE(-all_min, peak - sampling - 1e-4 * peak) << "gap " << gap;
    EXPECT_LE(-all_min, peak * (1 + 1e-4));
    // The stored trajectory's envelope is the same, and the metrics read it.
    const auto stored = f.Run(o);
    ASSERT_TRUE(stored.ok());
    EXPECT_EQ(stored.trajectory.command_min.col(0).minCoeff(), all_min);
    EXPECT_EQ(stored.trajectory.command_max.col(0).maxCoeff(),
              *std::max_element(sink.commands.begin(), sink.commands.end()));
    const TrackingMetrics m = ComputeMetrics(stored.trajectory, f.truth, {0, 0.01});
    EXPECT_EQ(m.effort[0].command_min, all_min);
    EXPECT_EQ(m.effort[0].max_abs, -all_min);  // the input is not limited: u = u_cmd
  }
}

// Under a hold faster than the output grid, the held commands between the output samples count:
// with outputs every 0.1 s and a 0.05 s hold, each output interval's extremes are those of the
// two samples in it, as a run with outputs at every sample records them (the same run bit for
// bit: every output is a stop either way). Auto (which stores its run and replays it) gives a
// sink the same extremes.
TEST(Simulate, UnderAHoldEveryHeldCommandCountsBetweenTheOutputSamples) {
  const Fixture f;
  for (auto method : {IntegrationMethod::kAdams, IntegrationMethod::kErk, IntegrationMethod::kAuto}) {
    SCOPED_TRACE(ToString(method));
    SimulationOptions o;
    o.method = method;
    o.control_period_s = 0.05;
    o.output_interval_s = 0.05;
    const auto fine = f.Run(o);
    o.output_interval_s = 0.1;
    const auto coarse = f.Run(o);
    ASSERT_TRUE(fine.ok() && coarse.ok());
    const auto &a = fine.trajectory, &b = coarse.trajectory;
    ASSERT_EQ(b.num_samples(), 101);
    bool differs = false;
    for (Eigen::Index k = 0; k < b.num_samples(); ++k) {
      const double u0 = a.commands(2 * k, 0);
      const double u1 = 2 * k + 1 < a.num_samples() ? a.commands(2 * k + 1, 0) : u0;
      ASSERT_EQ(b.commands(k, 0), u0) << k;
      ASSERT_EQ(b.command_min(k, 0), std::min(u0, u1)) << k;
      ASSERT_EQ(b.command_max(k, 0), std::max(u0, u1)) << k;
      differs = differs || u0 != u1;
    }
    EXPECT_TRUE(differs);
    BetweenSink sink;
    ASSERT_TRUE(Simulate(f.truth, f.nominal, f.law, f.gains, f.scenario, o, sink).ok());
    EXPECT_EQ(*std::min_element(sink.commands.begin(), sink.commands.end()),
              b.command_min.col(0).minCoeff());
    EXPECT_EQ(*std::max_element(sink.commands.begin(), sink.commands.end()),
              b.command_max.col(0).maxCoeff());
  }
}

// An exception thrown by the model inside CVODE's callback never unwinds through C: the run ends
// with a status that carries the model's message.
TEST(Simulate, AnExceptionInTheRightHandSideIsAStatus) {
  const Fixture f(Oscillator::Mode::kThrowAfterOneSecond);
  const auto r = f.Run(SimulationOptions{});
  EXPECT_EQ(r.status, SimulationStatus::kSolverFailure);
  EXPECT_THAT(r.message, HasSubstr("the model's right-hand side threw: model exploded"));
  EXPECT_GT(r.t_reached, 1.0);
  EXPECT_LT(r.t_reached, 1.1);
}

TEST(Simulate, NonFiniteRightHandSideIsAStatus) {
  const Fixture f(Oscillator::Mode::kNanAfterOneSecond);
  const auto r = f.Run(SimulationOptions{});
  EXPECT_EQ(r.status, SimulationStatus::kNonFiniteState);
  EXPECT_NEAR(r.t_reached, 1.0, 1e-3);
  EXPECT_THAT(r.message, HasSubstr("non_finite_state at t = 1"));
  EXPECT_EQ(r.trajectory.num_samples(), 1001);  // the grid up to t = 1 s is kept
}

TEST(Simulate, DivergenceIsAStatus) {
  // y'' = y'^2 with y'(0) = 0.5: y' = 1/(2 - t) blows up at t = 2 s; |y'| > 100 at t = 1.99 s.
  const Fixture f(Oscillator::Mode::kBlowUp);
  SimulationOptions o;
  o.divergence_bound = 100;
  const auto r = f.Run(o);
  EXPECT_EQ(r.status, SimulationStatus::kDiverged);
  EXPECT_NEAR(r.t_reached, 1.99, 2e-3);
  EXPECT_THAT(r.message, HasSubstr("simulation.divergence_bound"));
}

TEST(Simulate, TooMuchWorkIsAStatus) {
  const Fixture f;
  SimulationOptions o;
  o.max_num_steps = 5;
  const auto r = f.Run(o);
  EXPECT_EQ(r.status, SimulationStatus::kTooMuchWork);
  EXPECT_THAT(r.message, HasSubstr("simulation.max_num_steps = 5"));
  EXPECT_LT(r.t_reached, 10.0);
}

TEST(Simulate, StatusNames) {
  EXPECT_EQ(ToString(SimulationStatus::kSingularControl), "singular_control");
  EXPECT_EQ(ToString(SimulationStatus::kTooMuchWork), "too_much_work");
  EXPECT_THAT(SundialsVersion(), HasSubstr("SUNDIALS 6."));
}

}  // namespace
}  // namespace smctune
