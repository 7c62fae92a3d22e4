// A config over its base (config.base): which keys win, where each comes from, and the bases
// refused.

#include "smctune/config/key_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "smctune/config/run_config.h"
#include "smctune/core/config_error.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Writes `files` (name -> text) into a fresh folder; returns the folder.
std::string WriteFiles(const std::string& tag, const std::map<std::string, std::string>& files) {
  const std::string dir = test::FreshOutputDir("key_reader/" + tag);
  fs::create_directories(dir);
  for (const auto& [name, text] : files) std::ofstream(dir + "/" + name) << text;
  return dir;
}

std::string ErrorOf(const std::string& path) {
  std::map<std::string, std::string> inherited;
  try {
    ReadConfigKeys(path, &inherited);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ReadConfigKeys, AConfigReplacesItsBasesKeysAndNamesWhereTheOthersComeFrom) {
  const std::string dir = WriteFiles(
      "chain", {{"a.ini", "[config]\nbase = b.ini\n[tune]\ncontrollers = pid\n"},
                {"b.ini", "[config]\nbase = c.ini\n[tune]\nseed = 2\ncontrollers = sta\n"},
                {"c.ini", "[plant]\nname = robot_2dof\n[tune]\nseed = 3\nthreads = 1\n"}});
  std::map<std::string, std::string> inherited;
  const TextMap keys = ReadConfigKeys(dir + "/a.ini", &inherited);
  EXPECT_EQ(keys, (TextMap{{"plant.name", "robot_2dof"},
                           {"tune.controllers", "pid"},
                           {"tune.seed", "2"},
                           {"tune.threads", "1"}}));
  EXPECT_EQ(inherited, (std::map<std::string, std::string>{{"plant.name", dir + "/c.ini"},
                                                           {"tune.seed", dir + "/b.ini"},
                                                           {"tune.threads", dir + "/c.ini"}}));
}

TEST(ReadConfigKeys, ABaseMustBeAReadableFileOfTheSameFolderOutsideAnyCycle) {
  const std::string dir =
      WriteFiles("refused", {{"other_folder.ini", "[config]\nbase = ../x.ini\n"},
                             {"missing.ini", "[config]\nbase = nowhere.ini\n"},
                             {"empty.ini", "[config]\nbase =\n"},
                             {"self.ini", "[config]\nbase = self.ini\n"},
                             {"p.ini", "[config]\nbase = q.ini\n"},
                             {"q.ini", "[config]\nbase = p.ini\n"}});
  EXPECT_THAT(ErrorOf(dir + "/other_folder.ini"),
              HasSubstr("other_folder.ini: config.base = ../x.ini violates: a file name in the "
                        "same folder as"));
  EXPECT_THAT(ErrorOf(dir + "/missing.ini"),
              HasSubstr("missing.ini: config.base = nowhere.ini violates: the base config must be "
                        "readable: cannot read config file '" +
                        dir + "/nowhere.ini'"));
  EXPECT_THAT(ErrorOf(dir + "/empty.ini"), HasSubstr("config.base = (empty) violates"));
  EXPECT_THAT(ErrorOf(dir + "/self.ini"),
              HasSubstr("config.base = self.ini violates: no config may be its own base"));
  EXPECT_THAT(ErrorOf(dir + "/p.ini"),
              HasSubstr("q.ini: config.base = p.ini violates: no config may be its own base (a "
                        "cycle through " +
                        dir + "/p.ini)"));
}

// A rule broken by a key of the base names the base file, not the config that was given.
TEST(ReadConfigKeys, AViolationOfABaseKeyNamesTheBase) {
  const std::string dir = WriteFiles(
      "messages", {{"run.ini", "[config]\nbase = common.ini\n[controller]\nname = intsmc\n"},
                   {"common.ini", "[plant]\nname = robot_2dof\n[simulation]\nrel_tol = 2\n"}});
  try {
    LoadRunConfig(dir + "/run.ini", {});
    FAIL() << "rel_tol = 2 was accepted";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(dir + "/common.ini: simulation.rel_tol = 2 violates"));
  }
  // The merged config is the one that runs (and whose effective config is written).
  const RunConfig run = LoadRunConfig(dir + "/run.ini", {"simulation.rel_tol=1e-7"});
  EXPECT_EQ(run.plant->name, "robot_2dof");
  EXPECT_EQ(run.controller_name, "intsmc");
}

}  // namespace
}  // namespace smctune
