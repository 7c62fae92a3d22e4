#include "smctune/optim/local_refine.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "tests/optim/test_objectives.h"

namespace smctune {
namespace {

TEST(LocalRefine, RosenbrockFromTheClassicStart) {
  test::Rosenbrock f;
  LocalRefineOptions o;
  o.max_iterations = 100;
  o.function_tolerance = 1e-15;
  o.relative_step = 1e-7;  // smooth analytic residuals: central-difference error ~h^2
  const auto r = RunLocalRefine(f, Eigen::Vector2d(-1.2, 1), o);
  EXPECT_TRUE(r.accepted);
  EXPECT_NEAR(r.x[0], 1.0, 1e-6);
  EXPECT_NEAR(r.x[1], 1.0, 1e-6);
  EXPECT_LT(r.final_cost, 1e-12);
  EXPECT_NEAR(r.start_cost, 0.5 * (4.4 * 4.4 + 2.2 * 2.2), 1e-12);
}

TEST(LocalRefine, BoundsAreRespectedIncludingTheDifferenceSteps) {
  test::BoundedQuadratic f;
  LocalRefineOptions o;
  o.max_iterations = 50;
  o.function_tolerance = 1e-15;
  const auto r = RunLocalRefine(f, Eigen::Vector3d(0.5, 0.5, 0.5), o);
  EXPECT_TRUE(r.accepted);
  // The two active bounds are met exactly. The free coordinate stops 2e-5 short: with bounds,
  // Ceres runs a projected line search (its own comment calls it "not terribly effective",
  // upstream issue #187) whose shrinking steps end on the parameter tolerance; 1e-4 bounds that,
  // and the cost is then within 0.5 (1e-4)^2 of the optimum.
  EXPECT_NEAR(r.x[0], 0.3, 1e-4);
  EXPECT_EQ(r.x[1], 1.0);
  EXPECT_EQ(r.x[2], 0.0);
  EXPECT_NEAR(r.final_cost, 0.5 * (0.49 + 0.16), 0.5e-8);
  EXPECT_FALSE(f.outside) << "a residual was evaluated outside the bounds";
}

// The frozen-weight surrogate a robust aggregate gives the local stage can descend past points
// of lower true cost. Here Ceres minimises Rosenbrock's residuals while the cost of record adds
// 5 (x1 - 0.5)^2, whose minimum lies on the way from (-1.2, 1) to (1, 1): the stage keeps the
// lowest point it evaluated, which is below where Ceres ends.
class Surrogate : public test::Rosenbrock {
 public:
  double True(const Eigen::VectorXd& x) {
    Eigen::VectorXd r;
    Rosenbrock::Residuals(x, &r);
    return 0.5 * r.squaredNorm() + 5 * (x[0] - 0.5) * (x[0] - 0.5);
  }
  bool Residuals(const Eigen::VectorXd& x, Eigen::VectorXd* r) override {
    Track(x, True(x));
    return Rosenbrock::Residuals(x, r);
  }
  double Cost(const Eigen::VectorXd& x) override {
    const double c = True(x);
    Track(x, c);
    return c;
  }
  double FreezeWeights(const Eigen::VectorXd& x) override {
    lowest_cost = HUGE_VAL;
    return Cost(x);
  }
  bool LowestSinceFreeze(Eigen::VectorXd* x, double* cost) const override {
    *x = lowest;
    *cost = lowest_cost;
    return lowest_cost < HUGE_VAL;
  }
  void Track(const Eigen::VectorXd& x, double c) {
    if (c < lowest_cost) lowest_cost = c, lowest = x;
  }
  Eigen::VectorXd lowest;
  double lowest_cost = HUGE_VAL;
};

TEST(LocalRefine, KeepsTheLowestPointEvaluatedWhereTheSurrogateEndsHigher) {
  Surrogate f;
  const Eigen::Vector2d start(-1.2, 1);
  const auto r = RunLocalRefine(f, start, LocalRefineOptions{});
  ASSERT_TRUE(r.accepted);
  EXPECT_EQ(r.final_cost, f.lowest_cost);
  EXPECT_EQ(r.x, f.lowest);
  EXPECT_LT(r.final_cost, f.True(Eigen::Vector2d(1, 1)));  // Ceres converges to (1, 1): cost 1.25
  EXPECT_NE(r.message.find("kept the lowest point evaluated"), std::string::npos) << r.message;
}

TEST(LocalRefine, NeverWorsensTheStartPoint) {
  test::BoundedQuadratic f;
  const Eigen::Vector3d optimum(0.3, 1.0, 0.0);
  const auto r = RunLocalRefine(f, optimum, LocalRefineOptions{});
  EXPECT_FALSE(r.accepted);  // nothing better than the optimum
  EXPECT_EQ(r.x, Eigen::VectorXd(optimum));
  EXPECT_EQ(r.final_cost, r.start_cost);
}

// The optimum (1, 1) lies 5e-4 from a region where every evaluation fails, closer than the
// difference step (1e-3): the failed neighbour is treated like a bound (one-sided difference),
// and the stage still converges. Gauss-Newton's fixed point r = 0 does not depend on the
// Jacobian's O(h) error, so the cost reaches the same 1e-12 as the smooth case.
TEST(LocalRefine, AFailedNeighbourIsTreatedLikeABound) {
  test::FailingRosenbrock f;
  LocalRefineOptions o;
  o.max_iterations = 100;
  o.function_tolerance = 1e-15;
  const auto r = RunLocalRefine(f, Eigen::Vector2d(-1.2, 1), o);
  EXPECT_FALSE(r.evaluation_failed) << r.message;
  EXPECT_TRUE(r.accepted);
  EXPECT_GT(f.failures, 0);  // the failed region was touched
  EXPECT_NEAR(r.x[0], 1.0, 1e-6);
  EXPECT_LT(r.final_cost, 1e-12);
}

// A start point that cannot be evaluated: Ceres gives up, the result says so and keeps the start
// (the tuner then runs the derivative-free fallback, see global_search_test).
TEST(LocalRefine, AFailedStartIsReportedAndKept) {
  test::FailingRosenbrock f;
  const Eigen::Vector2d start(1.5, 1.0);
  const auto r = RunLocalRefine(f, start, LocalRefineOptions{});
  EXPECT_TRUE(r.evaluation_failed);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.x, Eigen::VectorXd(start));
}

// The failing Rosenbrock that records every PrefetchResiduals hint and every Residuals call.
class PrefetchRecorder : public test::FailingRosenbrock {
 public:
  void PrefetchResiduals(const std::vector<Eigen::VectorXd>& xs) override {
    hints.push_back(xs);
    pending = xs;
  }
  bool Residuals(const Eigen::VectorXd& x, Eigen::VectorXd* r) override {
    bool hinted = false;
    for (const auto& p : pending) {
      hinted = hinted || std::memcmp(p.data(), x.data(), sizeof(double) * 2) == 0;
    }
    hinted_calls += hinted ? 1 : 0;
    calls.push_back(x);
    return FailingRosenbrock::Residuals(x, r);
  }
  std::vector<std::vector<Eigen::VectorXd>> hints;
  std::vector<Eigen::VectorXd> pending, calls;
  long hinted_calls = 0;
};

// Before each Jacobian the stage hints x and its 2n first-try neighbours (the objective may
// simulate them at once, RobustObjective in parallel), asks for each of them, and drops the hint
// after; a failed neighbour's shrunk retries are asked without a hint. The hint changes nothing
// the stage computes: the same calls, in the same order, as the objective without one.
TEST(LocalRefine, HintsEveryJacobiansPointsAndAsksForThemInTheSameOrder) {
  LocalRefineOptions o;
  o.max_iterations = 100;
  o.function_tolerance = 1e-15;
  PrefetchRecorder hinted;
  const auto a = RunLocalRefine(hinted, Eigen::Vector2d(-1.2, 1), o);
  test::FailingRosenbrock plain;
  const auto b = RunLocalRefine(plain, Eigen::Vector2d(-1.2, 1), o);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.final_cost, b.final_cost);
  EXPECT_EQ(hinted.evaluations, plain.evaluations);
  ASSERT_GE(hinted.hints.size(), 4u);
  long hinted_points = 0;
  for (std::size_t k = 0; k < hinted.hints.size(); k += 2) {
    const auto& points = hinted.hints[k];
    ASSERT_GE(points.size(), 3u) << "hint " << k;  // x and at least one neighbour per coordinate
    EXPECT_LE(points.size(), 5u) << "hint " << k;
    hinted_points += static_cast<long>(points.size());
    ASSERT_LT(k + 1, hinted.hints.size());
    EXPECT_TRUE(hinted.hints[k + 1].empty()) << "the hint after Jacobian " << k / 2 << " is dropped";
  }
  // Every hinted point is asked for (the failures near (1, 1) add unhinted retries).
  EXPECT_EQ(hinted.hinted_calls, hinted_points);
  EXPECT_GT(hinted.failures, 0);
}

}  // namespace
}  // namespace smctune
