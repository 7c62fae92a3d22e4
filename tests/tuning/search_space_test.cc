// The search boxes of a tuning problem, and the warning where a start lies outside its box.

#include "smctune/tuning/search_space.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "smctune/config/tune_config.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

using ::testing::HasSubstr;
using ::testing::IsEmpty;

// The robot's published presets (INTSMC K = 50, NTSMC beta = 10, K = 50) lie inside the shipped
// bounds: no warning. Narrowed bounds move the search's start, and each gain moved is named with
// its preset, where the search starts instead and the key that sets the bounds.
TEST(ClampedStartWarnings, NameEveryPresetGainOutsideItsSearchBounds) {
  const std::string config = test::ConfigPath("robot_2dof.tune.ini");
  EXPECT_THAT(ClampedStartWarnings(LoadTuneConfig(config, {}).problem), IsEmpty());
  const auto lines = ClampedStartWarnings(
      LoadTuneConfig(config, {"bounds.intsmc.K=0.1 20", "bounds.ntsmc.beta=20 100"}).problem);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], "the intsmc search starts at K = 20, not at its preset 50 (outside the "
                      "search bounds [0.1, 20]; bounds.intsmc.K sets them)");
  EXPECT_THAT(lines[1], HasSubstr("the ntsmc search starts at beta = 20, not at its preset 10"));
  // A start given in the config must lie inside the box (refused otherwise): no warning.
  EXPECT_THAT(ClampedStartWarnings(
                  LoadTuneConfig(config, {"bounds.intsmc.K=0.1 20",
                                          "start.intsmc=c1=0.1 c2=0.1 alpha1=1.001 lambda=10 K=5"})
                      .problem),
              IsEmpty());
}

}  // namespace
}  // namespace smctune
