#include "smctune/sim/closed_loop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string_view>
#include <vector>

#include "smctune/core/same_bits.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

ClosedLoop Make(const RunConfig& run) {
  return ClosedLoop(*run.plants.truth, *run.plants.nominal, *run.controller, run.gains,
                    *run.scenario.reference);
}

TEST(ClosedLoop, ContinuousControlEqualsHoldingTheSameInput) {
  const auto run = test::PaperRun("robot_2dof", "intsmc", "tracking");
  ClosedLoop loop = Make(run);
  Eigen::VectorXd y = loop.InitialState(run.scenario.x0);
  y[4] = 0.1;  // some integral state
  Eigen::VectorXd u(2), a(6), b(6);
  ASSERT_EQ(loop.CalcControl(0.3, y.data(), u.data()), ControlStatus::kOk);
  loop.CalcDerivatives(0.3, y.data(), nullptr, a.data());
  loop.CalcDerivatives(0.3, y.data(), u.data(), b.data());
  EXPECT_EQ(a, b);
  // z' of the INTSMC is its integrand, not a function of u.
  EXPECT_NE(a[4], 0.0);
}

// A third-order law whose z' depends on z (the INTSMC's does not): a cache that compared the
// plant's states alone would give a stale z'.
class IntegralFeedback final : public Controller {
 public:
  std::string_view name() const override { return "integral_feedback"; }
  int order() const override { return 3; }
  const std::vector<GainSpec>& gain_specs() const override { return specs_; }
  int num_internal_states() const override { return 1; }
  int sliding_time_exponent() const override { return 0; }
  using Controller::CalcLaw;
  LawOutput CalcLaw(const LawPoint& p, const double* /*gains*/, double* zdot) const override {
    zdot[0] = p.e[0] - 0.5 * p.z[0];
    return {p.yd[3] - 10.0 * p.e[0] - 5.0 * p.e[1] - p.e[2] - p.z[0], p.e[0]};
  }

 private:
  std::vector<GainSpec> specs_;
};

// The loop keeps its last evaluation for a call at the same (t, y), bit for bit; any other t or y
// is evaluated anew. Each point below differs from the one before in one thing only (t, a plant
// state, the integral, the sign of a zero), and each result must be a fresh loop's to the bit.
TEST(ClosedLoop, ARepeatedPointKeepsItsEvaluationAndAnyOtherPointIsFresh) {
  const IntegralFeedback integral_feedback;
  for (const char* scenario : {"tracking", "regulation", "integral feedback"}) {
    const bool own_law = std::string_view(scenario) == "integral feedback";
    const auto run = test::PaperRun("hydraulic_axis", "intsmc", own_law ? "tracking" : scenario);
    const auto make = [&] {
      return own_law ? ClosedLoop(*run.plants.truth, *run.plants.nominal, integral_feedback,
                                  Gains(0), *run.scenario.reference)
                     : Make(run);
    };
    ClosedLoop loop = make();
    const Eigen::VectorXd y0 = loop.InitialState(run.scenario.x0);
    ASSERT_FALSE(std::signbit(y0[3]));  // x0's pressure offset is +0
    Eigen::VectorXd velocity = y0, integral = y0, negative_zero = y0;
    velocity[1] = 0.02;
    integral[4] = 1e-3;  // z' does not depend on z, but the cache must not assume so
    negative_zero[3] = -0.0;
    const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 0.5);
    struct Point {
      double t;
      const Eigen::VectorXd* y;
      bool law;  // EvaluateLaw (diagnostics and z') first, or the held input's right-hand side
    };
    const Point points[] = {
        {0.25, &y0, true},          {0.25, &y0, false},      {0.5, &y0, false},
        {0.5, &velocity, false},    {0.5, &velocity, true},  {0.5, &y0, false},
        {0.5, &integral, false},    {0.5, &y0, true},        {0.5, &negative_zero, false},
        {0.5, &negative_zero, true}, {0.5, &negative_zero, true}, {0.5, &y0, false},
        {0.25, &y0, false},          {0.25, &y0, true}};
    const auto same = [](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
      return a.size() == b.size() && SameBits(a.data(), b.data(), static_cast<std::size_t>(a.size()));
    };
    for (const Point& p : points) {
      ClosedLoop fresh = make();
      Eigen::VectorXd got(5), want(5);
      if (p.law) {
        ASSERT_EQ(loop.EvaluateLaw(p.t, p.y->data()), fresh.EvaluateLaw(p.t, p.y->data()));
        EXPECT_TRUE(same(loop.nu(), fresh.nu()));
        EXPECT_TRUE(same(loop.sliding(), fresh.sliding()));
      }
      loop.CalcDerivatives(p.t, p.y->data(), u.data(), got.data());
      fresh.CalcDerivatives(p.t, p.y->data(), u.data(), want.data());
      EXPECT_TRUE(same(got, want)) << scenario << " t=" << p.t << "\n"
                                   << got.transpose() << "\n" << want.transpose();
      EXPECT_TRUE(same(loop.errors(), fresh.errors())) << scenario << " t=" << p.t;
      EXPECT_TRUE(same(loop.reference(), fresh.reference())) << scenario << " t=" << p.t;
    }
  }
}

TEST(ClosedLoop, ErrorsAreMeasuredMinusReference) {
  const auto run = test::PaperRun("hydraulic_axis", "intsmc", "tracking");
  ClosedLoop loop = Make(run);
  const Eigen::VectorXd y = loop.InitialState(run.scenario.x0);
  Eigen::VectorXd u(1);
  loop.CalcControl(0.0, y.data(), u.data());
  // e(0) = 0.4 - 0.3, e'(0) = 0.005 - 0.3, e''(0) = 0 - 0.
  EXPECT_NEAR(loop.errors()[0], 0.1, 1e-15);
  EXPECT_NEAR(loop.errors()[1], 0.005 - 0.3, 1e-15);
  EXPECT_EQ(loop.errors()[2], 0.0);
}

TEST(ClosedLoop, InputIsSaturated) {
  const auto run = test::PaperRun("hydraulic_axis", "intsmc", "tracking", {"controller.K=1e6"});
  ClosedLoop loop = Make(run);
  const Eigen::VectorXd y = loop.InitialState(run.scenario.x0);
  Eigen::VectorXd u(1);
  ASSERT_EQ(loop.CalcControl(0.0, y.data(), u.data()), ControlStatus::kOk);
  EXPECT_EQ(std::abs(u[0]), 10.0);
}

TEST(ClosedLoop, UnguardedEquation14IsSingularAtTheRegulationStart) {
  const auto run = test::PaperRun("hydraulic_axis", "intsmc", "regulation",
                                  {"controller.singularity_guard=0"});
  ClosedLoop loop = Make(run);
  const Eigen::VectorXd y = loop.InitialState(run.scenario.x0);
  Eigen::VectorXd u(1), ydot(5);
  EXPECT_EQ(loop.CalcControl(0.0, y.data(), u.data()), ControlStatus::kSingularLaw);
  EXPECT_EQ(loop.CalcDerivatives(0.0, y.data(), nullptr, ydot.data()), ControlStatus::kSingularLaw);
}

// The control direction a PID acts through (docs/controllers.md): the sign of the nominal input
// gain at each plant's default start, -1 exactly where a shipped plant's input lowers y^(n).
TEST(InputDirections, AreNegativeExactlyOnThePlantsWhoseInputLowersTheOutput) {
  const auto directions_of = [](const RunConfig& run) {
    return InputDirections(*run.plants.nominal, run.scenario.x0);
  };
  EXPECT_EQ(directions_of(test::PaperRun("robot_2dof", "intsmc", "tracking")),
            Eigen::VectorXd::Ones(2));
  EXPECT_EQ(directions_of(test::PaperRun("hydraulic_axis", "intsmc", "tracking")),
            Eigen::VectorXd::Ones(1));
  for (const std::string& file : test::ShippedPlantFiles()) {
    SCOPED_TRACE(file);
    const RunConfig run = LoadRunConfig(
        "", {"plant.file=" + std::string(SMCTUNE_SOURCE_DIR) + "/problems/" + file,
             "controller.name=intsmc"});
    const bool negative = file == "cart_pendulum.plant.ini" || file == "maglev.plant.ini";
    EXPECT_EQ(directions_of(run),
              Eigen::VectorXd::Constant(run.plants.nominal->num_channels(), negative ? -1 : 1));
  }
}

}  // namespace
}  // namespace smctune
