// gains.json: ParseTuningResult is the inverse of TuningResultJson.

#include "smctune/report/json_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "smctune/core/config_error.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

// Writing what was read reproduces the document byte for byte (the fixture and every committed
// result, so that none is left in a format this version no longer reads): every field the
// report uses survives the round trip.
TEST(ParseTuningResult, RoundTripsCommittedDocuments) {
  std::vector<std::string> files = {"/tests/data/report_fixture/gains.json"};
  const std::filesystem::path results = std::string(SMCTUNE_SOURCE_DIR) + "/results";
  for (const auto& entry : std::filesystem::directory_iterator(results)) {
    if (std::filesystem::exists(entry.path() / "gains.json")) {
      files.push_back("/results/" + entry.path().filename().string() + "/gains.json");
    }
  }
  std::sort(files.begin() + 1, files.end());
  EXPECT_GE(files.size(), 1u + 6u);  // the two seed plants and four example plant files
  for (const std::string& file : files) {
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
