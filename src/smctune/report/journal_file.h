#pragma once
// DIR/journal.jsonl of `smctune tune`: the TuningJournal (tuning/journal.h) as a file, so that
// `smctune tune --resume DIR` continues an interrupted run.
//
// One JSON document per line: first the header (the smctune version, the config source and the
// effective config, every key exactly as the run read it), then, as the run goes, one record per
// objective evaluation of the searches (context, point, cost, per-member scores), per finished
// local start (context, start point, result) and per stage boundary; the last line of a run
// that wrote its result marks it finished. Each line ends with the CRC-32 of the rest of it.
//
// Writing: a new journal replaces an old one atomically (WriteFileAtomically of the header);
// then every record is appended with a single write() of its whole line, and the file is
// flushed to disk at every stage boundary. A run killed in a write (SIGKILL, power loss) can
// leave at most the last line partial: Open drops it (and truncates the file to the last
// complete line before appending). An empty or foreign file, or a malformed line before the
// last one, is refused.

#include <Eigen/Core>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "smctune/core/config_entry.h"
#include "smctune/tuning/journal.h"

namespace smctune {

// What determines every cost a journal records besides its effective config: the versions of
// smctune and of the libraries that compute a cost, and the bytes of the plant file (a compiled
// plant has none). A journal written before journals carried them has `recorded` false.
struct JournalInputs {
  bool recorded = false;
  std::string smctune, sundials, nlopt, ceres;  // versions
  std::string plant_file;        // as the effective config names it; empty: a compiled plant
  std::string plant_file_crc32;  // CRC-32 of its bytes, 8 hex digits
};

// The inputs of a tuning of `plant_file` (empty: a compiled plant; else the path the config's
// plant.file resolved to, read now) as this build computes them. Throws ConfigError naming the
// file if it cannot be read.
JournalInputs CurrentJournalInputs(const std::string& plant_file, const std::string& shown_as);
// One line per input that differs between the journal's and now ("the plant file P changed
// since the journal was written (CRC-32 a, now b)", "smctune 0.1 wrote it, this is 0.2", ...);
// empty if they match or the journal predates the record.
std::vector<std::string> ChangedInputs(const JournalInputs& journal, const JournalInputs& now);

struct JournalHeader {
  std::string version;  // SmctuneVersion() of the writer
  std::string config_source;
  // As stored: Create's caller passes them relative to the journal's folder (StoredInFolder);
  // Open returns them with plant.file absolute (ResolveStoredPaths).
  std::vector<ConfigEntry> effective_config;
  JournalInputs inputs;
  int format_version = 2;  // of the file read (json_io.h's kFormatVersion; 1: none recorded)
};

// One line of a journal, parsed (json_io.h reads and writes it).
struct JournalLine {
  enum class Type { kHeader, kCost, kLocalStart, kStage };
  Type type = Type::kHeader;
  JournalHeader header;            // kHeader
  std::string context;             // kCost, kLocalStart; the controller for kStage
  Eigen::VectorXd x;               // kCost: the point; kLocalStart: the start
  MemoCost cost;                   // kCost
  std::vector<double> scores;      // kCost: J_s per member (informational)
  LocalStartRecord local;          // kLocalStart
  std::string event;               // kStage
};

class JournalFile final : public TuningJournal {
 public:
  // A new journal at `path` with `header`, replacing any. Throws std::runtime_error on I/O failure.
  static std::unique_ptr<JournalFile> Create(const std::string& path, const JournalHeader& header);
  // The journal at `path`, loaded, to continue it. Throws ConfigError naming the path and the line
  // if it is not a journal of smctune tune, or if a record fails its checksum (every line of a
  // journal that records its inputs ends with the CRC-32 of the rest of it).
  static std::unique_ptr<JournalFile> Open(const std::string& path);
  // Whether the journal at `path` records a finished run (MarkFinished), read only; false for a
  // file that is not a journal. A journal from before MarkFinished existed counts as finished
  // (its run wrote gains.json).
  static bool IsFinished(const std::string& path);
  ~JournalFile() override;
  JournalFile(const JournalFile&) = delete;
  JournalFile& operator=(const JournalFile&) = delete;

  const JournalHeader& header() const { return header_; }
  long recorded_costs() const { return static_cast<long>(costs_.size()); }
  long recorded_local_starts() const { return static_cast<long>(local_starts_.size()); }
  // How many lookups found a record read from the file (what a resumed run did not have to
  // simulate); a point this run recorded and asks for again is found too, but not counted here:
  // a fresh run resumed nothing.
  long found_costs() const { return found_costs_; }
  long found_local_starts() const { return found_local_starts_; }

  bool FindCost(const std::string& context, const Eigen::VectorXd& x, MemoCost* out) override;
  void RecordCost(const std::string& context, const Eigen::VectorXd& x,
                  const GainEvaluation& e) override;
  bool FindLocalStart(const std::string& context, const Eigen::VectorXd& start,
                      LocalStartRecord* out) override;
  void RecordLocalStart(const std::string& context, const Eigen::VectorXd& start,
                        const LocalStartRecord& record) override;
  void RecordStage(const std::string& controller, const std::string& event) override;
  // The run's result is written (gains.json): the last line. A fresh tune into the folder may
  // then replace the journal; one that is not finished holds progress only --resume uses.
  void MarkFinished();

 private:
  JournalFile(std::string path, JournalHeader header);
  void Append(const std::string& line, bool sync);
  void Load(const JournalLine& line);

  std::string path_;
  JournalHeader header_;
  int fd_ = -1;
  std::mutex mutex_;
  // By Key(context, x), with whether the record was read from the file (Open) or written now.
  std::unordered_map<std::string, std::pair<MemoCost, bool>> costs_;
  std::unordered_map<std::string, std::pair<LocalStartRecord, bool>> local_starts_;
  long found_costs_ = 0, found_local_starts_ = 0;
};

}  // namespace smctune
