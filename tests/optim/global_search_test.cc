#include "smctune/optim/global_search.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "tests/optim/test_objectives.h"

namespace smctune {
namespace {

using ::testing::HasSubstr;

TEST(GlobalSearch, CrsFindsTheRosenbrockValley) {
  test::Rosenbrock f;
  GlobalSearchOptions o;
  o.max_evaluations = 4000;
  o.xtol_rel = 1e-8;
  const auto r = RunGlobalSearch(f, Eigen::Vector2d(-1.2, 1), o);
  // CRS2-LM on a 2-D box with 4000 evaluations: the population collapses into the curved valley;
  // 1e-6 in cost is x within ~1e-3 of (1, 1).
  EXPECT_LT(r.cost, 1e-6);
  EXPECT_NEAR(r.x[0], 1.0, 2e-3);
  EXPECT_NEAR(r.x[1], 1.0, 4e-3);
  EXPECT_EQ(r.trace.best_cost.size(), static_cast<std::size_t>(r.evaluations));
  EXPECT_LE(r.evaluations, 4000);
  // The trace is the running minimum.
  for (std::size_t i = 1; i < r.trace.best_cost.size(); ++i) {
    EXPECT_LE(r.trace.best_cost[i], r.trace.best_cost[i - 1]);
  }
}

TEST(GlobalSearch, SeededRunsAreReproducible) {
  GlobalSearchOptions o;
  o.max_evaluations = 300;
  test::Rosenbrock a, b, c;
  const auto ra = RunGlobalSearch(a, Eigen::Vector2d(0, 0), o);
  const auto rb = RunGlobalSearch(b, Eigen::Vector2d(0, 0), o);
  EXPECT_EQ(ra.x, rb.x);
  EXPECT_EQ(ra.trace.best_cost, rb.trace.best_cost);
  o.seed = 2;
  const auto rc = RunGlobalSearch(c, Eigen::Vector2d(0, 0), o);
  EXPECT_NE(ra.trace.best_cost, rc.trace.best_cost);
}

// Rosenbrock that records every point it is asked for, with its cost.
class RecordingRosenbrock : public test::Rosenbrock {
 public:
  double Cost(const Eigen::VectorXd& x) override {
    const double c = Rosenbrock::Cost(x);
    seen.push_back({x, c});
    return c;
  }
  std::vector<SearchCandidate> seen;
};

// The local stage's starts: the best evaluated points that are pairwise `separation` apart, best
// first, and no evaluated point better than the last one left out unless it is near a better
// chosen one (the greedy selection is maximal).
TEST(GlobalSearch, CandidatesAreTheBestPairwiseSeparatedPointsBestFirst) {
  RecordingRosenbrock f;
  GlobalSearchOptions o;
  o.max_evaluations = 300;
  o.candidates = 5;
  o.candidate_separation = 0.1;
  const auto r = RunGlobalSearch(f, Eigen::Vector2d(-1.2, 1), o);
  ASSERT_EQ(r.candidates.size(), 5u);
  EXPECT_EQ(r.candidates.front().x, r.x);
  EXPECT_EQ(r.candidates.front().cost, r.cost);
  const Eigen::Array2d width(4, 4);
  auto distance = [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    return ((a - b).array().abs() / width).maxCoeff();
  };
  for (std::size_t i = 1; i < r.candidates.size(); ++i) {
    EXPECT_LE(r.candidates[i - 1].cost, r.candidates[i].cost);
    for (std::size_t j = 0; j < i; ++j) {
      EXPECT_GE(distance(r.candidates[i].x, r.candidates[j].x), 0.1);
    }
  }
  for (const auto& p : f.seen) {
    if (p.cost >= r.candidates.back().cost) continue;
    const bool covered = std::any_of(r.candidates.begin(), r.candidates.end(), [&](const auto& c) {
      return c.cost <= p.cost && distance(c.x, p.x) < 0.1 + 1e-12;
    });
    EXPECT_TRUE(covered) << p.x.transpose() << " cost " << p.cost;
  }
  // One candidate by default: the best point.
  test::Rosenbrock g;
  o.candidates = 1;
  const auto one = RunGlobalSearch(g, Eigen::Vector2d(-1.2, 1), o);
  ASSERT_EQ(one.candidates.size(), 1u);
  EXPECT_EQ(one.candidates.front().x, one.x);
}

TEST(GlobalSearch, AnExceptionKeepsItsMessage) {
  test::Rosenbrock f;
  f.throw_after = 10;
  GlobalSearchOptions o;
  EXPECT_THAT([&] { RunGlobalSearch(f, Eigen::Vector2d(0, 0), o); },
              ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("model exploded")));
}

TEST(GlobalSearch, StopRequestEndsCleanlyWithTheBestSoFar) {
  test::Rosenbrock f;
  f.stop_after = 25;
  GlobalSearchOptions o;
  const auto r = RunGlobalSearch(f, Eigen::Vector2d(0, 0), o);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.status, "interrupted");
  EXPECT_EQ(r.evaluations, 25);
  EXPECT_TRUE(std::isfinite(r.cost));
}

TEST(GlobalSearch, OptionsAreValidated) {
  GlobalSearchOptions o;
  o.algorithm = "GN_FOO";
  o.max_evaluations = 0;
  o.max_time_s = -1;
  const auto v = FindViolations(o, "global");
  ASSERT_EQ(v.messages().size(), 3u);
  EXPECT_THAT(v.messages()[0], HasSubstr("global.algorithm = GN_FOO violates: valid choices are: "
                                         "GN_CRS2_LM, GN_DIRECT"));
  EXPECT_THAT(v.messages()[1], HasSubstr("global.max_evaluations = 0 violates"));
}

// The budget is exact for every algorithm: NLopt's own maxeval check lags behind CRS2's trial
// points and the populations of ISRES and ESCH (it overshot 80 by up to 23 on the hydraulic axis).
TEST(GlobalSearch, TheEvaluationBudgetIsExact) {
  for (const std::string& algorithm : GlobalAlgorithmNames()) {
    SCOPED_TRACE(algorithm);
    test::Rosenbrock f;
    GlobalSearchOptions o;
    o.algorithm = algorithm;
    o.max_evaluations = 37;
    o.xtol_rel = 0;
    const auto r = RunGlobalSearch(f, Eigen::Vector2d(-1.2, 1), o);
    EXPECT_EQ(r.evaluations, 37);
    EXPECT_EQ(f.evaluations, 37);
    EXPECT_EQ(r.status, "maxeval_reached");
  }
}

// The local stage's fallback: from a start inside the failed region, every derivative-free
// local search follows the failure penalty out into the valley; the default (LN_SBPLX)
// converges on its end at (1, 1). (COBYLA's linear models stall in the curved valley at ~1e-3.)
TEST(DerivativeFreeLocal, LeavesAFailedRegionAndConverges) {
  for (const std::string& algorithm : LocalAlgorithmNames()) {
    SCOPED_TRACE(algorithm);
    test::FailingRosenbrock f;
    const auto r = RunDerivativeFreeLocal(f, Eigen::Vector2d(1.5, 1.0), algorithm, 2000);
    EXPECT_LE(r.evaluations, 2000);
    EXPECT_LE(r.x[0], f.fail_above);
    EXPECT_LT(r.cost, 1e-2);  // from 1.5e3 at the start
    if (algorithm == "LN_SBPLX") {
      EXPECT_LT(r.cost, 1e-8);
    }
  }
  EXPECT_EQ(LocalAlgorithmNames().size(), 4u);
}

}  // namespace
}  // namespace smctune
