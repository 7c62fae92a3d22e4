#include "smctune/cli/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ostream>

namespace smctune {

Progress::Progress(std::ostream& err, std::string plant, bool quiet, std::mutex* shared)
    : err_(err),
      plant_(std::move(plant)),
      quiet_(quiet),
      shared_(shared),
      in_place_(shared == nullptr && isatty(STDERR_FILENO)) {}

void Progress::OnStageStart(const std::string& controller, TuningStage stage,
                            const std::string& method, long budget) {
  const char* kind = " global (";
  switch (stage) {
    case TuningStage::kGlobal: break;
    case TuningStage::kLocal: kind = " local ("; break;
    case TuningStage::kPareto: kind = " Pareto sweep ("; break;
    case TuningStage::kAdversarial: kind = "adversarial check ("; break;
  }
  stage_ = plant_ + " " + controller + kind + method + ")";
  unit_ = stage == TuningStage::kAdversarial ? "searches" : "evaluations";
  budget_ = budget;
  stage_first_ = -1;
  start_ = Clock::now();
  last_ = start_ - std::chrono::hours(1);
}

void Progress::OnEvaluation(long done, double best) {
  if (quiet_) return;
  if (stage_first_ < 0) stage_first_ = done - 1;  // the counts run on across stages
  const auto now = Clock::now();
  if (now - last_ < (in_place_ ? std::chrono::milliseconds(200) : std::chrono::seconds(10))) return;
  last_ = now;
  budget_ = std::max(budget_, done);  // steps shrunk beside failed runs may pass the bound
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const long in_stage = done - stage_first_;
  const double eta = in_stage > 0 && budget_ > done ? elapsed / in_stage * (budget_ - done) : 0;
  char cost[64] = "";
  if (std::isfinite(best)) std::snprintf(cost, sizeof(cost), ", best cost %.6g", best);
  char eta_text[64] = "";  // none before the stage's first part has finished
  if (in_stage > 0) std::snprintf(eta_text, sizeof(eta_text), ", ETA %.0f s", eta);
  char line[512];
  std::snprintf(line, sizeof(line), "%s: %ld/%ld %s%s, %.0f s%s", stage_.c_str(), done, budget_,
                unit_, cost, elapsed, eta_text);
  std::unique_lock<std::mutex> lock;
  if (shared_ != nullptr) lock = std::unique_lock<std::mutex>(*shared_);
  if (in_place_) {
    err_ << "\r" << line << "\033[K" << std::flush;
  } else {
    err_ << line << "\n" << std::flush;
  }
}

void Progress::OnStageEnd() {
  if (!quiet_ && in_place_) err_ << "\n";
}

void Progress::OnReportStep(const std::string& step, int done, int total) {
  OnStep(plant_ + " report (" + step + ")",
         step == "figures"                                               ? "figures"
         : step == "held-out members" || step == "adversarial cases" ? "gain sets"
                                                                       : "steps",
         done, total);
}

void Progress::OnStep(const std::string& stage, const char* unit, long done, long total) {
  if (stage != stage_) {
    if (!stage_.empty()) OnStageEnd();
    stage_ = stage;
    unit_ = unit;
    budget_ = total;
    stage_first_ = done;  // counts start at this step
    start_ = Clock::now();
    last_ = start_ - std::chrono::hours(1);
  }
  OnEvaluation(done, std::nan(""));
}

}  // namespace smctune
