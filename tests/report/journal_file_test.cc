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
#include "tests/test_util.h"

namespace smctune {
namespace {

using ::testing::HasSubstr;

JournalHeader Header() {
  return {"smctune test", "a.tune.ini", {{"tune.seed", "1", true}, {"tune.controllers", "intsmc", false}}};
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
}

}  // namespace
}  // namespace smctune
