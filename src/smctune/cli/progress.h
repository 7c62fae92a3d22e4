#pragma once
// Progress of a tuning on stderr: one line updated in place on a terminal, plain lines every
// 10 s otherwise or when several tunings share the stream.

#include <chrono>
#include <iosfwd>
#include <mutex>
#include <string>

#include "smctune/tuning/tune.h"

namespace smctune {

class Progress final : public TuningObserver {
 public:
  // `plant` prefixes every line; `quiet` prints nothing. With `shared` (tunings running at
  // once on one stream), every line is written under that lock and none in place.
  Progress(std::ostream& err, std::string plant, bool quiet, std::mutex* shared = nullptr);
  void OnStageStart(const std::string& controller, TuningStage stage, const std::string& method,
                    long budget) override;
  void OnEvaluation(long evaluations, double best_cost) override;
  void OnStageEnd() override;
  // A step of `smctune report` (ReportProgress): "PLANT report (STEP): done/total UNIT", a line at
  // each step's start and then as OnEvaluation prints them.
  void OnReportStep(const std::string& step, int done, int total);
  // Any other long step: "STAGE: done/total UNIT", a line as it starts and then as OnEvaluation
  // prints them.
  void OnStep(const std::string& stage, const char* unit, long done, long total);

 private:
  using Clock = std::chrono::steady_clock;
  std::ostream& err_;
  std::string plant_;
  bool quiet_;
  std::mutex* shared_;
  bool in_place_;
  std::string stage_;
  const char* unit_ = "evaluations";  // what the counts count
  long budget_ = 0;
  Clock::time_point start_, last_;
  long stage_first_ = -1;  // the evaluation count before the stage's first evaluation
};

}  // namespace smctune
