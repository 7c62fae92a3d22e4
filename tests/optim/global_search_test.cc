#include "smctune/optim/global_search.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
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

// Restarts are independent runs that share the budget: run r is exactly the run seeded
// RestartSeed(seed, r) with its share of the evaluations (the first ones take the remainder),
// the result is the best over them (the earlier run on a tie), and the trace runs on over them.
TEST(GlobalSearch, RestartsAreIndependentRunsSharingTheBudget) {
  GlobalSearchOptions o;
  o.max_evaluations = 302;
  o.restarts = 3;
  o.seed = 5;
  o.candidates = 4;
  RecordingRosenbrock f;
  const auto r = RunGlobalSearch(f, Eigen::Vector2d(-1.2, 1), o);
  EXPECT_EQ(r.evaluations, 302);
  EXPECT_EQ(f.evaluations, 302);
  ASSERT_EQ(r.runs.size(), 3u);
  ASSERT_EQ(r.trace.best_cost.size(), 302u);
  const std::vector<long> shares = {101, 101, 100};
  std::size_t offset = 0;
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(r.runs[k].seed, RestartSeed(5, k));
    EXPECT_EQ(r.runs[k].evaluations, shares[k]);
    GlobalSearchOptions alone = o;
    alone.restarts = 1;
    alone.seed = RestartSeed(5, k);
    alone.max_evaluations = shares[k];
    RecordingRosenbrock g;
    const auto one = RunGlobalSearch(g, Eigen::Vector2d(-1.2, 1), alone);
    EXPECT_EQ(one.cost, r.runs[k].cost);
    for (std::size_t i = 0; i < g.seen.size(); ++i) {  // the same points, in the same order
      ASSERT_EQ(g.seen[i].x, f.seen[offset + i].x) << "evaluation " << i;
    }
    for (std::size_t i = 0; i < one.trace.best_cost.size(); ++i) {  // best of the runs before
      EXPECT_EQ(r.trace.best_cost[offset + i], std::min(best, one.trace.best_cost[i]));
    }
    best = std::min(best, one.cost);
    offset += g.seen.size();
  }
  EXPECT_EQ(r.cost, best);
  EXPECT_EQ(r.candidates.front().cost, best);
  EXPECT_EQ(r.candidates.front().x, r.x);
  // The candidates are drawn from every run's points: none evaluated anywhere is better than
  // the best, and the second candidate is the best point 0.1 away from it, whichever run found it.
  ASSERT_GE(r.candidates.size(), 2u);
  double second = std::numeric_limits<double>::infinity();
  for (const auto& p : f.seen) {
    if (((p.x - r.x).array().abs() / 4.0).maxCoeff() >= 0.1) second = std::min(second, p.cost);
  }
  EXPECT_EQ(r.candidates[1].cost, second);
}

TEST(GlobalSearch, RestartSeedsAreUnrelatedAcrossNearbySeeds) {
  // Restart 0 is the seed itself; the others differ from every seed and restart nearby, so the
  // restarts of seeds 1..5 (a seed study) share no run.
  std::vector<unsigned> seen;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    EXPECT_EQ(RestartSeed(seed, 0), seed);
    for (int k = 0; k < 8; ++k) seen.push_back(RestartSeed(seed, k));
  }
  std::sort(seen.begin(), seen.end());
  EXPECT_EQ(std::adjacent_find(seen.begin(), seen.end()), seen.end());
}

TEST(GlobalSearch, AStopEndsTheRestartsToo) {
  test::Rosenbrock f;
  f.stop_after = 150;
  GlobalSearchOptions o;
  o.max_evaluations = 400;
  o.restarts = 4;
  const auto r = RunGlobalSearch(f, Eigen::Vector2d(0, 0), o);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.status, "interrupted");
  EXPECT_EQ(r.evaluations, 150);
  EXPECT_EQ(r.runs.size(), 2u);  // 100 + 50: the third run never began
  EXPECT_TRUE(std::isfinite(r.cost));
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
  GlobalSearchOptions r;
  r.restarts = 0;
  ASSERT_EQ(FindViolations(r, "global").messages().size(), 1u);
  EXPECT_THAT(FindViolations(r, "global").messages()[0],
              HasSubstr("global.restarts = 0 violates: global.restarts >= 1"));
  r.restarts = 5;
  r.max_evaluations = 4;
  ASSERT_EQ(FindViolations(r, "global").messages().size(), 1u);
  EXPECT_THAT(FindViolations(r, "global").messages()[0],
              HasSubstr("global.restarts = 5 violates: global.restarts <= global.max_evaluations "
                        "(4): every run needs an evaluation"));
  GlobalSearchOptions e;
  e.explore_algorithm = "GN_FOO";
  e.explore_fraction = 1;
  const auto ve = FindViolations(e, "global").messages();
  ASSERT_EQ(ve.size(), 2u);
  EXPECT_THAT(ve[0], HasSubstr("global.explore = GN_FOO violates: valid choices are: none, GN_CRS2_LM"));
  EXPECT_THAT(ve[1], HasSubstr("global.explore_fraction = 1 violates: 0 < global.explore_fraction < 1"));
}

// The exploration's share: a fraction of the budget, at least 1, leaving each restart one; none
// where the budget leaves nothing for it, or without an algorithm.
TEST(GlobalSearch, TheExplorationsShareOfTheBudget) {
  GlobalSearchOptions o;
  o.explore_algorithm = "GN_DIRECT_L";
  o.explore_fraction = 0.2;
  o.max_evaluations = 2500;
  EXPECT_EQ(o.ExploreEvaluations(), 500);
  o.max_evaluations = 3;
  EXPECT_EQ(o.ExploreEvaluations(), 1);  // round(0.6), at least 1
  o.explore_fraction = 0.9;
  o.restarts = 2;
  EXPECT_EQ(o.ExploreEvaluations(), 1);  // 3 - 2 restarts
  o.max_evaluations = 2;
  EXPECT_EQ(o.ExploreEvaluations(), 0);
  o.explore_algorithm.clear();
  o.max_evaluations = 2500;
  EXPECT_EQ(o.ExploreEvaluations(), 0);
}

// The exploration evaluates the start first, spends exactly its share, and the search's runs
// begin at its best point: a run from there alone makes the same points.
TEST(GlobalSearch, TheExplorationEvaluatesTheStartAndTheSearchBeginsAtItsBest) {
  GlobalSearchOptions o;
  o.max_evaluations = 300;
  o.explore_algorithm = "GN_DIRECT_L";
  o.explore_fraction = 0.2;
  o.restarts = 2;
  ASSERT_EQ(o.ExploreEvaluations(), 60);
  RecordingRosenbrock f;
  const Eigen::Vector2d start(-1.2, 1);
  const auto r = RunGlobalSearch(f, start, o);
  EXPECT_EQ(r.evaluations, 300);
  ASSERT_EQ(r.runs.size(), 3u);
  EXPECT_EQ(r.runs[0].algorithm, "GN_DIRECT_L");
  EXPECT_EQ(r.runs[0].evaluations, 60);
  EXPECT_EQ(r.runs[1].algorithm, "GN_CRS2_LM");
  EXPECT_EQ(r.runs[1].evaluations, 120);
  EXPECT_EQ(r.runs[2].evaluations, 120);
  ASSERT_EQ(f.seen.size(), 300u);
  EXPECT_EQ(f.seen[0].x, Eigen::VectorXd(start));
  // DIRECT's best among its 60 points (the start included) is where the first run begins.
  const auto best = std::min_element(f.seen.begin(), f.seen.begin() + 60,
                                     [](const auto& a, const auto& b) { return a.cost < b.cost; });
  EXPECT_EQ(r.runs[0].cost, best->cost);
  GlobalSearchOptions alone;
  alone.max_evaluations = 120;
  RecordingRosenbrock g;
  RunGlobalSearch(g, best->x, alone);
  ASSERT_EQ(g.seen.size(), 120u);
  for (std::size_t i = 0; i < g.seen.size(); ++i) {
    ASSERT_EQ(g.seen[i].x, f.seen[60 + i].x) << "evaluation " << i;
  }
  EXPECT_LE(r.cost, best->cost);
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

// The constrained form reaches the corner where the two terms tie on the active limit, from a
// start away from it; the point it returns is its lowest Cost(). The penalised optimum lies
// past the limit by c = 2.5e-5 (x1 = 0.5 - 1.25e-5: the slope 0.5 of 0.5 max f against the
// hinge's 2e4 c^2 / 4), 3.1e-6 below 0.625, so a Cost() within 1e-4 of 0.625 at a point within
// 1e-3 of x* is the constrained minimum to COBYLA's own tolerance.
TEST(ConstrainedLocal, FindsTheTieOnTheActiveLimit) {
  test::PenalisedMinimax f;
  const auto r = RunConstrainedLocal(f, Eigen::Vector2d(1.5, 1.5), 300, Eigen::Vector2d(0.2, 0.2));
  EXPECT_LE(r.evaluations, 300);
  EXPECT_EQ(f.evaluations, r.evaluations);
  EXPECT_NEAR(r.x[0], 0.0, 1e-3);
  EXPECT_NEAR(r.x[1], 0.5, 1e-3);
  EXPECT_NEAR(r.cost, 0.625, 1e-4);
  EXPECT_EQ(r.cost, f.Cost(r.x));
  // No x is simulated twice: COBYLA's steps in t alone (its first ones among them) reuse one.
  auto xs = f.simulated;
  std::sort(xs.begin(), xs.end());
  EXPECT_EQ(std::adjacent_find(xs.begin(), xs.end()), xs.end());
  EXPECT_EQ(static_cast<long>(xs.size()), r.evaluations);
}

TEST(ConstrainedLocal, TheBudgetIsExactAndAStopEndsIt) {
  test::PenalisedMinimax f;
  const auto r = RunConstrainedLocal(f, Eigen::Vector2d(1.5, 1.5), 12, Eigen::Vector2d(0.2, 0.2));
  EXPECT_EQ(r.evaluations, 12);
  EXPECT_EQ(f.evaluations, 12);
  EXPECT_EQ(r.status, "maxeval_reached");
  test::PenalisedMinimax g;
  g.stop_after = 7;
  const auto s = RunConstrainedLocal(g, Eigen::Vector2d(1.5, 1.5), 300, Eigen::Vector2d(0.2, 0.2));
  EXPECT_TRUE(s.interrupted);
  EXPECT_EQ(s.status, "interrupted");
  EXPECT_EQ(s.evaluations, 7);
}

// A failed run (every constraint violated by 1e3) turns COBYLA away: it steps into the failed
// region x0 > 0.01 and still ends at the constrained minimum beside it. A start that fails keeps
// the start; the objective's own exception reaches the caller.
TEST(ConstrainedLocal, AFailedRunTurnsItAwayAndAnExceptionReachesTheCaller) {
  test::PenalisedMinimax f;
  f.fail_above = 0.01;
  const auto r = RunConstrainedLocal(f, Eigen::Vector2d(-0.5, 1.5), 300, Eigen::Vector2d(0.4, 0.2));
  long failed = 0;
  for (const auto& x : f.simulated) failed += x[0] > f.fail_above;
  EXPECT_GT(failed, 0);  // the test exercises failures
  EXPECT_NEAR(r.cost, 0.625, 1e-3);
  EXPECT_EQ(r.cost, f.Cost(r.x));

  test::PenalisedMinimax starts_failed;
  starts_failed.fail_above = -1;
  const auto s =
      RunConstrainedLocal(starts_failed, Eigen::Vector2d(0, 1), 300, Eigen::Vector2d(0.2, 0.2));
  EXPECT_EQ(s.status, "start_failed");
  EXPECT_EQ(s.evaluations, 1);
  EXPECT_EQ(s.x, Eigen::Vector2d(0, 1));

  test::PenalisedMinimax throws;
  throws.throw_at = 5;
  try {
    RunConstrainedLocal(throws, Eigen::Vector2d(1.5, 1.5), 300, Eigen::Vector2d(0.2, 0.2));
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "planted failure in the objective");
  }
}

TEST(ConstrainedLocal, AnObjectiveWithoutTheFormKeepsItsStart) {
  test::Rosenbrock f;  // LeastSquaresObjective's default: no constrained form
  const auto r = RunConstrainedLocal(f, Eigen::Vector2d(-1.2, 1), 100, Eigen::Vector2d(0.1, 0.1));
  EXPECT_EQ(r.status, "no_constrained_form");
  EXPECT_EQ(r.evaluations, 0);
  EXPECT_EQ(f.evaluations, 0);
  EXPECT_FALSE(std::isfinite(r.cost));
  EXPECT_EQ(r.x, Eigen::Vector2d(-1.2, 1));
}

}  // namespace
}  // namespace smctune
