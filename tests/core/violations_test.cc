#include "smctune/core/violations.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "smctune/core/config_error.h"
#include "smctune/core/param_spec.h"

namespace smctune {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

TEST(FormatNumber, ShortestRoundTrip) {
  EXPECT_EQ(FormatNumber(10), "10");
  EXPECT_EQ(FormatNumber(0.1), "0.1");
  EXPECT_EQ(FormatNumber(1e-9), "1e-09");
  EXPECT_EQ(FormatNumber(1.0 / 3.0), "0.3333333333333333");
  EXPECT_EQ(std::strtod(FormatNumber(1.0 / 2.1).c_str(), nullptr), 1.0 / 2.1);
  EXPECT_EQ(FormatNumber(std::nan("")), "nan");
}

TEST(Violations, MessagesNameKeyValueAndRule) {
  Violations v;
  v.RequirePositive("simulation.rel_tol", -1e-6);
  v.RequireInRange("controller.alpha1", 1.5, 1.0, 4.0 / 3.0, true, true);
  v.RequireNonNegative("a.b", 0.0);
  v.RequireFinite("a.c", INFINITY);
  EXPECT_THAT(v.messages(),
              ElementsAre("simulation.rel_tol = -1e-06 violates: simulation.rel_tol > 0 (finite)",
                          "controller.alpha1 = 1.5 violates: 1 < controller.alpha1 < "
                          "1.3333333333333333",
                          "a.c = inf violates: a.c must be finite"));
}

// A value of more than 80 characters is cut to its first 60 and its length: a pasted blob
// (a 100 kB number) names itself without flooding the terminal.
TEST(Violations, LongValuesAreCutToTheirBeginningAndLength) {
  EXPECT_EQ(ShownValue(std::string(80, '7')), std::string(80, '7'));
  EXPECT_EQ(ShownValue(std::string(100000, '7')), std::string(60, '7') + "... (100000 characters)");
  Violations v;
  v.Add("global.algorithm", std::string(200, 'x'), "an NLopt algorithm");
  EXPECT_EQ(v.messages().front(), "global.algorithm = " + std::string(60, 'x') +
                                      "... (200 characters) violates: an NLopt algorithm");
}

TEST(Violations, ThrowIfAnyJoinsAllMessages) {
  Violations v;
  EXPECT_NO_THROW(v.ThrowIfAny());
  v.AddMessage("first");
  v.AddMessage("second");
  EXPECT_THAT([&] { v.ThrowIfAny(); }, ::testing::ThrowsMessage<ConfigError>("first\nsecond"));
}

TEST(ParamSpec, ValidateCollectsRangeChoiceUnknownAndMissing) {
  std::vector<ParamSpec> specs = {{"mass", 1, "kg", "", "", 0, HUGE_VAL, true}};
  ParamSpec variant{"variant", 0, "1"};
  variant.choices = {"a", "b"};
  specs.push_back(variant);
  ParamValues values = {{"mass", -2}, {"variant", 3}, {"extra", 1}};
  const auto v = ValidateValues(specs, values, "plant");
  EXPECT_THAT(v.messages(),
              ElementsAre("plant.mass = -2 violates: 0 < plant.mass",
                          "plant.variant = 3 violates: valid choices are: a, b",
                          "plant.extra = 1 violates: unknown parameter"));
  values.erase("mass");
  EXPECT_THAT(ValidateValues(specs, values, "plant").messages()[0], HasSubstr("plant.mass is missing"));
}

TEST(ParamSpec, NominalValuesPreferTheNominalField) {
  ParamSpec delta{"delta", 60, "kg"};
  delta.nominal_value = 0;
  const ParamSpec other{"other", 5, "1"};
  EXPECT_EQ(DefaultValues({delta, other}).at("delta"), 60);
  EXPECT_EQ(NominalValues({delta, other}).at("delta"), 0);
  EXPECT_EQ(NominalValues({delta, other}).at("other"), 5);
}

}  // namespace
}  // namespace smctune
