// The accuracy-effort front (tuning/pareto.h) on the robot, from its committed tuned gains:
// efforts are the ratio the definition gives, looser limits never score worse than the tuned
// set, and the tuning set's own limits are untouched afterwards.

#include "smctune/tuning/pareto.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "smctune/config/tune_config.h"
#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/tune.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

// The robot tune config with a tiny search (the start is the committed tuned set) and a
// two-point sweep of RMS u.
TuneConfig SmallFront(const std::string& factors = "1.2 0.95",
                      const std::string& on_unreached = "stop", int iterations = 2) {
  return LoadTuneConfig(test::ConfigPath("robot_2dof.tune.ini"),
                        {"tune.controllers=intsmc", "global.max_evaluations=1",
                         "local.enabled=false", "adversarial.mode=off",
                         "tune.accuracy_check=false", "pareto.enabled=true",
                         "pareto.factors=" + factors,
                         "pareto.max_iterations=" + std::to_string(iterations),
                         "pareto.on_unreached=" + on_unreached,
                         // The committed tuned INTSMC (results/robot_2dof/gains.json).
                         "start.intsmc=c1=0.015869856010178138 c2=0.06474417335617184 "
                         "alpha1=1.0001 lambda=9.277998162286167 K=49.50137396651965"});
}

TEST(ParetoFront, EffortsLooserLimitsAndRestoredMembers) {
  const TuneConfig config = SmallFront();
  const TuningResult result = Tune(config.problem, config.options);
  const ParetoFront& front = result.pareto;
  EXPECT_EQ(front.measure, EffortMeasure::kRms);
  EXPECT_EQ(front.reference, "published_intsmc");
  const GainSetResult* published = nullptr;
  const GainSetResult* tuned = nullptr;
  for (const auto& g : result.gain_sets) {
    if (g.name == "published_intsmc") published = &g;
    if (g.name == "tuned_intsmc") tuned = &g;
  }
  ASSERT_NE(published, nullptr);
  ASSERT_NE(tuned, nullptr);
  // Effort by its definition: max over members and inputs of RMS u / the published RMS u.
  double tuned_effort = 0;
  for (std::size_t s = 0; s < tuned->evaluation.effort.size(); ++s) {
    for (std::size_t j = 0; j < tuned->evaluation.effort[s].size(); ++j) {
      tuned_effort = std::max(tuned_effort, tuned->evaluation.effort[s][j].rms /
                                                published->evaluation.effort[s][j].rms);
    }
  }
  ASSERT_EQ(front.points.size(), 4u);  // published, tuned, 1.2, 0.95
  EXPECT_EQ(front.points[0].gain_set, "published_intsmc");
  EXPECT_EQ(front.points[0].effort, 1.0);  // its own reference
  EXPECT_EQ(front.points[1].gain_set, "tuned_intsmc");
  EXPECT_EQ(front.points[1].effort, tuned_effort);
  const double tuned_score = front.points[1].worst_score;
  for (const auto& p : front.points) {
    if (!p.gain_set.empty()) continue;
    EXPECT_TRUE(p.ok);
    if (p.factor > tuned_effort) {
      // The tuned gains meet a looser limit with no penalty, and refinement only accepts a
      // lower cost: no worse, up to the difference between the refinement's tolerances and the
      // evaluation's (rel_tol 1e-6: a few 1e-6 in the score).
      EXPECT_LE(p.worst_score, tuned_score * (1 + 1e-5)) << "factor " << p.factor;
      EXPECT_TRUE(p.within_limit);
    }
  }
  // The tuning set's own limits are back: gains.json's members are the tuning's.
  const ScenarioSet set = BuildNormalisedScenarioSet(config.problem, 1);
  ASSERT_EQ(result.members.size(), set.members.size());
  for (std::size_t s = 0; s < set.members.size(); ++s) {
    EXPECT_EQ(result.members[s].constrained, set.members[s].constrained);
    EXPECT_EQ(result.members[s].limits.rms, set.members[s].limits.rms);
    EXPECT_EQ(result.members[s].limits.max_abs, set.members[s].limits.max_abs);
  }
}

// A branch ends at its first point not within its limit (pareto.on_unreached = stop): half the
// published RMS torque is out of reach from the tuned set (the committed sweep's lowest is 0.86),
// so 0.45 would start there under a tighter limit still; it is listed as skipped, not run.
// `continue` runs it.
TEST(ParetoFront, ABranchEndsAtItsFirstPointNotWithinItsLimit) {
  for (const std::string mode : {"stop", "continue"}) {
    const TuneConfig config = SmallFront("0.5 0.45", mode, 1);
    const ParetoFront front = Tune(config.problem, config.options).pareto;
    std::vector<double> factors;
    for (const auto& p : front.points) {
      if (p.gain_set.empty()) factors.push_back(p.factor);
    }
    ASSERT_GE(factors.size(), 1u) << mode;
    EXPECT_EQ(factors[0], 0.5);
    ASSERT_GE(front.points.size(), 3u);  // published, tuned, 0.5
    EXPECT_FALSE(front.points[2].within_limit) << mode;
    EXPECT_GT(front.points[2].effort, 0.5 * 1.01) << mode;
    if (mode == "stop") {
      EXPECT_EQ(factors.size(), 1u);
      ASSERT_EQ(front.skipped.size(), 1u);
      EXPECT_EQ(front.skipped[0].controller, "intsmc");
      EXPECT_EQ(front.skipped[0].factor, 0.45);
      EXPECT_EQ(front.skipped[0].unreached_factor, 0.5);
      EXPECT_EQ(front.skipped[0].unreached_effort, front.points[2].effort);
    } else {
      EXPECT_EQ(factors.size(), 2u);
      EXPECT_TRUE(front.skipped.empty());
    }
  }
}

}  // namespace
}  // namespace smctune
