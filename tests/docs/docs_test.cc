// The documentation as a reader meets it: every relative link of README.md, docs/*.md and
// problems/README.md resolves to a file of the repository (and a #fragment to a heading of it),
// the README stays a quick start (at most 15 000 bytes), and no page cites a document the
// repository does not hold ("spec §") or a commit id.

#include <algorithm>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cctype>
#include <filesystem>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/test_util.h"

namespace smctune {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> Pages() {
  const fs::path root = SMCTUNE_SOURCE_DIR;
  std::vector<fs::path> pages = {root / "README.md", root / "problems/README.md"};
  for (const auto& e : fs::directory_iterator(root / "docs")) {
    if (e.path().extension() == ".md") pages.push_back(e.path());
  }
  return pages;
}

// GitHub's anchor of a heading: lower case, spaces to '-', other punctuation dropped.
std::string Anchor(const std::string& heading) {
  std::string a;
  for (unsigned char c : heading) {
    if (std::isalnum(c) || c == '-' || c == '_' || c >= 0x80) {
      a += static_cast<char>(std::tolower(c));
    } else if (c == ' ') {
      a += '-';
    }
  }
  return a;
}

std::set<std::string> Anchors(const fs::path& page) {
  std::set<std::string> anchors;
  std::istringstream in(test::ReadFile(page.string()));
  bool fenced = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("```", 0) == 0) fenced = !fenced;
    if (fenced || line.empty() || line[0] != '#') continue;
    const std::size_t text = line.find_first_not_of('#');
    if (text == std::string::npos || line[text] != ' ') continue;
    anchors.insert(Anchor(line.substr(line.find_first_not_of(' ', text))));
  }
  return anchors;
}

TEST(Docs, EveryRelativeLinkResolves) {
  static const std::regex link(R"(\]\(([^)\s]+)\))");
  int checked = 0;
  for (const auto& page : Pages()) {
    const std::string text = test::ReadFile(page.string());
    for (std::sregex_iterator it(text.begin(), text.end(), link), end; it != end; ++it) {
      const std::string target = (*it)[1].str();
      if (target.rfind("http", 0) == 0 || target.rfind("mailto:", 0) == 0) continue;
      const std::size_t hash = target.find('#');
      const std::string file = target.substr(0, hash);
      const fs::path resolved = file.empty() ? page : page.parent_path() / file;
      ++checked;
      if (!fs::exists(resolved)) {
        ADD_FAILURE() << page.filename() << ": " << target << " does not exist";
        continue;
      }
      if (hash != std::string::npos && resolved.extension() == ".md") {
        const std::string fragment = target.substr(hash + 1);
        EXPECT_EQ(Anchors(resolved).count(fragment), 1u)
            << page.filename() << ": " << target << ": no such heading";
      }
    }
  }
  EXPECT_GT(checked, 50);
}

TEST(Docs, TheReadmeIsAQuickStartAndNoPageCitesWhatTheRepositoryLacks) {
  EXPECT_LE(fs::file_size(fs::path(SMCTUNE_SOURCE_DIR) / "README.md"), 15000u);
  // A commit id: 7 to 40 hex digits with at least one letter and one digit, as a word.
  static const std::regex commit(R"(\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b)");
  for (const auto& page : Pages()) {
    const std::string text = test::ReadFile(page.string());
    EXPECT_EQ(text.find("spec §"), std::string::npos) << page.filename();
    std::smatch m;
    EXPECT_FALSE(std::regex_search(text, m, commit))
        << page.filename() << ": " << (m.empty() ? "" : m.str());
  }
}

// Every shipped plant file is listed where a reader looks for them (docs/plant-files.md and
// problems/README.md), and nothing is listed that is not shipped.
TEST(Docs, EveryShippedPlantFileIsListedAndNoOther) {
  const fs::path root(SMCTUNE_SOURCE_DIR);
  std::vector<std::string> shipped;
  for (const auto& e : fs::directory_iterator(root / "problems")) {
    const std::string name = e.path().filename().string();
    if (name.size() > 10 && name.compare(name.size() - 10, 10, ".plant.ini") == 0) shipped.push_back(name);
  }
  EXPECT_GE(shipped.size(), 8u);
  static const std::regex listed(R"(`(?:problems/)?([a-z0-9_]+\.plant\.ini)`)");
  for (const char* page : {"docs/plant-files.md", "problems/README.md"}) {
    const std::string text = test::ReadFile((root / page).string());
    std::vector<std::string> named;
    for (std::sregex_iterator it(text.begin(), text.end(), listed), end; it != end; ++it) {
      named.push_back((*it)[1]);
    }
    for (const auto& file : shipped) {
      EXPECT_NE(std::find(named.begin(), named.end(), file), named.end()) << page << " lacks " << file;
    }
    for (const auto& file : named) {
      EXPECT_TRUE(fs::exists(root / "problems" / file)) << page << " names " << file;
    }
  }
}

}  // namespace
}  // namespace smctune
