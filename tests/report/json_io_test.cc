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

#include <nlohmann/json.hpp>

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
    const std::string path = std::string(SMCTUNE_SOURCE_DIR) + file;
    std::string text = test::ReadFile(path);
    ASSERT_FALSE(text.empty());
    // A document from before format_version: its relative plant.file is relative to the
    // working folder it was made in (the repository's root, for every committed one), and it
    // reads as the same document in format 2, with the path relative to its own folder.
    const std::filesystem::path folder = std::filesystem::path(path).parent_path();
    nlohmann::ordered_json doc = nlohmann::ordered_json::parse(text);
    const bool older = !doc.contains("format_version");
    const auto cwd = std::filesystem::current_path();
    if (older) std::filesystem::current_path(SMCTUNE_SOURCE_DIR);
    TuningResult read = ParseTuningResult(text, path);
    std::filesystem::current_path(cwd);
    for (const auto& e : read.effective_config) {  // every stored path made absolute
      if (e.key == "plant.file" && !e.value.empty()) {
        EXPECT_TRUE(std::filesystem::path(e.value).is_absolute()) << e.value;
        EXPECT_TRUE(std::filesystem::exists(e.value)) << e.value;
      }
    }
    read.effective_config = StoredInFolder(read.effective_config, folder.string());
    if (older) {
      nlohmann::ordered_json converted = {{"format_version", kFormatVersion}};
      for (auto& [key, value] : doc.items()) converted[key] = value;
      for (auto& entry : converted["effective_config"].items()) {
        if (entry.key() == "plant.file" && !entry.value().get<std::string>().empty()) {
          entry.value() = std::filesystem::path(std::string(SMCTUNE_SOURCE_DIR) + "/" +
                                                entry.value().get<std::string>())
                              .lexically_normal()
                              .lexically_relative(folder.lexically_normal())
                              .generic_string();
        }
      }
      text = converted.dump(2) + "\n";
    }
    const std::string again = TuningResultJson(read);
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

// The run statistics of a tuned set (timing.<set>_runs) come back as they were written.
TEST(ParseTuningResult, RunStatisticsRoundTrip) {
  const std::string path = std::string(SMCTUNE_SOURCE_DIR) + "/results/robot_2dof/gains.json";
  TuningResult read = ParseTuningResult(test::ReadFile(path), path);
  ASSERT_FALSE(read.gain_sets.empty());
  RunStatistics s;
  s.settings = "bdf at rel_tol 1e-06";
  s.ok = 10;
  s.ok_s = 0.25;
  s.failed = 2;
  s.failed_s = 0.5;
  s.failed_max_s = 0.375;
  s.abandoned = 1;
  s.abandoned_s = 0.125;
  read.gain_sets.back().runs = {s, s};
  const std::string written = TuningResultJson(read);
  const TuningResult again = ParseTuningResult(written, path);
  EXPECT_EQ(TuningResultJson(again), written);
  ASSERT_EQ(again.gain_sets.back().runs.size(), 2u);
  EXPECT_EQ(again.gain_sets.back().runs[1].failed_max_s, 0.375);
  EXPECT_EQ(again.gain_sets.back().runs[1].settings, "bdf at rel_tol 1e-06");
}

// A document of a format this build does not read (newer, or not a version at all) is refused
// with its source and the versions that are read; the seed study and the journal header alike.
TEST(ParseTuningResult, RefusesAFormatVersionItDoesNotRead) {
  const std::string dir = std::string(SMCTUNE_SOURCE_DIR) + "/results/robot_2dof/";
  const auto gains = nlohmann::ordered_json::parse(test::ReadFile(dir + "gains.json"));
  const auto study = nlohmann::ordered_json::parse(test::ReadFile(dir + "seed_study.json"));
  for (const nlohmann::ordered_json& version : {nlohmann::ordered_json(kFormatVersion + 1),
                                               nlohmann::ordered_json(0), nlohmann::ordered_json("2"),
                                               nlohmann::ordered_json(2.5)}) {
    SCOPED_TRACE(version.dump());
    const std::string rule = "format_version = " + version.dump() +
                             " violates: this smctune reads format versions 1 to " +
                             std::to_string(kFormatVersion);
    auto g = gains;
    g["format_version"] = version;
    EXPECT_THAT([&] { ParseTuningResult(g.dump(), "x/gains.json"); },
                ::testing::ThrowsMessage<ConfigError>(::testing::HasSubstr("x/gains.json: " + rule)));
    auto s = study;
    s["format_version"] = version;
    EXPECT_THAT([&] { ParseSeedStudy(s.dump(), "x/seed_study.json"); },
                ::testing::ThrowsMessage<ConfigError>(
                    ::testing::HasSubstr("x/seed_study.json: " + rule)));
  }
}

}  // namespace
}  // namespace smctune
