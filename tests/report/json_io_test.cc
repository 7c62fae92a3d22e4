// gains.json: ParseTuningResult is the inverse of TuningResultJson.

#include "smctune/report/json_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "smctune/core/config_error.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

// Writing what was read reproduces the document byte for byte (the fixture and both committed
// results): every field the report uses survives the round trip.
TEST(ParseTuningResult, RoundTripsCommittedDocuments) {
  for (const char* file : {"/tests/data/report_fixture/gains.json",
                           "/results/robot_2dof/gains.json", "/results/hydraulic_axis/gains.json"}) {
    SCOPED_TRACE(file);
    const std::string text = test::ReadFile(std::string(SMCTUNE_SOURCE_DIR) + file);
    ASSERT_FALSE(text.empty());
    const std::string again = TuningResultJson(ParseTuningResult(text, file));
    const auto diff = std::mismatch(again.begin(), again.end(), text.begin(), text.end());
    EXPECT_TRUE(again == text) << "first difference at byte " << (diff.first - again.begin())
                               << ": ..." << std::string(diff.first, std::min(diff.first + 80, again.end()));
  }
}

TEST(ParseTuningResult, RejectsOtherDocumentsNamingTheSource) {
  for (const char* text : {"", "[]", "{\"plant\": 1}", "{\"plant\": \"robot_2dof\"}"}) {
    try {
      ParseTuningResult(text, "x/gains.json");
      FAIL() << text;
    } catch (const ConfigError& e) {
      EXPECT_THAT(e.what(), ::testing::HasSubstr("x/gains.json: not a gains.json written by smctune tune"));
    }
  }
}

}  // namespace
}  // namespace smctune
