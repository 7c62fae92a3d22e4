#include "smctune/objective/robust_objective.h"
#include "smctune/sim/simulate.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>

#include "smctune/config/run_config.h"
#include "smctune/config/tune_config.h"
#include "smctune/core/same_bits.h"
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
  // The objective with `limits` on every member, penalised on the nominal one only (or on
  // every member with `constrain_all`).
  RobustObjective Make(bool constrain_all = false) {
    for (auto& m : members) {
      m.limits = limits;
      m.constrained = m.nominal || constrain_all;
    }
    return RobustObjective(*controller, members, space, simulation, options);
  }
  std::vector<TuningScenario> members;
  std::unique_ptr<Controller> controller;
  Gains gains;
  SimulationOptions simulation;
  std::vector<SearchDimension> space;
  EffortLimits limits;
  RobustObjectiveOptions options;
};

// best_point() is where best_cost() was evaluated, through each kind of evaluation (Cost,
// FreezeWeights, Residuals, ConstrainedForm; the memo's lookups are Cost's). The points are taken
// from the highest cost to the lowest, so that every call sets a new best and its own point is
// checked. A best cost replayed from a journal has no point.
TEST(RobustObjective, TheBestPointIsWhereTheBestCostWasEvaluated) {
  Fixture f(Aggregation::kWorst, 1);
  const Eigen::VectorXd x0 = f.Make().Encode(f.gains);
  std::vector<Eigen::VectorXd> points(4, x0);
  points[1][0] += 0.5;
  points[2][1] -= 0.3;
  points[3][3] += 0.2;
  RobustObjective reference = f.Make();  // each point's cost: the same bits by every path
  std::vector<double> costs;
  for (const auto& x : points) costs.push_back(reference.Cost(x));
  std::vector<std::size_t> order = {0, 1, 2, 3};
  std::sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return costs[i] > costs[j]; });
  for (std::size_t k = 1; k < order.size(); ++k) {
    ASSERT_LT(costs[order[k]], costs[order[k - 1]]) << "the case needs four different costs";
  }
  RobustObjective objective = f.Make();
  EXPECT_EQ(objective.best_point().size(), 0);
  const auto same = [](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    return a.size() == b.size() && a == b;
  };
  Eigen::VectorXd r;
  std::vector<double> terms, constraints;
  double constrained_cost = 0;
  const std::vector<std::function<void(const Eigen::VectorXd&)>> kinds = {
      [&](const Eigen::VectorXd& x) { objective.Cost(x); },
      [&](const Eigen::VectorXd& x) { objective.FreezeWeights(x); },
      [&](const Eigen::VectorXd& x) { objective.Residuals(x, &r); },
      [&](const Eigen::VectorXd& x) {
        objective.ConstrainedForm(x, &terms, &constraints, &constrained_cost);
      }};
  for (std::size_t k = 0; k < kinds.size(); ++k) {
    const std::size_t p = order[k];
    kinds[k](points[p]);
    EXPECT_EQ(objective.best_cost(), costs[p]) << "call " << k;
    EXPECT_TRUE(same(objective.best_point(), points[p])) << "call " << k;
  }
  const std::size_t lowest = order.back();
  objective.CountReplayed(3, costs[lowest] * 2);  // higher: the point stays
  EXPECT_TRUE(same(objective.best_point(), points[lowest]));
  objective.CountReplayed(3, costs[lowest] / 2);  // lower, and no point is known for it
  EXPECT_EQ(objective.best_cost(), costs[lowest] / 2);
  EXPECT_EQ(objective.best_point().size(), 0);
}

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

// LowestSinceFreeze: nothing before FreezeWeights, then the lowest successful evaluation since
// (Cost and Residuals alike), reset by the next FreezeWeights.
TEST(RobustObjective, TracksTheLowestPointSinceTheWeightsWereFrozen) {
  Fixture f(Aggregation::kWorst, 2);
  RobustObjective objective = f.Make();
  const Eigen::VectorXd x0 = objective.Encode(f.gains);
  Eigen::VectorXd x1 = x0, x2 = x0, lowest;
  x1[0] += 0.05;
  x2[0] -= 0.05;
  double cost = 0;
  objective.Cost(x1);
  EXPECT_FALSE(objective.LowestSinceFreeze(&lowest, &cost));
  const double c0 = objective.FreezeWeights(x0);
  ASSERT_TRUE(objective.LowestSinceFreeze(&lowest, &cost));
  EXPECT_EQ(lowest, x0);
  EXPECT_EQ(cost, c0);
  const double c1 = objective.Cost(x1);
  Eigen::VectorXd r;
  ASSERT_TRUE(objective.Residuals(x2, &r));
  const double c2 = objective.Cost(x2);
  ASSERT_TRUE(objective.LowestSinceFreeze(&lowest, &cost));
  EXPECT_EQ(cost, std::min({c0, c1, c2}));
  EXPECT_EQ(lowest, cost == c0 ? x0 : cost == c1 ? x1 : x2);
  objective.FreezeWeights(x1);
  ASSERT_TRUE(objective.LowestSinceFreeze(&lowest, &cost));
  EXPECT_EQ(lowest, x1);
}

TEST(RobustObjective, ResultsDoNotDependOnTheThreadCount) {
  Fixture one(Aggregation::kWorst, 1), two(Aggregation::kWorst, 2);
  const GainEvaluation a = one.Make().Evaluate(one.gains), b = two.Make().Evaluate(two.gains);
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.rmse, b.rmse);
}

// PrefetchResiduals only moves the work: every Residuals call returns, counts and tracks what it
// does without the hint, in any order of the calls, for hinted points, points asked twice and a
// point never hinted; a change of the integrator drops the hinted runs.
TEST(RobustObjective, PrefetchedResidualsAreThoseOfTheCallsWithoutIt) {
  Fixture f(Aggregation::kWorst, 2);
  RobustObjective hinted = f.Make(true), plain = f.Make(true);
  const Eigen::VectorXd x0 = hinted.Encode(f.gains);
  Eigen::VectorXd x1 = x0, x2 = x0, x3 = x0;
  x1[0] += 0.05;
  x2[1] -= 0.05;
  x3[2] += 0.02;
  hinted.FreezeWeights(x0);
  plain.FreezeWeights(x0);
  hinted.PrefetchResiduals({x0, x1, x2});
  EXPECT_EQ(hinted.prefetched(), 3u);
  // x2, x0 and x1 come from the hinted runs (each once: the count falls), x3 is simulated when
  // asked for, and x1 again comes from the runs Residuals keeps of its last point.
  const std::vector<const Eigen::VectorXd*> order = {&x2, &x0, &x3, &x1, &x1};
  const std::vector<std::size_t> left = {2, 1, 1, 0, 0};
  for (std::size_t k = 0; k < order.size(); ++k) {
    Eigen::VectorXd a, b;
    ASSERT_EQ(hinted.Residuals(*order[k], &a), plain.Residuals(*order[k], &b));
    EXPECT_TRUE(a == b) << "call " << k;
    EXPECT_EQ(hinted.prefetched(), left[k]) << "call " << k;
  }
  EXPECT_EQ(hinted.evaluations(), plain.evaluations());
  EXPECT_EQ(hinted.best_cost(), plain.best_cost());
  Eigen::VectorXd lowest_a, lowest_b;
  double cost_a = 0, cost_b = 0;
  ASSERT_TRUE(hinted.LowestSinceFreeze(&lowest_a, &cost_a));
  ASSERT_TRUE(plain.LowestSinceFreeze(&lowest_b, &cost_b));
  EXPECT_EQ(lowest_a, lowest_b);
  EXPECT_EQ(cost_a, cost_b);

  SimulationOptions tighter = f.simulation;
  tighter.rel_tol *= 1e-2;
  tighter.abs_tol *= 1e-2;
  hinted.PrefetchResiduals({x0});
  hinted.set_simulation(tighter);
  EXPECT_EQ(hinted.prefetched(), 0u);
  plain.set_simulation(tighter);
  Eigen::VectorXd a, b;
  ASSERT_TRUE(hinted.Residuals(x0, &a));
  ASSERT_TRUE(plain.Residuals(x0, &b));
  EXPECT_TRUE(a == b) << "a run at the previous tolerances was used";
}

// Residuals keeps its last point's runs: asked again, or hinted for a Jacobian, that point is not
// simulated again, and every result is that of a new objective asked once. Another integrator
// setting drops the kept runs.
TEST(RobustObjective, TheLastResidualsPointIsNotSimulatedAgain) {
  for (int threads : {1, 2}) {
    Fixture f(Aggregation::kWorst, threads);
    RobustObjective kept = f.Make(true);
    const long m = static_cast<long>(f.members.size());
    const Eigen::VectorXd x0 = kept.Encode(f.gains);
    Eigen::VectorXd x1 = x0;
    x1[0] += 0.05;
    kept.FreezeWeights(x0);
    const long base = kept.member_runs(), base_evaluations = kept.evaluations();
    SimulationOptions simulation = f.simulation;
    // Residuals at x, those of a new objective, after which `runs` member runs were made in all.
    const auto same = [&](const Eigen::VectorXd& x, long runs, const char* what) {
      RobustObjective fresh = f.Make(true);
      fresh.FreezeWeights(x0);
      fresh.set_simulation(simulation);
      Eigen::VectorXd a, b;
      ASSERT_EQ(kept.Residuals(x, &a), fresh.Residuals(x, &b)) << what;
      EXPECT_TRUE(a.size() == b.size() &&
                  SameBits(a.data(), b.data(), static_cast<std::size_t>(a.size())))
          << what << ", threads " << threads;
      EXPECT_EQ(kept.member_runs() - base, runs) << what << ", threads " << threads;
    };
    same(x0, m, "x0");
    same(x0, m, "x0 again");
    // A Jacobian at the last point (one thread prefetches nothing): only x1 is simulated.
    kept.PrefetchResiduals({x0, x1});
    EXPECT_EQ(kept.member_runs() - base, threads > 1 ? 2 * m : m) << "threads " << threads;
    same(x0, threads > 1 ? 2 * m : m, "x0 hinted");
    same(x1, 2 * m, "x1");
    same(x1, 2 * m, "x1 again");
    simulation.rel_tol *= 1e-2;
    simulation.abs_tol *= 1e-2;
    kept.set_simulation(simulation);
    same(x1, 3 * m, "x1 at tighter tolerances");
    EXPECT_EQ(kept.evaluations() - base_evaluations, 6) << "every call counts";
  }
}

TEST(RobustObjective, OneThreadSimulatesNothingAhead) {
  Fixture f(Aggregation::kWorst, 1);
  RobustObjective objective = f.Make();
  objective.PrefetchResiduals({objective.Encode(f.gains)});
  EXPECT_EQ(objective.prefetched(), 0u);
}

TEST(RobustObjective, EffortPenaltyIsASmoothHinge) {
  Fixture f(Aggregation::kMean, 2);
  f.options.constraint_weight = 10;
  const GainEvaluation free = f.Make().Evaluate(f.gains);
  const double peak = free.effort[0][0].max_abs;
  f.limits.max_abs = {0.5 * peak, std::nan("")};  // violated by 100 % of the limit
  const GainEvaluation limited = f.Make().Evaluate(f.gains);
  // p = weight * (peak - limit) / limit = 10 * 1, penalty = 0.5 p^2 = 50.
  EXPECT_NEAR(limited.penalty, CappedPenalty(50.0, f.options.failure_penalty), 1e-9);
  EXPECT_NEAR(limited.cost, free.cost + CappedPenalty(50.0, f.options.failure_penalty), 1e-9);
}

// The cap keeps the order of penalties and stays below half the failure penalty, so a run that
// succeeds never costs more than one that fails (cost of a failure >= failure_penalty).
TEST(RobustObjective, ThePenaltyCapKeepsOrderAndStaysBelowAFailure) {
  const double fp = 1e4;
  EXPECT_EQ(CappedPenalty(0, fp), 0.0);
  EXPECT_NEAR(CappedPenalty(50, fp), 50, 50.0 * 50 / 5e3);  // ~ raw when small
  double previous = 0;
  for (double raw : {1.0, 1e2, 1e3, 1e4, 1e6, 1e12}) {
    const double p = CappedPenalty(raw, fp);
    EXPECT_GT(p, previous);
    EXPECT_LT(p, 0.5 * fp + 1e-9);
    previous = p;
  }
}

TEST(RobustObjective, LimitsArePenalisedOnEveryConstrainedMemberAndReportedOnEveryMember) {
  Fixture f(Aggregation::kMean, 2);
  f.options.constraint_weight = 10;
  const GainEvaluation free = f.Make().Evaluate(f.gains);
  // A limit below every member's RMS torque of joint 1: broken on all 4 members.
  double lowest = HUGE_VAL;
  for (const auto& member : free.effort) lowest = std::min(lowest, member[0].rms);
  f.limits.rms = {0.5 * lowest, std::nan("")};
  const GainEvaluation nominal_only = f.Make(false).Evaluate(f.gains);
  const GainEvaluation every = f.Make(true).Evaluate(f.gains);
  ASSERT_EQ(nominal_only.breaks.size(), 4u);  // reported on every member either way
  ASSERT_EQ(every.breaks.size(), 4u);
  double expected_all = 0;
  for (std::size_t s = 0; s < 4; ++s) {
    const LimitBreak& b = every.breaks[s];
    EXPECT_EQ(b.member, static_cast<int>(s));
    EXPECT_EQ(b.input, 0);
    EXPECT_EQ(b.limit, "rms");
    EXPECT_EQ(b.value, free.effort[s][0].rms);
    const double p = 10 * (b.value - b.bound) / b.bound;
    expected_all += 0.5 * p * p;
  }
  const double p0 = 10 * (free.effort[0][0].rms - f.limits.rms[0]) / f.limits.rms[0];
  const double fp = f.options.failure_penalty;
  EXPECT_NEAR(nominal_only.penalty, CappedPenalty(0.5 * p0 * p0, fp), 1e-12 * nominal_only.penalty);
  EXPECT_NEAR(every.penalty, CappedPenalty(expected_all, fp), 1e-12 * expected_all);
  // 5 penalty residuals per input per constrained member, 1 (the command range) per other one.
  EXPECT_EQ(f.Make(true).num_residuals() - f.Make(false).num_residuals(), 3 * (5 - 1) * 2);
}

// The constrained form: terms are J_s^2 per member under worst (the aggregate under mean), the
// constraints are (value - limit) / limit of every finite limit the cost penalises, in its
// residual order (so w max(0, c) is the penalty residual), and the cost is Cost()'s.
TEST(RobustObjective, TheConstrainedFormIsThePenalisedCostsTermsAndSignedLimits) {
  for (auto aggregation : {Aggregation::kWorst, Aggregation::kMean}) {
    SCOPED_TRACE(std::string(ToString(aggregation)));
    Fixture f(aggregation, 2);
    f.options.constraint_weight = 10;
    const GainEvaluation free = f.Make().Evaluate(f.gains);
    // Broken on member 0 (nominal), met on the others (whose limit is above their RMS).
    f.limits.rms = {0.5 * free.effort[0][0].rms, std::nan("")};
    RobustObjective objective = f.Make(true);
    const Eigen::VectorXd x = objective.Encode(f.gains);
    const GainEvaluation e = objective.Evaluate(objective.Decode(x));
    std::vector<double> terms, constraints;
    double cost = 0;
    ASSERT_TRUE(objective.ConstrainedForm(x, &terms, &constraints, &cost));
    EXPECT_EQ(cost, objective.Cost(x));
    if (aggregation == Aggregation::kWorst) {
      ASSERT_EQ(terms.size(), 4u);
      for (std::size_t s = 0; s < 4; ++s) {
        EXPECT_DOUBLE_EQ(terms[s], e.scenario_score[s] * e.scenario_score[s]);
      }
      EXPECT_DOUBLE_EQ(*std::max_element(terms.begin(), terms.end()), e.aggregate);
    } else {
      ASSERT_EQ(terms.size(), 1u);
      EXPECT_DOUBLE_EQ(terms[0], e.aggregate);
    }
    // One finite limit (rms of input 0) per member, plus no command range on the robot.
    ASSERT_EQ(constraints.size(), 4u);
    for (std::size_t s = 0; s < 4; ++s) {
      const double limit = f.limits.rms[0];
      EXPECT_DOUBLE_EQ(constraints[s], (e.effort[s][0].rms - limit) / limit);
    }
    EXPECT_GT(constraints[0], 0.0);
    double raw = 0;
    for (const double c : constraints) raw += 0.5 * std::pow(10 * std::max(0.0, c), 2);
    EXPECT_NEAR(e.penalty, CappedPenalty(raw, f.options.failure_penalty), 1e-12 * e.penalty);
  }
}

// Cost() runs the members whose effort it does not penalise without the law at the output
// points; its cost is Evaluate's bit for bit, for every aggregation and measure, while only
// Evaluate reports those members' breaks.
TEST(RobustObjective, CostSkipsTheEffortItDoesNotPenaliseAndIsEvaluatesCost) {
  for (auto aggregation : {Aggregation::kWorst, Aggregation::kMean, Aggregation::kCvar}) {
    for (auto measure : {ErrorMeasure::kRmse, ErrorMeasure::kItae}) {
      SCOPED_TRACE(std::string(ToString(aggregation)) + " " + std::string(ToString(measure)));
      Fixture f(aggregation, 2);
      f.options.measure = measure;
      f.options.constraint_weight = 10;
      const GainEvaluation free = f.Make().Evaluate(f.gains);
      f.limits.rms = {0.5 * free.effort[0][0].rms, std::nan("")};  // broken on the nominal
      RobustObjective objective = f.Make(false);
      const Eigen::VectorXd x = objective.Encode(f.gains);
      const GainEvaluation e = objective.Evaluate(objective.Decode(x));
      ASSERT_TRUE(e.ok);
      EXPECT_GT(e.penalty, 0.0);
      EXPECT_EQ(e.effort.size(), 4u);
      for (const auto& member : e.effort) EXPECT_EQ(member.size(), 2u);
      EXPECT_EQ(objective.Cost(x), e.cost);
    }
  }
}

// The command range is penalised on every member, constrained or not: on the hydraulic axis
// with the valve limited to 1 V the command leaves the range on both members; the penalty is
// w excess / RangeScale per member and the breaks carry the excess in volts.
TEST(RobustObjective, TheCommandRangeIsPenalisedOnEveryMember) {
  std::vector<TuningScenario> members;
  std::unique_ptr<Controller> controller;
  Gains gains;
  SimulationOptions simulation;
  for (double delta : {0.0, 60.0}) {
    RunConfig run = test::PaperRun("hydraulic_axis", "intsmc", "tracking",
                                   {"plant.max_input=1", "scenario.horizon_s=1",
                                    "scenario.delta=" + FormatNumber(delta)});
    TuningScenario m;
    m.label = "delta " + FormatNumber(delta);
    m.plants = std::move(run.plants);
    m.scenario = run.scenario;
    m.window = {0, 1};
    m.nominal = members.empty();
    m.constrained = m.nominal;
    m.normalisation = {1};
    const std::vector<double> none(1, std::nan(""));
    m.limits = {none, none, none, none, {0.0}};
    members.push_back(std::move(m));
    controller = std::move(run.controller);
    gains = run.gains;
    simulation = run.simulation;
  }
  std::vector<SearchDimension> space;
  for (const auto& s : controller->gain_specs()) {
    space.push_back({s.name, s.search_lower, s.search_upper, s.log_scale});
  }
  RobustObjectiveOptions options;
  options.constraint_weight = 10;
  const GainEvaluation e = RobustObjective(*controller, members, space, simulation, options).Evaluate(gains);
  ASSERT_TRUE(e.ok);
  ASSERT_EQ(e.breaks.size(), 2u);
  double expected = 0;
  for (std::size_t s = 0; s < 2; ++s) {
    const LimitBreak& b = e.breaks[s];
    EXPECT_EQ(b.member, static_cast<int>(s));
    EXPECT_EQ(b.limit, "command_range");
    EXPECT_EQ(b.excess, e.effort[s][0].command_excess);
    EXPECT_GT(b.excess, 0.0);
    EXPECT_EQ(b.value, b.excess / 1.0);  // RangeScale(-1, 1) = 1 V
    const double p = 10 * b.value / 1.0;  // LimitScale of the command range: 1 (value is relative)
    expected += 0.5 * p * p;
  }
  EXPECT_NEAR(e.penalty, CappedPenalty(expected, options.failure_penalty), 1e-12 * expected);
  EXPECT_EQ(FeasibleMembers(e), std::vector<bool>({false, false}));
  EXPECT_LT(e.cost, options.failure_penalty);
}

TEST(RobustObjective, ScoresUseTheChosenMeasureAndCostIsStillHalfTheSquaredResiduals) {
  for (ErrorMeasure measure : {ErrorMeasure::kIae, ErrorMeasure::kItae, ErrorMeasure::kMaxAbs}) {
    SCOPED_TRACE(std::string(ToString(measure)));
    Fixture f(Aggregation::kCvar, 2);
    f.options.measure = measure;
    RobustObjective objective = f.Make();
    const GainEvaluation e = objective.Evaluate(f.gains);
    ASSERT_TRUE(e.ok);
    for (std::size_t s = 0; s < f.members.size(); ++s) {
      // The measure recomputed from an independent run of the same member.
      const auto& m = f.members[s];
      const SimulationResult run = Simulate(*m.plants.truth, *m.plants.nominal, *f.controller,
                                            f.gains, m.scenario, f.simulation);
      const int n = m.plants.truth->chain_order();
      double mean_sq = 0;
      for (int c = 0; c < 2; ++c) {
        const double v = MeasureError(measure, run.trajectory.time,
                                      run.trajectory.errors.col(c * n), m.window);
        EXPECT_EQ(e.measure[s][static_cast<std::size_t>(c)], v);
        mean_sq += std::pow(v / m.normalisation[static_cast<std::size_t>(c)], 2) / 2;
      }
      EXPECT_NEAR(e.scenario_score[s], std::sqrt(mean_sq), 1e-14 * std::sqrt(mean_sq));
    }
    const Eigen::VectorXd x = objective.Encode(f.gains);
    objective.FreezeWeights(x);
    Eigen::VectorXd r;
    ASSERT_TRUE(objective.Residuals(x, &r));
    // One per member and channel; 5 per input on the nominal member, 1 (the command range) per
    // input on the 3 others.
    EXPECT_EQ(r.size(), 4 * 2 + 5 * 2 + 1 * 2 * 3);
    EXPECT_NEAR(0.5 * r.squaredNorm(), objective.Cost(x), 1e-12 * e.cost);  // same runs
  }
}

TEST(RobustObjective, RequirementsArePenalisedAndReportedOnEveryMemberOfTheScenario) {
  Fixture f(Aggregation::kMean, 2);
  f.options.constraint_weight = 10;
  const GainEvaluation free = f.Make().Evaluate(f.gains);
  // A final-error requirement at half the smallest final error of joint 1 over the members.
  Requirements q;
  double smallest = HUGE_VAL;
  std::vector<double> final_errors;
  for (const auto& m : f.members) {
    const SimulationResult run = Simulate(*m.plants.truth, *m.plants.nominal, *f.controller,
                                          f.gains, m.scenario, f.simulation);
    const auto& tr = run.trajectory;
    const Eigen::Index last = tr.num_samples() - 1;
    for (int c = 0; c < 2; ++c) final_errors.push_back(std::abs(tr.errors(last, c * 2)));
    smallest = std::min(smallest, final_errors[final_errors.size() - 2]);
  }
  q.final_error = 0.5 * smallest;
  for (auto& m : f.members) m.requirements = q;
  RobustObjective objective = f.Make();
  const GainEvaluation e = objective.Evaluate(f.gains);
  double expected = 0;
  int broken = 0;
  for (double v : final_errors) {
    const double p = 10 * std::max(0.0, v - q.final_error) / q.final_error;
    expected += 0.5 * p * p;
    broken += v > q.final_error * 1.01;
  }
  EXPECT_NEAR(e.penalty, CappedPenalty(expected, f.options.failure_penalty), 1e-9 * expected);
  EXPECT_NEAR(e.cost, free.cost + CappedPenalty(expected, f.options.failure_penalty), 1e-9 * expected);
  EXPECT_EQ(static_cast<int>(e.requirement_breaks.size()), broken);
  EXPECT_GE(broken, 4);  // joint 1 on every member at least
  for (const auto& b : e.requirement_breaks) EXPECT_EQ(b.limit, "final_error");
  EXPECT_EQ(objective.num_residuals(), f.Make().num_residuals());
}

// Where one member's run fails, the requirements the members that ran miss are still listed (a
// report names them; before, a failure left the list empty); the cost is the failure penalty.
TEST(RobustObjective, RequirementBreaksAreListedWhereAnotherMemberFails) {
  Fixture f(Aggregation::kWorst, 2);
  Requirements q;
  q.max_error = 0;  // every channel that starts off the reference misses it
  for (auto& m : f.members) m.requirements = q;
  const GainEvaluation all = f.Make().Evaluate(f.gains);
  ASSERT_TRUE(all.ok);
  ASSERT_FALSE(all.requirement_breaks.empty());
  // The last member driven off by a huge disturbance: its run fails.
  RunConfig run = test::PaperRun("robot_2dof", "intsmc", "tracking",
                                 {"scenario.horizon_s=3", "scenario.disturbance_amplitude=1e12",
                                  "scenario.disturbance_start_s=1", "scenario.disturbance_end_s=2"});
  f.members.back().plants = std::move(run.plants);
  f.members.back().scenario = run.scenario;
  const GainEvaluation e = f.Make().Evaluate(f.gains);
  ASSERT_FALSE(e.ok);
  EXPECT_GE(e.cost, f.options.failure_penalty);
  std::vector<LimitBreak> expected;
  const int failed = static_cast<int>(f.members.size()) - 1;
  for (const auto& b : all.requirement_breaks) {
    if (b.member != failed) expected.push_back(b);
  }
  ASSERT_FALSE(expected.empty());
  ASSERT_EQ(e.requirement_breaks.size(), expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) {
    EXPECT_EQ(e.requirement_breaks[k].member, expected[k].member);
    EXPECT_EQ(e.requirement_breaks[k].input, expected[k].input);
    EXPECT_EQ(e.requirement_breaks[k].value, expected[k].value);  // the same runs
  }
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

// Every member run is counted by outcome under its integrator setting: successes, failures (with
// the longest) and runs cut short beside a failed member, with their wall times.
TEST(RobustObjective, CountsItsRunsByOutcomeAndSetting) {
  Fixture f(Aggregation::kWorst, 2);
  RobustObjective objective = f.Make();
  EXPECT_TRUE(objective.run_statistics().empty());
  objective.Evaluate(f.gains);
  objective.Evaluate(f.gains);
  auto runs = objective.run_statistics();
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].settings, std::string(ToString(f.simulation.method)) + " at rel_tol " +
                                  FormatNumber(f.simulation.rel_tol));
  EXPECT_EQ(runs[0].ok, 2 * static_cast<long>(f.members.size()));
  EXPECT_EQ(runs[0].failed + runs[0].abandoned, 0);
  EXPECT_GT(runs[0].ok_s, 0);
  SimulationOptions failing = f.simulation;
  failing.max_num_steps = 300;  // the robot needs ~600: every member fails part way
  failing.rel_tol = 1e-7;       // another setting
  objective.set_simulation(failing);
  objective.Evaluate(f.gains);
  runs = objective.run_statistics();
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[1].ok, 0);
  EXPECT_EQ(runs[1].failed + runs[1].abandoned, static_cast<long>(f.members.size()));
  EXPECT_GT(runs[1].failed, 0);
  EXPECT_GT(runs[1].failed_max_s, 0);
  EXPECT_LE(runs[1].failed_max_s, runs[1].failed_s);
}

// The number of steps `gains` take on member i (a run outside the objective).
long StepsOn(const Fixture& f, std::size_t i, const Gains& gains, const SimulationOptions& o) {
  const TuningScenario& m = f.members[i];
  return Simulate(*m.plants.truth, *m.plants.nominal, *f.controller, gains, m.scenario, o)
      .stats.steps;
}

// With a work reference, each member's step limit is work_limit_factor times the steps the
// reference gains take on it with the same integrator and tolerances (at least kMinWorkLimit, at
// most max_num_steps), for the objective's method and for the one a failed run is retried with;
// set_simulation measures the limits for the new settings. Without a reference: max_num_steps.
TEST(RobustObjective, WorkLimitsAreAMultipleOfTheReferencesStepsOnEachMember) {
  Fixture f(Aggregation::kWorst, 2);
  f.simulation.method = IntegrationMethod::kAdams;
  f.options.work_limit_factor = 50;
  RobustObjective objective = f.Make();
  EXPECT_EQ(objective.work_limit(0), f.simulation.max_num_steps);
  objective.set_work_reference(f.gains);
  for (const double rel_tol : {1e-6, 1e-8}) {
    SimulationOptions o = f.simulation;
    o.rel_tol = rel_tol;
    objective.set_simulation(o);
    for (std::size_t i = 0; i < f.members.size(); ++i) {
      const long adams = StepsOn(f, i, f.gains, o);
      o.method = IntegrationMethod::kBdf;
      const long bdf = StepsOn(f, i, f.gains, o);
      o.method = IntegrationMethod::kAdams;
      ASSERT_GT(50 * std::min(adams, bdf), kMinWorkLimit);
      EXPECT_EQ(objective.work_limit(i), 50 * adams) << i << " " << rel_tol;
      EXPECT_EQ(objective.work_limit(i, IntegrationMethod::kBdf), 50 * bdf) << i << " " << rel_tol;
    }
  }
  f.options.work_limit_factor = 1;  // the reference's few hundred steps: kMinWorkLimit
  RobustObjective floor = f.Make();
  floor.set_work_reference(f.gains);
  EXPECT_EQ(floor.work_limit(0), kMinWorkLimit);
  f.simulation.max_num_steps = 700;  // below the floor: max_num_steps
  RobustObjective capped = f.Make();
  capped.set_work_reference(f.gains);
  EXPECT_EQ(capped.work_limit(0), 700);
  EXPECT_THAT(capped.MemoContext(),
              ::testing::HasSubstr("work_limit_factor 1 retry bdf"));
}

// A gain set that Adams cannot finish within its limit on any member (K = 10^4 against the
// reference's 50: a stiff loop, ~5 10^4 Adams steps on 3 s against ~270) is run again with BDF
// (~220 steps): its cost is that of an objective that integrates with BDF, to the bit. Where
// neither method finishes (max_num_steps below BDF's need), the failure names both.
TEST(RobustObjective, ARunTooCostlyForOneMethodIsRunAgainWithTheOther) {
  Fixture f(Aggregation::kWorst, 2);
  f.simulation.method = IntegrationMethod::kAdams;
  Gains stiff = f.gains;
  stiff[4] = 1e4;  // K
  ASSERT_EQ(f.controller->gain_specs()[4].name, "K");
  RobustObjective objective = f.Make();
  objective.set_work_reference(f.gains);
  for (std::size_t i = 0; i < f.members.size(); ++i) {
    ASSERT_GT(StepsOn(f, i, stiff, f.simulation), objective.work_limit(i));
  }
  const GainEvaluation retried = objective.Evaluate(stiff);
  ASSERT_TRUE(retried.ok);
  f.simulation.method = IntegrationMethod::kBdf;
  const GainEvaluation bdf = f.Make().Evaluate(stiff);
  EXPECT_EQ(retried.cost, bdf.cost);
  EXPECT_EQ(retried.scenario_score, bdf.scenario_score);
  f.options.retry_other_method = false;
  f.simulation.method = IntegrationMethod::kAdams;
  RobustObjective alone = f.Make();
  alone.set_work_reference(f.gains);
  const GainEvaluation cut = alone.Evaluate(stiff);
  ASSERT_FALSE(cut.ok);
  EXPECT_THAT(cut.failures.front(), ::testing::HasSubstr("too_much_work"));
  f.options.retry_other_method = true;
  f.simulation.max_num_steps = 150;  // fewer than either method needs
  RobustObjective neither = f.Make();
  neither.set_work_reference(f.gains);
  const GainEvaluation failed = neither.Evaluate(stiff);
  ASSERT_FALSE(failed.ok);
  EXPECT_THAT(failed.failures.front(), ::testing::HasSubstr("adams: too_much_work"));
  EXPECT_THAT(failed.failures.front(), ::testing::HasSubstr("; bdf: too_much_work"));
  // Where both fail, the point failed where the run that got further did: never a higher cost
  // than without the retry.
  f.options.retry_other_method = false;
  RobustObjective first_only = f.Make();
  first_only.set_work_reference(f.gains);
  EXPECT_LE(failed.cost, first_only.Evaluate(stiff).cost);
}

// Records what Cost() evaluated (a CostMemo that finds nothing).
class EvaluationSpy final : public CostMemo {
 public:
  bool FindCost(const std::string&, const Eigen::VectorXd&, MemoCost*) override { return false; }
  void RecordCost(const std::string&, const Eigen::VectorXd&, const GainEvaluation& e) override {
    last = e;
  }
  GainEvaluation last;
};

// Beside a failed member, Cost() abandons the runs that can no longer fail earlier (relative to
// their horizon): the cost, the failure penalty, is Evaluate's to the bit, on any thread count,
// and the members it abandoned are no failures. (A fresh objective hands its members out in
// order, the later ones after the first failure; members of equal failure fractions fail
// side by side, whatever is abandoned.)
TEST(RobustObjective, BesideAFailedRunCostAbandonsTheRestAndEqualsEvaluateToTheBit) {
  long fewer_failures = 0;
  for (int threads : {1, 2}) {
    for (long steps : {40L, 80L, 120L, 160L, 200L}) {
      Fixture f(Aggregation::kWorst, threads);
      f.simulation.max_num_steps = steps;  // every member fails part way, each at its own time
      f.simulation.method = IntegrationMethod::kBdf;  // as Tune resolves auto (auto runs all out)
      RobustObjective objective = f.Make();
      EvaluationSpy spy;
      objective.set_memo(&spy, "spy");
      const double cost = objective.Cost(objective.Encode(f.gains));
      const GainEvaluation full = f.Make().Evaluate(f.gains);
      ASSERT_FALSE(full.ok);
      EXPECT_EQ(cost, full.cost) << steps << " " << threads;
      EXPECT_FALSE(spy.last.ok);
      EXPECT_GE(spy.last.failures.size(), 1u);
      EXPECT_LE(spy.last.failures.size(), full.failures.size());
      for (const auto& failure : spy.last.failures) {  // a subset of the true failures
        EXPECT_NE(std::find(full.failures.begin(), full.failures.end(), failure),
                  full.failures.end()) << failure;
      }
      fewer_failures += spy.last.failures.size() < full.failures.size();
    }
  }
  EXPECT_GT(fewer_failures, 0);  // some run was abandoned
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

// scale = log_excess: x = ln(g - origin) with the origin the admissible lower bound (alpha1 - 1
// spans decades near 1); dx/d ln g = g / (g - origin) turns dr/dx into dr/d ln g.
TEST(RobustObjective, AnExcessScaleSearchesTheLogOfTheDistanceFromTheOrigin) {
  Fixture f(Aggregation::kWorst, 1);
  f.space[2].log_scale = true;
  f.space[2].log_origin = 1.0;
  const RobustObjective objective = f.Make();
  const Eigen::VectorXd x = objective.Encode(f.gains);
  EXPECT_EQ(x[2], std::log(f.gains[2] - 1.0));
  EXPECT_EQ(x[0], std::log(0.1));  // c1: origin 0, as before
  // exp(ln(d)) = d (1 + O(eps)), then + 1: the round trip is within a few ulp of alpha1.
  EXPECT_NEAR(objective.Decode(x)[2], f.gains[2], 4 * std::numeric_limits<double>::epsilon());
  EXPECT_EQ(objective.lower_bounds()[2], std::log(f.space[2].lower - 1.0));
  EXPECT_EQ(objective.upper_bounds()[2], std::log(f.space[2].upper - 1.0));
  EXPECT_DOUBLE_EQ(f.space[2].CoordinatePerLogGain(1.001), 1.001 / (1.001 - 1.0));
  EXPECT_EQ(f.space[0].CoordinatePerLogGain(0.1), 1.0);
  const SearchDimension linear{"g", 1, 2, false};
  EXPECT_EQ(linear.CoordinatePerLogGain(1.5), 1.5);
}

}  // namespace
}  // namespace smctune
