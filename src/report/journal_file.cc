#include "smctune/report/journal_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "smctune/core/atomic_file.h"
#include "smctune/core/config_error.h"
#include "smctune/report/json_io.h"

namespace smctune {
namespace {

// The lookup key: the context and the point's bits (a point is found only if it is exactly
// the point evaluated, as a deterministic replay asks for it).
std::string Key(const std::string& context, const Eigen::VectorXd& x) {
  std::string key = context;
  key += '|';
  char word[17];
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    std::uint64_t bits = 0;
    const double v = x[i];
    std::memcpy(&bits, &v, sizeof bits);
    std::snprintf(word, sizeof word, "%016llx", static_cast<unsigned long long>(bits));
    key += word;
  }
  return key;
}

std::string ErrnoText() { return std::strerror(errno); }

}  // namespace

JournalFile::JournalFile(std::string path, JournalHeader header)
    : path_(std::move(path)), header_(std::move(header)) {}

JournalFile::~JournalFile() {
  if (fd_ >= 0) ::close(fd_);
}

std::unique_ptr<JournalFile> JournalFile::Create(const std::string& path,
                                                 const JournalHeader& header) {
  JournalLine line;
  line.type = JournalLine::Type::kHeader;
  line.header = header;
  WriteFileAtomically(path, JournalLineJson(line) + "\n");
  std::unique_ptr<JournalFile> journal(new JournalFile(path, header));
  journal->fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (journal->fd_ < 0) throw std::runtime_error("cannot append to " + path + ": " + ErrnoText());
  return journal;
}

std::unique_ptr<JournalFile> JournalFile::Open(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ConfigError(path + ": cannot read it (resume needs the journal a `smctune tune` run "
                             "writes into its output folder)");
  }
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Complete lines only: a partial last line is what a kill in a write leaves.
  const std::size_t complete = text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1;
  std::unique_ptr<JournalFile> journal;
  std::size_t at = 0;
  for (long number = 1; at < complete; ++number) {
    const std::size_t end = text.find('\n', at);
    JournalLine line;
    try {
      line = ParseJournalLine(text.substr(at, end - at));
    } catch (const ConfigError& e) {
      throw ConfigError(path + ": line " + std::to_string(number) + " is not a journal record (" +
                        e.what() + ")");
    }
    at = end + 1;
    if ((number == 1) != (line.type == JournalLine::Type::kHeader)) {
      throw ConfigError(path + ": line " + std::to_string(number) +
                        (number == 1 ? " is not the journal's header" : " is a second header"));
    }
    if (number == 1) {
      journal.reset(new JournalFile(path, line.header));
    } else {
      journal->Load(line);
    }
  }
  if (!journal) throw ConfigError(path + ": empty (no journal header)");
  if (complete < text.size() && ::truncate(path.c_str(), static_cast<off_t>(complete)) != 0) {
    throw std::runtime_error("cannot truncate " + path + ": " + ErrnoText());
  }
  journal->fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (journal->fd_ < 0) throw std::runtime_error("cannot append to " + path + ": " + ErrnoText());
  return journal;
}

void JournalFile::Load(const JournalLine& line) {
  switch (line.type) {
    case JournalLine::Type::kCost: costs_[Key(line.context, line.x)] = {line.cost, true}; break;
    case JournalLine::Type::kLocalStart:
      local_starts_[Key(line.context, line.x)] = {line.local, true};
      break;
    case JournalLine::Type::kStage:
    case JournalLine::Type::kHeader: break;
  }
}

void JournalFile::Append(const std::string& line, bool sync) {
  const std::string text = line + "\n";
  // One write() per line (O_APPEND): a line is never interleaved or split by another.
  const ssize_t written = ::write(fd_, text.data(), text.size());
  if (written != static_cast<ssize_t>(text.size())) {
    throw std::runtime_error("cannot append to " + path_ + ": " +
                             (written < 0 ? ErrnoText() : std::string("short write")));
  }
  if (sync && ::fdatasync(fd_) != 0) {
    throw std::runtime_error("cannot flush " + path_ + ": " + ErrnoText());
  }
}

bool JournalFile::FindCost(const std::string& context, const Eigen::VectorXd& x, MemoCost* out) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = costs_.find(Key(context, x));
  if (it == costs_.end()) return false;
  *out = it->second.first;
  found_costs_ += it->second.second;
  return true;
}

void JournalFile::RecordCost(const std::string& context, const Eigen::VectorXd& x,
                             const GainEvaluation& e) {
  JournalLine line;
  line.type = JournalLine::Type::kCost;
  line.context = context;
  line.x = x;
  line.cost = {e.cost, e.ok};
  // Where a run failed the cost is the failure penalty alone, and Cost() abandons the other
  // members' runs once they cannot change it (which ones depends on the threads' timing): the
  // line records no member scores there, so that a rerun writes the same journal.
  line.scores = e.ok ? e.scenario_score
                     : std::vector<double>(e.scenario_score.size(), std::nan(""));
  std::lock_guard<std::mutex> lock(mutex_);
  Append(JournalLineJson(line), false);
  costs_[Key(context, x)] = {line.cost, false};
}

bool JournalFile::FindLocalStart(const std::string& context, const Eigen::VectorXd& start,
                                 LocalStartRecord* out) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = local_starts_.find(Key(context, start));
  if (it == local_starts_.end()) return false;
  *out = it->second.first;
  found_local_starts_ += it->second.second;
  return true;
}

void JournalFile::RecordLocalStart(const std::string& context, const Eigen::VectorXd& start,
                                   const LocalStartRecord& record) {
  JournalLine line;
  line.type = JournalLine::Type::kLocalStart;
  line.context = context;
  line.x = start;
  line.local = record;
  std::lock_guard<std::mutex> lock(mutex_);
  Append(JournalLineJson(line), true);
  local_starts_[Key(context, start)] = {record, false};
}

void JournalFile::RecordStage(const std::string& controller, const std::string& event) {
  JournalLine line;
  line.type = JournalLine::Type::kStage;
  line.context = controller;
  line.event = event;
  std::lock_guard<std::mutex> lock(mutex_);
  Append(JournalLineJson(line), true);
}

}  // namespace smctune
