// core/enum_names.h: one table gives an enum's names both ways, with the config's message.

#include "smctune/core/enum_names.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace smctune {

enum class Fruit { kApple, kPear, kPlum };
template <>
struct EnumTable<Fruit> {
  static constexpr EnumName<Fruit> kNames[] = {
      {Fruit::kPear, "pear"}, {Fruit::kApple, "apple"}, {Fruit::kPlum, "plum"}};
};

namespace {

TEST(EnumNames, OneTableGivesNamesParsingAndTheListInItsOrder) {
  EXPECT_EQ(ToString(Fruit::kApple), "apple");  // found by argument-dependent lookup
  static_assert(ToString(Fruit::kPlum) == "plum", "names are compile-time constants");
  EXPECT_EQ(NamesOf<Fruit>(), (std::vector<std::string>{"pear", "apple", "plum"}));
  for (const auto& name : NamesOf<Fruit>()) {
    EXPECT_EQ(ToString(ParseName<Fruit>(name, "fruit")), name);
  }
  EXPECT_THAT([] { ParseName<Fruit>("fig", "tree.fruit"); },
              ::testing::ThrowsMessage<ConfigError>(::testing::StrEq(
                  "tree.fruit = fig violates: valid choices are: pear, apple, plum")));
  EXPECT_EQ(NameOf(EnumTable<Fruit>::kNames, static_cast<Fruit>(7)), "?");
}

}  // namespace
}  // namespace smctune
