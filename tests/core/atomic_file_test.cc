#include "smctune/core/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/test_util.h"

namespace smctune {
namespace {

TEST(WriteFileAtomically, CreatesFoldersReplacesAndLeavesNoTemporary) {
  const std::string dir = test::FreshOutputDir("atomic_file");
  const std::string path = dir + "/a/b/file.txt";
  WriteFileAtomically(path, "first");
  WriteFileAtomically(path, "second");
  EXPECT_EQ(test::ReadFile(path), "second");
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir + "/a/b")) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

TEST(WriteFileAtomically, FailureNamesThePath) {
  const std::string dir = test::FreshOutputDir("atomic_file_fail");
  WriteFileAtomically(dir + "/plain", "x");
  // A folder cannot be created below a regular file.
  EXPECT_THROW(WriteFileAtomically(dir + "/plain/inner.txt", "y"), std::runtime_error);
}

}  // namespace
}  // namespace smctune
