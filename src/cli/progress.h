#pragma once
// Progress of a tuning on stderr: one line updated in place on a terminal, plain lines every
// 10 s otherwise.

#include <chrono>
#include <iosfwd>
#include <string>

#include "smctune/tuning/tune.h"

namespace smctune {

class Progress final : public TuningObserver {
 public:
  // `plant` prefixes every line; `quiet` prints nothing.
  Progress(std::ostream& err, std::string plant, bool quiet);
  void OnStageStart(const std::string& controller, TuningStage stage, const std::string& method,
                    long budget) override;
  void OnEvaluation(long evaluations, double best_cost) override;
  void OnStageEnd() override;

 private:
  using Clock = std::chrono::steady_clock;
  std::ostream& err_;
  std::string plant_;
  bool quiet_, tty_;
  std::string stage_;
  long budget_ = 0;
  Clock::time_point start_, last_;
};

}  // namespace smctune
