// The documentation as a reader meets it: every relative link of README.md, docs/*.md and
// problems/README.md resolves to a file of the repository (and a #fragment to a heading of it),
// the README stays a quick start (at most 15 000 bytes), and no page cites a document the
// repository does not hold ("spec §") or a commit id; every shipped plant file is listed, and the
// results page quotes the committed reports' numbers as they stand.

#include <algorithm>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cctype>
#include <filesystem>
#include <map>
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

// The cells of a Markdown table row ("| a | b \| c |" -> {"a", "b \| c"}).
std::vector<std::string> Cells(const std::string& row) {
  std::vector<std::string> cells;
  std::string cell;
  for (std::size_t i = 1; i < row.size(); ++i) {
    if (row[i] == '|' && row[i - 1] != '\\') {
      const auto first = cell.find_first_not_of(' '), last = cell.find_last_not_of(' ');
      cells.push_back(first == std::string::npos ? "" : cell.substr(first, last - first + 1));
      cell.clear();
    } else {
      cell += row[i];
    }
  }
  return cells;
}

// The rows of the first table after `heading` in `text`, as cells (its header and rule left out).
std::vector<std::vector<std::string>> TableAfter(const std::string& text, const std::string& heading) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text.substr(text.find(heading)));
  bool in_table = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("|", 0) == 0) {
      if (in_table && line.rfind("|---", 0) != 0) rows.push_back(Cells(line));
      in_table = true;
    } else if (in_table) {
      break;
    }
  }
  return rows;
}

// What a committed report states of each gain set: its results-card row (worst RMSEs with their
// units, J, feasible members, held out, effort) and its robust objective (the Gain sets table).
struct ReportedSet {
  std::vector<std::string> card;
  std::string robust_objective;
};
std::map<std::string, ReportedSet> Reported(const std::string& plant) {
  const std::string md = test::ReadFile(std::string(SMCTUNE_SOURCE_DIR) + "/results/" + plant + "/report.md");
  std::map<std::string, ReportedSet> sets;
  for (auto row : TableAfter(md, "## Results")) {
    std::string name = row.front();
    if (name.rfind("**", 0) == 0) name = name.substr(2, name.find("**", 2) - 2);
    sets[name].card = row;
  }
  for (const auto& row : TableAfter(md, "## Gain sets")) sets[row.front()].robust_objective = row[3];
  return sets;
}

std::string WithoutUnit(const std::string& value) { return value.substr(0, value.find(' ')); }

// The numbers docs/results.md quotes from the committed results are the committed reports'
// (which the report tests tie to gains.json): the main job's tables and the example plants'.
TEST(Docs, TheResultsPageQuotesTheCommittedReports) {
  const std::string page = test::ReadFile(std::string(SMCTUNE_SOURCE_DIR) + "/docs/results.md");
  int checked = 0;
  for (const auto& [heading, plant] : {std::pair<std::string, std::string>{"**Robot**", "robot_2dof"},
                                       {"**Hydraulic axis**", "hydraulic_axis"}}) {
    const auto reported = Reported(plant);
    for (const auto& row : TableAfter(page, heading)) {
      SCOPED_TRACE(plant + " " + row.front());
      ASSERT_EQ(row.size(), 6u);
      ASSERT_EQ(reported.count(row.front()), 1u);
      const ReportedSet& r = reported.at(row.front());
      ASSERT_GE(r.card.size(), 6u) << "no results-card row";
      const std::size_t outputs = r.card.size() - 5;
      std::string rmse;
      for (std::size_t c = 1; c <= outputs; ++c) rmse += (c > 1 ? ", " : "") + WithoutUnit(r.card[c]);
      EXPECT_EQ(row[1], r.card[outputs + 1]) << "J";
      EXPECT_EQ(row[2], r.robust_objective) << "robust objective";
      EXPECT_EQ(row[3], rmse) << "worst RMSE";
      EXPECT_EQ(row[4], r.card[outputs + 2]) << "feasible members";
      EXPECT_EQ(row[5], r.card[outputs + 3]) << "held out";
      ++checked;
    }
  }
  const char* columns[] = {"published_intsmc", "published_ntsmc", "tuned_intsmc", "tuned_ntsmc"};
  for (const auto& row : TableAfter(page, "## Example plants")) {
    const std::string plant = row.front().substr(1, row.front().size() - 2);  // `name`
    const auto reported = Reported(plant);
    for (std::size_t k = 0; k < 4; ++k) {
      SCOPED_TRACE(plant + " " + columns[k]);
      ASSERT_EQ(reported.count(columns[k]), 1u);
      const ReportedSet& r = reported.at(columns[k]);
      ASSERT_GE(r.card.size(), 6u) << "no results-card row";
      const std::string& quoted = row[k + 1];  // "robust (J...)"
      EXPECT_EQ(quoted.substr(0, quoted.find(' ')), r.robust_objective);
      EXPECT_EQ(quoted.substr(quoted.find('(') + 1).rfind(r.card[r.card.size() - 4], 0), 0u)
          << quoted << " vs J " << r.card[r.card.size() - 4];
      ++checked;
    }
  }
  EXPECT_GE(checked, 8 + 6 * 4);
}

}  // namespace
}  // namespace smctune
