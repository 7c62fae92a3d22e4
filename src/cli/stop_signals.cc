#include "smctune/cli/stop_signals.h"

namespace smctune {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnStopSignal(int) { g_stop = true; }

}  // namespace

std::atomic<bool>& StopRequested() { return g_stop; }

static_assert(std::atomic<bool>::is_always_lock_free, "the handler's store must be signal-safe");

StopSignals::StopSignals() {
  g_stop = false;
  for (int i = 0; i < 3; ++i) {
    previous_[i] = std::signal(kSignals[i], OnStopSignal);
    // A signal the process was started to ignore (nohup: SIGHUP; a background job: SIGINT)
    // stays ignored.
    if (previous_[i] == SIG_IGN) std::signal(kSignals[i], SIG_IGN);
  }
}

StopSignals::~StopSignals() {
  for (int i = 0; i < 3; ++i) std::signal(kSignals[i], previous_[i]);
}

void StopSignals::Default() {
  for (const int s : kSignals) std::signal(s, SIG_DFL);
}

}  // namespace smctune
