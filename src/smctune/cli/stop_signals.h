#pragma once
// The signals that stop a tuning or a seed study cleanly: SIGINT (Ctrl-C), SIGTERM (kill,
// systemd, Slurm, Kubernetes) and SIGHUP (a closed terminal). Each sets one flag that the
// searches poll between simulations; the command then writes the best gains so far and the
// report of what finished, and exits with kExitInterrupted (130), resumable. A second stop
// signal ends the process at once (every output file is written atomically, and the journal
// resumes it).

#include <atomic>
#include <csignal>

namespace smctune {

// The flag the handlers set (cleared by StopSignals' constructor).
std::atomic<bool>& StopRequested();

// Installs the handlers for its lifetime and restores the previous ones after.
class StopSignals {
 public:
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  void (*previous_[3])(int) = {};
};

}  // namespace smctune
