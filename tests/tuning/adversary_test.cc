// The adversarial worst-case check and the robust loop on a plant with a planted bad point: a
// disturbance bump, narrow in a truth parameter p, that the tuning set's corners (p = 0, 1) never
// see. The check must find it, and `refine` must add it to the tuning set and re-tune so that
// the tuned gains do better there and nothing in the box is left more than the tolerance worse
// than the enlarged tuning set's worst member.

#include "smctune/tuning/adversary.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "smctune/config/tune_config.h"
#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/tune.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

// x'' = u + d(t), d = 20 exp(-((p - 0.3) / 0.04)^2) sin(3 t): the bump is 20 at p = 0.3 and below
// 2e-11 at the corners p = 0 and p = 1.
constexpr const char* kPlant = R"(
[plant]
name = bump
summary = double integrator with a disturbance bump inside the uncertainty box (test plant)
order = 2
[states]
names = x v
units = m m/s
scales = 1 1
lower = -1 -2
upper = 1 2
[inputs]
names = u
units = m/s^2
lower = -100
upper = 100
[outputs]
names = x
units = m
[parameters]
gain = 1 1 positive
[truth]
p = 1 1 nonnegative nominal 1 uncertainty 0 1 held_out 0 1
[definitions]
names = dist
dist = 20*exp(-((p - 0.3)/0.04)^2)*sin(3*t)
[dynamics]
x = v
v = gain*u + dist
[chain]
x.0 = x
x.1 = v
[control]
f.x = 0
b.x.u = gain
[scenario.tracking]
horizon_s = 4 s positive
amplitude = 0.5 m
[reference]
x.0 = amplitude*sin(t)
x.1 = amplitude*cos(t)
x.2 = -amplitude*sin(t)
[initial]
x = 0
v = 0
[preset.intsmc]
c1 = 1
c2 = 1
alpha1 = 1.01
lambda = 2
K = 2
[simulation]
method = adams
control_period_s = 0
)";

constexpr const char* kConfig = R"(
[plant]
file = bump.plant.ini
[tune]
controllers = intsmc
sampling = corners
threads = 2
[constraints]
max_abs_u = none
rms_u = none
total_variation_per_s = none
saturated_fraction = none
[global]
max_evaluations = 40
[local]
max_iterations = 2
[held_out]
members = 2
[adversarial]
max_evaluations = 40
refine_evaluations = 30
)";

class PlantedBadPoint : public ::testing::Test {
 protected:
  static TuneConfig Load(const std::vector<std::string>& overrides) {
    // One folder per process: ctest runs the cases of this file in parallel.
    const std::string dir = test::FreshOutputDir("adversary_bump_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    std::ofstream(dir + "/bump.plant.ini") << kPlant;
    std::ofstream(dir + "/bump.tune.ini") << kConfig;
    return LoadTuneConfig(dir + "/bump.tune.ini", overrides);
  }
};

const AdversaryFinding& Finding(const AdversarialRound& round, const std::string& gain_set) {
  for (const auto& f : round.findings) {
    if (f.gain_set == gain_set) return f;
  }
  throw std::runtime_error("no finding for " + gain_set);
}

TEST_F(PlantedBadPoint, TheBoxIsTheHullOfTheTuningAndHeldOutRanges) {
  const TuneConfig config = Load({});
  const auto box = AdversarialBox(config.problem, "tracking");
  ASSERT_EQ(box.size(), 1u);
  EXPECT_EQ(box[0].name, "p");
  EXPECT_FALSE(box[0].setting);
  EXPECT_EQ(box[0].lower, 0.0);
  EXPECT_EQ(box[0].upper, 1.0);
}

TEST_F(PlantedBadPoint, CheckFindsTheBumpThatTheCornersMiss) {
  const TuneConfig config = Load({"adversarial.mode=check"});
  const TuningResult result = Tune(config.problem, config.options);
  ASSERT_FALSE(result.interrupted);
  ASSERT_EQ(result.adversarial.size(), 1u);
  EXPECT_EQ(result.members.size(), 2u);  // p = 1 (nominal) and p = 0: nothing added
  for (const char* name : {"published_intsmc", "tuned_intsmc"}) {
    SCOPED_TRACE(name);
    const AdversaryFinding& f = Finding(result.adversarial[0], name);
    EXPECT_TRUE(f.flagged);
    EXPECT_NEAR(f.truth.at("p"), 0.3, 0.1);  // inside the bump
    EXPECT_GT(f.score, 1.5 * f.tuning_worst);
    EXPECT_LE(f.evaluations, config.options.adversarial.search.max_evaluations + 3);
    // The accuracy guard re-simulated the worst case's RMSE at 100x tighter tolerances.
    EXPECT_TRUE(f.accuracy.run);
    EXPECT_EQ(f.accuracy.compared, 1);  // one channel, one reference (Adams)
    EXPECT_FALSE(f.accuracy.flagged) << f.accuracy.note;
    EXPECT_LT(f.accuracy.max_relative_difference, config.options.accuracy_bound);
    EXPECT_THAT(f.accuracy.where, ::testing::HasSubstr("RMSE of x at the worst case of"));
  }
}

TEST_F(PlantedBadPoint, RefineAddsTheWorstCaseAndRetunesUntilNothingWorseIsLeft) {
  const TuneConfig check_config = Load({"adversarial.mode=check"});
  const TuningResult before = Tune(check_config.problem, check_config.options);
  const TuneConfig config = Load({"adversarial.mode=refine"});
  const TuningResult result = Tune(config.problem, config.options);
  ASSERT_FALSE(result.interrupted);
  ASSERT_GE(result.adversarial.size(), 2u);  // a check, a re-tuning, a final check at least
  const AdversarialRound& first = result.adversarial.front();
  ASSERT_FALSE(first.added_members.empty());
  ASSERT_EQ(first.retuned.size(), 1u);
  EXPECT_LE(first.retuned[0].cost_after, first.retuned[0].cost_before);
  // The added members are in the result, marked as adversarial.
  int adversarial = 0;
  for (const auto& m : result.members) adversarial += m.origin.rfind("adversarial", 0) == 0;
  EXPECT_GE(adversarial, 1);
  // The tuned gains after refine are better at the planted point than those of the check run...
  const AdversaryFinding& planted = Finding(before.adversarial.back(), "tuned_intsmc");
  const AdversaryFinding& last = Finding(result.adversarial.back(), "tuned_intsmc");
  EXPECT_LT(last.score, planted.score);
  // ... and the final check finds nothing more than the tolerance worse than the set's worst.
  EXPECT_FALSE(last.flagged) << last.score << " vs " << last.tuning_worst;
  EXPECT_LE(last.score, last.tuning_worst * (1 + config.options.adversarial.tolerance));
  EXPECT_TRUE(result.adversarial.back().added_members.empty());
}

TEST_F(PlantedBadPoint, FindingsDoNotDependOnTheThreadCount) {
  const TuneConfig one = Load({"adversarial.mode=check", "tune.threads=1"});
  const TuneConfig two = Load({"adversarial.mode=check", "tune.threads=2"});
  const TuningResult a = Tune(one.problem, one.options), b = Tune(two.problem, two.options);
  ASSERT_EQ(a.adversarial.size(), b.adversarial.size());
  for (std::size_t k = 0; k < a.adversarial[0].findings.size(); ++k) {
    EXPECT_EQ(a.adversarial[0].findings[k].truth, b.adversarial[0].findings[k].truth);
    EXPECT_EQ(a.adversarial[0].findings[k].score, b.adversarial[0].findings[k].score);
  }
}

}  // namespace
}  // namespace smctune
