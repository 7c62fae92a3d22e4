// The accuracy guard's bookkeeping: relative differences, failures at one setting only, the bound,
// merging groups, and the reference settings (Adams beside BDF, docs/accuracy.md). The guard on
// real runs
// is tested where it is used: tune_test (the tuning set, the BDF case of docs/accuracy.md),
// adversary_test (worst cases) and report_test (nominal tables, held-out set).

#include "smctune/tuning/accuracy_guard.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace smctune {
namespace {

using ::testing::HasSubstr;

TEST(AccuracyGuard, KeepsTheLargestRelativeDifferenceAndItsPlace) {
  AccuracyCheck check;
  check.bound = 1e-3;
  EXPECT_TRUE(CompareNumber(1.0, 1.0, "a", "ref", &check));  // the first is the largest so far
  EXPECT_TRUE(CompareNumber(1.0005, 1.0, "b", "ref", &check));
  EXPECT_FALSE(CompareNumber(2.0, 2.0002, "c", "ref", &check));  // 1e-4 < 5e-4
  EXPECT_FALSE(CompareNumber(0.0, 0.0, "d", "ref", &check));  // both 0: no difference
  EXPECT_EQ(check.compared, 4);
  EXPECT_NEAR(check.max_relative_difference, 5e-4, 1e-15);
  EXPECT_EQ(check.where, "b");
  FinishAccuracyCheck(&check);
  EXPECT_TRUE(check.run);
  EXPECT_FALSE(check.flagged);
  EXPECT_TRUE(check.note.empty());
}

TEST(AccuracyGuard, FlagsADifferenceAboveTheBoundANonFiniteOneAndAOneSidedFailure) {
  AccuracyCheck above;
  above.bound = 1e-3;
  CompareNumber(1.002, 1.0, "RMSE of x on nominal", "adams, rel_tol 1e-08", &above);
  FinishAccuracyCheck(&above);
  EXPECT_TRUE(above.flagged);
  EXPECT_THAT(above.note, HasSubstr("RMSE of x on nominal differs by 0.002"));
  EXPECT_THAT(above.note, HasSubstr("adams, rel_tol 1e-08"));

  AccuracyCheck nan;
  nan.bound = 1e-3;
  CompareNumber(NAN, 1.0, "max |u| on nominal", "ref", &nan);
  FinishAccuracyCheck(&nan);
  EXPECT_TRUE(nan.flagged);

  AccuracyCheck failure;
  failure.bound = 1e-3;
  CompareOutcome(true, true, "the run on nominal", "ref", &failure);
  EXPECT_FALSE(failure.flagged);
  CompareOutcome(false, true, "the run on nominal", "ref", &failure, "too_much_work at t = 3 s");
  CompareOutcome(true, false, "the run on heavy", "ref", &failure, "error test failures at t = 4 s");
  FinishAccuracyCheck(&failure);
  EXPECT_TRUE(failure.flagged);
  EXPECT_THAT(failure.note, HasSubstr("the run on nominal succeeds with ref (fails at the tuning's: "
                                      "too_much_work at t = 3 s)"));
  EXPECT_THAT(failure.note, HasSubstr("the run on heavy fails with ref (error test failures at t = 4 s)"));
}

TEST(AccuracyGuard, MergingKeepsTheLargestTheCountsAndEveryNote) {
  AccuracyCheck a, b, total;
  a.bound = b.bound = 1e-3;
  CompareNumber(1.0001, 1.0, "a", "ref", &a);
  CompareNumber(1.01, 1.0, "b", "ref", &b);
  CompareNumber(1.0, 1.0, "b2", "ref", &b);
  FinishAccuracyCheck(&a);
  FinishAccuracyCheck(&b);
  MergeAccuracyCheck(AccuracyCheck{}, &total);  // a check that did not run adds nothing
  EXPECT_FALSE(total.run);
  MergeAccuracyCheck(a, &total);
  MergeAccuracyCheck(b, &total);
  EXPECT_TRUE(total.run);
  EXPECT_EQ(total.compared, 3);
  EXPECT_EQ(total.where, "b");
  EXPECT_NEAR(total.max_relative_difference, 0.01, 1e-12);
  EXPECT_TRUE(total.flagged);
  EXPECT_THAT(total.note, HasSubstr("b differs by"));
}

TEST(AccuracyGuard, ReferencesAreTighterAndAddAdamsBesideBdf) {
  SimulationOptions o;
  o.rel_tol = 1e-6;
  o.abs_tol = 1e-8;
  o.method = IntegrationMethod::kAdams;
  const auto adams = AccuracyReferences(o, 0.01);
  ASSERT_EQ(adams.size(), 1u);
  EXPECT_DOUBLE_EQ(adams[0].second.rel_tol, 1e-8);
  EXPECT_DOUBLE_EQ(adams[0].second.abs_tol, 1e-10);
  EXPECT_EQ(adams[0].first, "adams, rel_tol 1e-08, abs_tol 1e-10");
  o.method = IntegrationMethod::kBdf;
  const auto bdf = AccuracyReferences(o, 0.01);
  ASSERT_EQ(bdf.size(), 2u);
  EXPECT_EQ(bdf[0].second.method, IntegrationMethod::kBdf);
  EXPECT_EQ(bdf[1].second.method, IntegrationMethod::kAdams);
  EXPECT_DOUBLE_EQ(bdf[1].second.rel_tol, 1e-8);
}

}  // namespace
}  // namespace smctune
