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

#include <boost/crc.hpp>

#include "smctune/core/atomic_file.h"
#include "smctune/core/config_error.h"
#include "smctune/optim/global_search.h"
#include "smctune/optim/local_refine.h"
#include "smctune/report/json_io.h"
#include "smctune/sim/simulate.h"

namespace smctune {
namespace {

std::string Crc32Hex(const std::string& bytes) {
  boost::crc_32_type crc;
  crc.process_bytes(bytes.data(), bytes.size());
  char hex[9];
  std::snprintf(hex, sizeof hex, "%08x", static_cast<unsigned>(crc.checksum()));
  return hex;
}

// A journal line: the record's JSON object with its checksum as the last member,
// ..., "crc32":"xxxxxxxx"}, the CRC-32 of the object without that member.
constexpr char kChecksumMember[] = ",\"crc32\":\"";
std::string WithChecksum(const std::string& json) {
  return json.substr(0, json.size() - 1) + kChecksumMember + Crc32Hex(json) + "\"}";
}
enum class Checksum { kAbsent, kValid, kInvalid };
// The line's checksum against its content.
Checksum CheckChecksum(const std::string& line) {
  const std::size_t at = line.rfind(kChecksumMember);
  const std::size_t member = sizeof kChecksumMember - 1;
  if (at == std::string::npos || line.size() != at + member + 8 + 2 ||
      line.compare(line.size() - 2, 2, "\"}") != 0) {
    return Checksum::kAbsent;
  }
  const std::string body = line.substr(0, at) + "}";
  return line.compare(at + member, 8, Crc32Hex(body)) == 0 ? Checksum::kValid : Checksum::kInvalid;
}

constexpr char kFinished[] = "finished";  // the stage event of MarkFinished (no controller)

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

JournalInputs CurrentJournalInputs(const std::string& plant_file, const std::string& shown_as) {
  JournalInputs inputs;
  inputs.recorded = true;
  inputs.smctune = SmctuneVersion();
  inputs.sundials = SundialsVersion();
  inputs.nlopt = NloptVersion();
  inputs.ceres = CeresVersion();
  if (!plant_file.empty()) {
    std::ifstream in(plant_file, std::ios::binary);
    if (!in.is_open()) {
      throw ConfigError("plant.file = " + shown_as + " violates: cannot read " + plant_file);
    }
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    inputs.plant_file = shown_as;
    inputs.plant_file_crc32 = Crc32Hex(bytes);
  }
  return inputs;
}

std::vector<std::string> ChangedInputs(const JournalInputs& journal, const JournalInputs& now) {
  std::vector<std::string> changed;
  if (!journal.recorded) return changed;
  const auto version = [&](const char* what, const std::string& then, const std::string& current) {
    if (then != current) {
      changed.push_back(std::string(what) + " " + then + " wrote it, this is " + current);
    }
  };
  version("smctune", journal.smctune, now.smctune);
  version("SUNDIALS", journal.sundials, now.sundials);
  version("NLopt", journal.nlopt, now.nlopt);
  version("Ceres", journal.ceres, now.ceres);
  // The file's content decides, not its path (a results folder may be read from elsewhere).
  if (journal.plant_file.empty() != now.plant_file.empty()) {
    changed.push_back("it tuned " +
                      (journal.plant_file.empty() ? std::string("a built-in plant")
                                                  : "the plant file \"" + journal.plant_file + "\"") +
                      ", the config now " +
                      (now.plant_file.empty() ? std::string("a built-in plant")
                                              : "the plant file \"" + now.plant_file + "\""));
  } else if (journal.plant_file_crc32 != now.plant_file_crc32) {
    changed.push_back("the plant file " + now.plant_file +
                      " changed since the journal was written (CRC-32 " +
                      journal.plant_file_crc32 + ", now " + now.plant_file_crc32 + ")");
  }
  return changed;
}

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
  WriteFileAtomically(path, WithChecksum(JournalLineJson(line)) + "\n");
  std::unique_ptr<JournalFile> journal(new JournalFile(path, header));
  journal->fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (journal->fd_ < 0) throw std::runtime_error("cannot append to " + path + ": " + ErrnoText());
  return journal;
}

std::unique_ptr<JournalFile> JournalFile::Open(const std::string& path) {
  if (std::error_code ec; !std::filesystem::is_regular_file(path, ec)) {
    throw ConfigError(path + ": not a file (resume needs the journal a `smctune tune` run writes "
                             "into its output folder)");
  }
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
    const std::string raw = text.substr(at, end - at);
    const std::string where = path + ": line " + std::to_string(number);
    JournalLine line;
    try {
      line = ParseJournalLine(raw);
    } catch (const ConfigError& e) {
      throw ConfigError(where + " is not a journal record (" + e.what() + ")");
    }
    at = end + 1;
    if ((number == 1) != (line.type == JournalLine::Type::kHeader)) {
      throw ConfigError(where + (number == 1 ? " is not the journal's header" : " is a second header"));
    }
    // A journal that records its inputs checksums every line; an older one has none.
    const Checksum check = CheckChecksum(raw);
    const bool checked = number == 1 ? line.header.inputs.recorded : journal->header_.inputs.recorded;
    if (check == Checksum::kInvalid || (checked && check == Checksum::kAbsent)) {
      throw ConfigError(where + " fails its checksum: the record was edited or damaged after it "
                        "was written (start afresh with `smctune tune CONFIG --out DIR --force`)");
    }
    if (number == 1) {
      line.header.effective_config = ResolveStoredPaths(std::move(line.header.effective_config),
                                                        line.header.format_version, path);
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

bool JournalFile::IsFinished(const std::string& path) {
  if (std::error_code ec; !std::filesystem::is_regular_file(path, ec)) return false;
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t last_end = text.rfind('\n');
  if (last_end == std::string::npos) return false;
  const std::size_t first_end = text.find('\n');
  const std::size_t last_begin = last_end == 0 ? 0 : text.rfind('\n', last_end - 1) + 1;
  try {
    const JournalLine header = ParseJournalLine(text.substr(0, first_end));
    if (header.type != JournalLine::Type::kHeader) return false;
    if (!header.header.inputs.recorded) return true;  // from before MarkFinished
    const JournalLine last = ParseJournalLine(text.substr(last_begin, last_end - last_begin));
    return last.type == JournalLine::Type::kStage && last.context.empty() &&
           last.event == kFinished;
  } catch (const ConfigError&) {
    return false;
  }
}

void JournalFile::MarkFinished() { RecordStage("", kFinished); }

void JournalFile::Append(const std::string& line, bool sync) {
  const std::string text = WithChecksum(line) + "\n";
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
