// DIR/journal.jsonl: records come back bit for bit; a partial last line (a kill in a write) is
// dropped and the journal continues after it; anything else malformed is refused by line.

#include "smctune/report/journal_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "smctune/core/config_error.h"
#include "smctune/report/json_io.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

using ::testing::HasSubstr;

// A header as journals before their inputs were recorded had it: no checksums.
JournalHeader Header() {
  return {"smctune test", "a.tune.ini", {{"tune.seed", "1", true}, {"tune.controllers", "intsmc", false}},
          {}};
}
// A header with its inputs (a compiled plant): every line checksummed.
JournalHeader CheckedHeader() {
  JournalHeader header = Header();
  header.inputs = CurrentJournalInputs("", "");
  return header;
}

// Values whose decimal forms are easy to get wrong: a result read back must have these bits.
Eigen::VectorXd TrickyPoint() {
  Eigen::VectorXd x(6);
  x << -0.0, 0.1 + 0.2, std::numeric_limits<double>::denorm_min(), 1e-300, -2.3025850929940455,
      std::nextafter(1.0, 2.0);
  return x;
}

GainEvaluation Evaluation(double cost) {
  GainEvaluation e;
  e.ok = true;
  e.cost = cost;
  e.scenario_score = {0.97, std::nan("")};  // a failed member's score is not a number
  return e;
}

std::string Journal(const std::string& name) {
  return test::FreshOutputDir("journal/" + name) + "/journal.jsonl";
}

TEST(JournalFile, RecordsComeBackBitForBitAndOnlyForTheSameContextAndPoint) {
  const std::string path = Journal("round_trip");
  const Eigen::VectorXd x = TrickyPoint();
  LocalStartRecord local;
  local.result.x = x.reverse();
  local.result.start_cost = 0.5;
  local.result.final_cost = 0.1 + 0.2;
  local.result.accepted = true;
  local.result.iterations = 3;
  local.result.evaluations = 17;
  local.result.message = "Function tolerance reached. \"quoted\"";
  local.result.fallback = "LN_BOBYQA";
  local.result.trace = {{1, 0.5}, {12, 0.30000000000000004}};
  local.objective_evaluations = 18;
  local.best_cost = 0.25;
  {
    auto journal = JournalFile::Create(path, Header());
    journal->RecordStage("intsmc", "global stage begins");
    journal->RecordCost("ctx", x, Evaluation(1.0 / 3.0));
    journal->RecordLocalStart("ctx, local start 0", x, local);
  }
  auto journal = JournalFile::Open(path);
  EXPECT_EQ(journal->header().config_source, "a.tune.ini");
  ASSERT_EQ(journal->header().effective_config.size(), 2u);
  EXPECT_EQ(journal->header().effective_config[1].value, "intsmc");
  EXPECT_FALSE(journal->header().effective_config[1].numeric);
  MemoCost cost;
  ASSERT_TRUE(journal->FindCost("ctx", x, &cost));
  EXPECT_EQ(cost.cost, 1.0 / 3.0);
  EXPECT_TRUE(cost.ok);
  Eigen::VectorXd next = x;
  next[1] = std::nextafter(next[1], 1.0);  // one ulp away: another point
  EXPECT_FALSE(journal->FindCost("ctx", next, &cost));
  Eigen::VectorXd positive_zero = x;
  positive_zero[0] = 0.0;  // == -0.0, but not the same bits
  EXPECT_FALSE(journal->FindCost("ctx", positive_zero, &cost));
  EXPECT_FALSE(journal->FindCost("other", x, &cost));
  LocalStartRecord back;
  ASSERT_TRUE(journal->FindLocalStart("ctx, local start 0", x, &back));
  EXPECT_EQ(std::memcmp(back.result.x.data(), local.result.x.data(), sizeof(double) * 6), 0);
  EXPECT_EQ(back.result.final_cost, local.result.final_cost);
  EXPECT_EQ(back.result.message, local.result.message);
  EXPECT_EQ(back.result.fallback, local.result.fallback);
  EXPECT_EQ(back.result.trace, local.result.trace);
  EXPECT_EQ(back.result.iterations, 3);
  EXPECT_EQ(back.result.evaluations, 17);
  EXPECT_TRUE(back.result.accepted);
  EXPECT_EQ(back.objective_evaluations, 18);
  EXPECT_EQ(back.best_cost, 0.25);
  EXPECT_EQ(journal->found_costs(), 1);
  EXPECT_EQ(journal->found_local_starts(), 1);
}

// A point this run recorded and asks for again is found, but it is no resumed work: a fresh run
// (two local starts evaluate a point twice) must not print "resumed from".
TEST(JournalFile, OnlyRecordsReadFromTheFileCountAsResumed) {
  const std::string path = Journal("fresh");
  const Eigen::VectorXd x = TrickyPoint();
  LocalStartRecord local;
  local.result.x = x;
  {
    auto journal = JournalFile::Create(path, Header());
    journal->RecordCost("ctx", x, Evaluation(2.0));
    journal->RecordLocalStart("ctx, local start 0", x, local);
    MemoCost cost;
    LocalStartRecord back;
    ASSERT_TRUE(journal->FindCost("ctx", x, &cost));
    EXPECT_EQ(cost.cost, 2.0);
    ASSERT_TRUE(journal->FindLocalStart("ctx, local start 0", x, &back));
    EXPECT_EQ(journal->found_costs(), 0);
    EXPECT_EQ(journal->found_local_starts(), 0);
  }
  auto resumed = JournalFile::Open(path);
  MemoCost cost;
  LocalStartRecord back;
  ASSERT_TRUE(resumed->FindCost("ctx", x, &cost));
  ASSERT_TRUE(resumed->FindLocalStart("ctx, local start 0", x, &back));
  EXPECT_EQ(resumed->found_costs(), 1);
  EXPECT_EQ(resumed->found_local_starts(), 1);
}

TEST(JournalFile, APartialLastLineIsDroppedAndTheJournalContinuesAfterIt) {
  const std::string path = Journal("partial");
  const Eigen::VectorXd x = TrickyPoint();
  JournalFile::Create(path, Header())->RecordCost("ctx", x, Evaluation(2.0));
  std::ofstream(path, std::ios::app) << "{\"type\":\"cost\",\"context\":\"ct";  // killed here
  {
    auto journal = JournalFile::Open(path);
    EXPECT_EQ(journal->recorded_costs(), 1);
    journal->RecordCost("ctx", 2 * x, Evaluation(3.0));
  }
  const std::string text = test::ReadFile(path);
  EXPECT_EQ(text.find("\"ct\""), std::string::npos);
  EXPECT_EQ(text.back(), '\n');
  auto journal = JournalFile::Open(path);
  EXPECT_EQ(journal->recorded_costs(), 2);
  MemoCost cost;
  ASSERT_TRUE(journal->FindCost("ctx", 2 * x, &cost));
  EXPECT_EQ(cost.cost, 3.0);
}

TEST(JournalFile, RefusesMalformedLinesByNumberAndFilesThatAreNotJournals) {
  const std::string path = Journal("malformed");
  JournalFile::Create(path, Header())->RecordStage("intsmc", "global stage begins");
  std::ofstream(path, std::ios::app) << "not json\n{\"type\":\"stage\",\"controller\":\"a\","
                                        "\"event\":\"b\"}\n";
  try {
    JournalFile::Open(path);
    FAIL() << "a malformed line was accepted";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + ": line 3 is not a journal record"));
  }
  std::ofstream(path, std::ios::trunc) << "";
  EXPECT_THROW(JournalFile::Open(path), ConfigError);
  std::ofstream(path, std::ios::trunc) << "{\"type\":\"stage\",\"controller\":\"a\",\"event\":\"b\"}\n";
  try {
    JournalFile::Open(path);
    FAIL() << "a journal without its header was accepted";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("line 1 is not the journal's header"));
  }
  EXPECT_THROW(JournalFile::Open(path + ".missing"), ConfigError);
  // A header of a format this build does not read (a newer smctune's).
  JournalFile::Create(path, Header());
  std::string header = test::ReadFile(path);
  const std::string current = "\"format_version\":" + std::to_string(kFormatVersion);
  ASSERT_NE(header.find(current), std::string::npos) << header;
  header.replace(header.find(current), current.size(),
                 "\"format_version\":" + std::to_string(kFormatVersion + 1));
  std::ofstream(path, std::ios::trunc) << header;
  try {
    JournalFile::Open(path);
    FAIL() << "a newer format was accepted";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + ": line 1 is not a journal record (the journal: "
                                           "format_version = " + std::to_string(kFormatVersion + 1) +
                                           " violates: this smctune reads format versions 1 to " +
                                           std::to_string(kFormatVersion)));
  }
}

// Each line of a journal with recorded inputs carries the CRC-32 of the rest of it: a cost or a
// config value edited by hand, or a byte flipped, is refused by line; an older journal (no
// checksums) still opens.
TEST(JournalFile, ALineEditedAfterItWasWrittenFailsItsChecksum) {
  const std::string path = Journal("checksum");
  const Eigen::VectorXd x = TrickyPoint();
  {
    auto journal = JournalFile::Create(path, CheckedHeader());
    journal->RecordCost("ctx", x, Evaluation(0.25));
    journal->RecordStage("intsmc", "global stage begins");
  }
  const std::string text = test::ReadFile(path);
  EXPECT_EQ(JournalFile::Open(path)->recorded_costs(), 1);
  const auto refused = [&](const std::string& edited, const std::string& line) {
    std::ofstream(path, std::ios::trunc) << edited;
    try {
      JournalFile::Open(path);
      ADD_FAILURE() << "accepted: " << edited.substr(0, 300);
    } catch (const ConfigError& e) {
      EXPECT_THAT(e.what(), HasSubstr(path + ": line " + line + " fails its checksum"));
    }
  };
  std::string cost = text;  // the cost multiplied by 1.5 by hand
  cost.replace(cost.find("\"cost\":0.25"), 11, "\"cost\":0.375");
  refused(cost, "2");
  std::string config = text;  // a config value edited in the header
  const std::string seed = "[\"tune.seed\",\"1\"";
  config.replace(config.find(seed), seed.size(), "[\"tune.seed\",\"2\"");
  refused(config, "1");
  std::string stripped = text;  // a record without its checksum in a checksummed journal
  const std::size_t third = stripped.find("{\"type\":\"stage\"");
  const std::size_t crc = stripped.find(",\"crc32\"", third);
  stripped.replace(crc, 19, "");
  refused(stripped, "3");
  // A journal from before checksums: accepted as it is.
  std::ofstream(path, std::ios::trunc) << "";
  JournalFile::Create(path, Header())->RecordCost("ctx", x, Evaluation(0.25));
  std::string old = test::ReadFile(path), plain;
  for (std::size_t at = 0; at < old.size();) {
    const std::size_t end = old.find('\n', at);
    std::string line = old.substr(at, end - at);
    line = line.substr(0, line.rfind(",\"crc32\"")) + "}";
    plain += line + "\n";
    at = end + 1;
  }
  std::ofstream(path, std::ios::trunc) << plain;
  EXPECT_EQ(JournalFile::Open(path)->recorded_costs(), 1);
}

// A journal is finished once its run marked it (after writing gains.json); one cut short is
// not, nor a file that is no journal; one from before the mark existed counts as finished.
TEST(JournalFile, FinishedOnlyOnceMarked) {
  const std::string path = Journal("finished");
  auto journal = JournalFile::Create(path, CheckedHeader());
  journal->RecordStage("intsmc", "global stage begins");
  EXPECT_FALSE(JournalFile::IsFinished(path));
  journal->MarkFinished();
  EXPECT_TRUE(JournalFile::IsFinished(path));
  journal->RecordStage("intsmc", "global stage begins");  // a resumed run goes on
  EXPECT_FALSE(JournalFile::IsFinished(path));
  EXPECT_FALSE(JournalFile::IsFinished(path + ".missing"));
  const std::string old = Journal("finished_old");
  JournalFile::Create(old, Header())->RecordStage("intsmc", "global stage begins");
  EXPECT_TRUE(JournalFile::IsFinished(old));
  std::ofstream(old, std::ios::trunc) << "not json\n";
  EXPECT_FALSE(JournalFile::IsFinished(old));
}

// What a resume compares: the versions and the plant file's bytes, each change named.
TEST(JournalFile, ChangedInputsNameTheVersionOrThePlantFileThatChanged) {
  const std::string dir = test::FreshOutputDir("journal/inputs");
  std::filesystem::create_directories(dir);
  const std::string plant = dir + "/a.plant.ini";
  std::ofstream(plant) << "[plant]\nname = a\n";
  const JournalInputs then = CurrentJournalInputs(plant, "a.plant.ini");
  EXPECT_EQ(then.plant_file_crc32.size(), 8u);
  EXPECT_TRUE(ChangedInputs(then, CurrentJournalInputs(plant, "a.plant.ini")).empty());
  std::ofstream(plant, std::ios::app) << "# edited\n";
  const auto changed = ChangedInputs(then, CurrentJournalInputs(plant, "a.plant.ini"));
  ASSERT_EQ(changed.size(), 1u);
  EXPECT_THAT(changed[0], HasSubstr("the plant file a.plant.ini changed since the journal was "
                                    "written (CRC-32 " + then.plant_file_crc32 + ", now "));
  JournalInputs older = then;
  older.smctune = "0.0.1";
  older.plant_file = "b.plant.ini";  // the same bytes under another path: no change
  const auto version = ChangedInputs(older, then);
  ASSERT_EQ(version.size(), 1u);
  EXPECT_THAT(version[0], HasSubstr("smctune 0.0.1 wrote it, this is "));
  older.plant_file.clear();
  older.plant_file_crc32.clear();
  const auto both = ChangedInputs(older, then);
  ASSERT_EQ(both.size(), 2u);
  EXPECT_THAT(both[1], HasSubstr("it tuned a built-in plant, the config now the plant file "
                                 "\"a.plant.ini\""));
  EXPECT_TRUE(ChangedInputs(JournalInputs{}, then).empty());  // a journal from before
  EXPECT_THROW(CurrentJournalInputs(dir + "/missing.plant.ini", "missing"), ConfigError);
}

}  // namespace
}  // namespace smctune
