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

#include "smctune/core/violations.h"
#include "smctune/report/json_io.h"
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

// The plant specification smctune was written from is not in the repository: no source file,
// config, plant file, test or committed report cites its sections (docs/models.md states the
// models, docs/accuracy.md the numerical hazards).
TEST(Docs, NothingInTheRepositoryCitesTheSpecification) {
  static const std::regex citation(R"(\b[Ss]pec (§|[0-9]))");
  const fs::path root(SMCTUNE_SOURCE_DIR);
  int files = 0;
  for (const std::string folder : {"src", "problems", "configs", "tests", "results"}) {
    for (const auto& entry : fs::recursive_directory_iterator(root / folder)) {
      const std::string ext = entry.path().extension().string();
      if (!entry.is_regular_file() || entry.path().filename() == "docs_test.cc" ||
          (ext != ".cc" && ext != ".h" && ext != ".ini" && ext != ".md" && ext != ".txt" &&
           ext != "" && ext != ".in")) {
        continue;
      }
      ++files;
      const std::string text = test::ReadFile(entry.path().string());
      std::smatch m;
      EXPECT_FALSE(std::regex_search(text, m, citation))
          << fs::relative(entry.path(), root).string() << ": " << m.str();
    }
  }
  EXPECT_GT(files, 100);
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
// `folder`: a results folder below results/ ("robot_2dof", "robot_2dof/baselines").
std::map<std::string, ReportedSet> Reported(const std::string& folder) {
  const std::string md = test::ReadFile(std::string(SMCTUNE_SOURCE_DIR) + "/results/" + folder + "/report.md");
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
// The rows of a page's table after `heading`, each checked against the report of `folder`:
// | gain set | J | robust objective | worst RMSE (one per output) | feasible members | held out |.
int CheckQuotedRows(const std::string& page, const std::string& heading, const std::string& folder) {
  const auto reported = Reported(folder);
  int checked = 0;
  for (const auto& row : TableAfter(page, heading)) {
    SCOPED_TRACE(folder + " " + row.front());
    EXPECT_EQ(row.size(), 6u);
    if (row.size() != 6u || reported.count(row.front()) != 1u) {
      ADD_FAILURE() << "no gain set " << row.front() << " in results/" << folder;
      continue;
    }
    const ReportedSet& r = reported.at(row.front());
    EXPECT_GE(r.card.size(), 6u) << "no results-card row";
    if (r.card.size() < 6u) continue;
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
  return checked;
}

// The numbers docs/results.md quotes from the committed results are the committed reports'
// (which the report tests tie to gains.json): the main job's tables and the example plants'.
TEST(Docs, TheResultsPageQuotesTheCommittedReports) {
  const std::string page = test::ReadFile(std::string(SMCTUNE_SOURCE_DIR) + "/docs/results.md");
  int checked = CheckQuotedRows(page, "**Robot**", "robot_2dof") +
                CheckQuotedRows(page, "**Hydraulic axis**", "hydraulic_axis");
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

// docs/controllers.md quotes the baseline study's committed reports: every law on both plants.
TEST(Docs, TheBaselineStudyQuotesTheCommittedReports) {
  const std::string page = test::ReadFile(std::string(SMCTUNE_SOURCE_DIR) + "/docs/controllers.md");
  EXPECT_EQ(CheckQuotedRows(page, "**Robot**", "robot_2dof/baselines") +
                CheckQuotedRows(page, "**Hydraulic axis**", "hydraulic_axis/baselines"),
            2 * 8);  // published INTSMC and NTSMC, six tuned laws
}

std::string Committed(const std::string& path) {
  return test::ReadFile(std::string(SMCTUNE_SOURCE_DIR) + "/" + path);
}
TuningResult CommittedTuning(const std::string& plant) {
  const std::string path = "results/" + plant + "/gains.json";
  return ParseTuningResult(Committed(path), path);
}
const GainSetResult& SetNamed(const TuningResult& r, const std::string& name) {
  for (const auto& g : r.gain_sets) {
    if (g.name == name) return g;
  }
  throw std::runtime_error("no gain set " + name);
}
std::string Rounded(double v) { return FormatFixed(v, 0); }
// "24 995": thousands grouped by a space, as the pages write counts.
std::string Grouped(long n) {
  std::string digits = std::to_string(n), out;
  for (std::size_t k = 0; k < digits.size(); ++k) {
    if (k > 0 && (digits.size() - k) % 3 == 0) out += ' ';
    out += digits[k];
  }
  return out;
}

// Every number the pages other than docs/results.md quote from a committed file under results/
// is that file's: the seed studies, the main job's run statistics and phase times, the
// integrator choice, the accuracy guard's count, the example tuning's wall time.
TEST(Docs, TheNumbersQuotedFromResultsAreTheCommittedFiles) {
  int checked = 0;
  // Compared with every run of white space as one space (a quote may wrap).
  const auto flat = [](const std::string& text) {
    return std::regex_replace(text, std::regex("\\s+"), " ");
  };
  const auto quotes = [&](const std::string& page, const std::string& text) {
    EXPECT_NE(flat(Committed(page)).find(text), std::string::npos)
        << page << " does not quote \"" << text << "\"";
    ++checked;
  };
  // docs/seed-robustness.md: the committed studies' table.
  const std::string robustness = Committed("docs/seed-robustness.md");
  for (const auto& [label, plant] : {std::pair<std::string, std::string>{"robot", "robot_2dof"},
                                     {"hydraulic", "hydraulic_axis"}}) {
    const std::string path = "results/" + plant + "/seed_study.json";
    const SeedStudyResult study = ParseSeedStudy(Committed(path), path).study;
    for (const auto& set : study.sets) {
      std::string controller = set.name.substr(set.name.find('_') + 1);
      for (auto& c : controller) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      std::string row = "| " + label + ", tuned " + controller + " |";
      for (double cost : set.costs) row += " " + FormatFixed(cost, 5) + " |";
      row += " " + FormatFixed(set.reference_cost, 5) + " | " + FormatFixed(100 * set.spread(), 2) +
             " % | " + FormatFixed(100 * set.worst_gap(), 2) + " % |";
      quotes("docs/seed-robustness.md", row);
      const auto [fewest, most] = std::minmax_element(set.evaluations.begin(), set.evaluations.end());
      quotes("docs/seed-robustness.md", std::to_string(*fewest) + "–" + std::to_string(*most) +
                                            (set.name == "tuned_intsmc" ? " evaluations per seed"
                                                                        : " for the NTSMC"));
    }
  }
  // docs/tuning.md: the main job's failed runs at the global stage's setting.
  for (const auto& [plant, set_name, words] :
       {std::tuple<std::string, std::string, std::string>{"robot_2dof", "tuned_ntsmc", "its NTSMC "},
        {"hydraulic_axis", "tuned_intsmc", "INTSMC "},
        {"hydraulic_axis", "tuned_ntsmc", "its NTSMC "}}) {
    const TuningResult tuning = CommittedTuning(plant);
    const RunStatistics& runs = SetNamed(tuning, set_name).runs.front();
    const double ratio = (runs.failed_s / runs.failed) / (runs.ok_s / runs.ok);
    quotes("docs/tuning.md", words + std::to_string(runs.failed) + " of " +
                                 Grouped(runs.ok + runs.failed + runs.abandoned));
    quotes("docs/tuning.md", FormatFixed(ratio, 1) + "×");
    if (set_name != "tuned_ntsmc" || plant == "robot_2dof") {
      quotes("docs/tuning.md", "the longest " + Rounded(1000 * runs.failed_max_s) + " ms");
    }
  }
  // docs/benchmarks.md: the main job's phases.
  for (const auto& [label, plant] : {std::pair<std::string, std::string>{"robot", "robot_2dof"},
                                     {"hydraulic axis", "hydraulic_axis"}}) {
    const TuningResult r = CommittedTuning(plant);
    const auto& p = r.phase_wall_time;
    quotes("docs/benchmarks.md",
           "| " + label + " | " + Rounded(p.tuning_s) + " s (" +
               Rounded(SetNamed(r, "tuned_intsmc").wall_time_s) + " + " +
               Rounded(SetNamed(r, "tuned_ntsmc").wall_time_s) + ") | " +
               FormatFixed(p.adversarial_s, 1) + " s | " + FormatFixed(p.accuracy_s, 1) + " s | " +
               Rounded(p.pareto_s) + " s |");
  }
  quotes("docs/tuning.md",
         "(committed runs: " + Rounded(CommittedTuning("robot_2dof").phase_wall_time.pareto_s) +
             " s for the robot, " + Rounded(CommittedTuning("hydraulic_axis").phase_wall_time.pareto_s) +
             " s for the hydraulic axis)");
  // docs/accuracy.md: the hydraulic axis's integrator choice and its report's accuracy guard.
  const TuningResult hydraulic = CommittedTuning("hydraulic_axis");
  const std::string choice = hydraulic.method_choice;
  const auto from = choice.find("not stiff: ");
  ASSERT_NE(from, std::string::npos) << choice;
  quotes("docs/accuracy.md", choice.substr(from, choice.find(')', from) + 1 - from));
  std::smatch m;
  const std::string report = Committed("results/hydraulic_axis/report.md");
  ASSERT_TRUE(std::regex_search(report, m,
                                std::regex("Accuracy guard: ([0-9]+) comparisons.* the largest "
                                           "relative difference is ([0-9.e+-]+)")));
  quotes("docs/accuracy.md",
         "(`results/hydraulic_axis/report.md`: " + m[1].str() + " comparisons, largest " + m[2].str());
  // docs/benchmarks.md: every search's evaluations to target and median of the committed
  // sample-efficiency tables (bold dropped; ">N on every seed" where every seed ran out).
  for (const std::string plant : {"robot_2dof", "hydraulic_axis"}) {
    const std::string path = "results/benchmarks/sample_efficiency_" + plant + ".md";
    std::istringstream rows(Committed(path));
    int searches = 0;
    for (std::string line; std::getline(rows, line);) {
      if (line.rfind("| " + plant + " |", 0) != 0) continue;
      const std::vector<std::string> cells = Cells(line);
      ASSERT_GE(cells.size(), 5u) << line;
      std::istringstream seeds(cells[3]);
      std::set<std::string> distinct;
      for (std::string v; seeds >> v;) distinct.insert(v);
      const bool none = distinct.size() == 1 && distinct.begin()->front() == '>';
      const std::string quoted = "| " + (none ? *distinct.begin() + " on every seed" : cells[3]) +
                                 " | " + cells[4] + " |";
      EXPECT_NE(std::regex_replace(flat(Committed("docs/benchmarks.md")), std::regex("\\*\\*"), "")
                    .find(quoted),
                std::string::npos)
          << "docs/benchmarks.md does not quote \"" << quoted << "\" of " << path;
      ++searches;
    }
    EXPECT_GE(searches, 8) << path;
  }
  // docs/benchmarks.md: the thread-scaling table, row by row from scaling.csv.
  {
    std::istringstream csv(Committed("results/benchmarks/scaling.csv"));
    std::string line;
    std::getline(csv, line);  // header: members, then 4 columns per plant
    int rows = 0;
    for (; std::getline(csv, line); ++rows) {
      std::vector<double> v;
      std::istringstream cells(line);
      for (std::string cell; std::getline(cells, cell, ',');) v.push_back(std::stod(cell));
      ASSERT_EQ(v.size(), 9u) << line;
      const std::string members = FormatFixed(v[0], 0) + (v[0] == 1000 ? " (held-out)" : "");
      for (const auto& [label, at] : {std::pair<std::string, int>{"robot", 1}, {"hydraulic", 5}}) {
        quotes("docs/benchmarks.md", "| " + label + " | " + members + " | " +
                                         FormatFixed(v[at], 2) + " / " + FormatFixed(v[at + 1], 2) +
                                         " ms | " + FormatFixed(v[at + 2], 2) + " ms | " +
                                         FormatFixed(v[at + 3], 2) + " |");
      }
    }
    EXPECT_EQ(rows, 6);
    checked -= 2 * rows;  // counted apart from the fixed quotes below
  }
  // README.md: the example plant's committed tuning time.
  quotes("README.md", "took " + Rounded(CommittedTuning("duffing").wall_time_s) +
                          " s on 2 cores (`results/duffing/gains.json`, `timing.total_wall_time_s`)");
  EXPECT_EQ(checked, 4 * 2 + 3 * 2 + 2 + 2 + 1 + 2 + 1);
}

}  // namespace
}  // namespace smctune
