#include "smctune/objective/robust_objective.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "smctune/config/run_config.h"
#include "smctune/config/tune_config.h"
#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/search_space.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

// A small scenario set: the robot over 3 s with two disturbance amplitudes and two mass scales.
struct Fixture {
  Fixture(Aggregation aggregation, int threads) {
    for (double amplitude : {0.0, 10.0}) {
      for (double scale : {0.8, 1.2}) {
        RunConfig run = test::PaperRun(
            "robot_2dof", "intsmc", "tracking",
            {"scenario.horizon_s=3", "scenario.disturbance_amplitude=" + FormatNumber(amplitude),
             "scenario.disturbance_start_s=1", "scenario.disturbance_end_s=2",
             "scenario.m2_scale=" + FormatNumber(scale)});
        TuningScenario m;
        m.label = "a" + FormatNumber(amplitude) + " s" + FormatNumber(scale);
        m.plants = std::move(run.plants);
        m.scenario = run.scenario;
        m.window = {0, 3};
        m.nominal = members.empty();
        m.normalisation = {0.5, 0.25};
        members.push_back(std::move(m));
        if (!controller) {
          controller = std::move(run.controller);
          gains = run.gains;
          simulation = run.simulation;
        }
      }
    }
    for (const auto& s : controller->gain_specs()) {
      space.push_back({s.name, s.search_lower, s.search_upper, s.log_scale});
    }
    const std::vector<double> none(2, std::nan(""));
    limits = {none, none, none, none};
    options.aggregation = aggregation;
    options.cvar_level = 0.5;
    options.threads = threads;
  }
  RobustObjective Make() const {
    return RobustObjective(*controller, members, space, limits, simulation, options);
  }
  std::vector<TuningScenario> members;
  std::unique_ptr<Controller> controller;
  Gains gains;
  SimulationOptions simulation;
  std::vector<SearchDimension> space;
  EffortLimits limits;
  RobustObjectiveOptions options;
};

TEST(RobustObjective, CostIsHalfTheSquaredResidualsForEveryAggregation) {
  for (Aggregation a : {Aggregation::kWorst, Aggregation::kMean, Aggregation::kCvar}) {
    Fixture f(a, 2);
    RobustObjective objective = f.Make();
    const Eigen::VectorXd x = objective.Encode(f.gains);
    const GainEvaluation e = objective.Evaluate(f.gains);
    ASSERT_TRUE(e.ok);
    objective.FreezeWeights(x);  // the weights of the aggregate at x
    Eigen::VectorXd r;
    ASSERT_TRUE(objective.Residuals(x, &r));
    EXPECT_EQ(r.size(), objective.num_residuals());
    // Same simulations, different summation order: equal to round-off.
    EXPECT_NEAR(0.5 * r.squaredNorm(), objective.Cost(x), 1e-12 * e.cost) << ToString(a);
    // The aggregate itself.
    std::vector<double> squared;
    for (double j : e.scenario_score) squared.push_back(j * j);
    std::sort(squared.rbegin(), squared.rend());
    const double expected = a == Aggregation::kWorst ? squared[0]
                            : a == Aggregation::kMean
                                ? (squared[0] + squared[1] + squared[2] + squared[3]) / 4
                                : (squared[0] + squared[1]) / 2;  // cvar 0.5 of 4 members
    EXPECT_NEAR(e.aggregate, expected, 1e-14 * expected) << ToString(a);
    EXPECT_EQ(e.penalty, 0.0);
  }
}

TEST(RobustObjective, ScoresAreNormalisedRmse) {
  Fixture f(Aggregation::kWorst, 1);
  const GainEvaluation e = f.Make().Evaluate(f.gains);
  for (std::size_t s = 0; s < e.rmse.size(); ++s) {
    const double expected =
        std::sqrt(0.5 * (std::pow(e.rmse[s][0] / 0.5, 2) + std::pow(e.rmse[s][1] / 0.25, 2)));
    EXPECT_NEAR(e.scenario_score[s], expected, 1e-14 * expected);
  }
}

TEST(RobustObjective, ResultsDoNotDependOnTheThreadCount) {
  Fixture one(Aggregation::kWorst, 1), two(Aggregation::kWorst, 2);
  const GainEvaluation a = one.Make().Evaluate(one.gains), b = two.Make().Evaluate(two.gains);
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.rmse, b.rmse);
}

TEST(RobustObjective, EffortPenaltyIsASmoothHinge) {
  Fixture f(Aggregation::kMean, 2);
  f.options.constraint_weight = 10;
  const GainEvaluation free = f.Make().Evaluate(f.gains);
  const double peak = free.nominal_effort[0].max_abs;
  f.limits.max_abs = {0.5 * peak, std::nan("")};  // violated by 100 % of the limit
  const GainEvaluation limited = f.Make().Evaluate(f.gains);
  // p = weight * (peak - limit) / limit = 10 * 1, penalty = 0.5 p^2 = 50.
  EXPECT_NEAR(limited.penalty, 50.0, 1e-9);
  EXPECT_NEAR(limited.cost, free.cost + 50.0, 1e-9);
}

TEST(RobustObjective, AFailedRunIsAFinitePenaltyThatGrowsWithHowEarlyItFailed) {
  Fixture f(Aggregation::kWorst, 2);
  f.simulation.max_num_steps = 300;  // the robot needs ~600: fails part way
  RobustObjective objective = f.Make();
  const GainEvaluation late = objective.Evaluate(f.gains);
  ASSERT_FALSE(late.ok);
  EXPECT_GT(late.cost, f.options.failure_penalty);
  EXPECT_LT(late.cost, 2 * f.options.failure_penalty);
  f.simulation.max_num_steps = 1;  // fails at once
  const GainEvaluation early = f.Make().Evaluate(f.gains);
  EXPECT_GT(early.cost, late.cost);
  Eigen::VectorXd r;
  EXPECT_FALSE(objective.Residuals(objective.Encode(f.gains), &r));  // Ceres rejects the step
  EXPECT_THAT(late.failures.front(), ::testing::HasSubstr("too_much_work"));
}

TEST(RobustObjective, SearchCoordinatesAreLogForLogScaleGains) {
  Fixture f(Aggregation::kWorst, 1);
  const RobustObjective objective = f.Make();
  const Eigen::VectorXd x = objective.Encode(f.gains);
  EXPECT_DOUBLE_EQ(x[0], std::log(0.1));   // c1, log scale
  EXPECT_DOUBLE_EQ(x[2], 1.001);           // alpha1, linear
  EXPECT_TRUE(objective.Decode(x).isApprox(f.gains, 1e-15));
  EXPECT_DOUBLE_EQ(objective.lower_bounds()[4], std::log(0.1));  // K
}

}  // namespace
}  // namespace smctune
