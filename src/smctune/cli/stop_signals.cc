#include "smctune/cli/stop_signals.h"

namespace smctune {
namespace {

constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP};
std::atomic<bool> g_stop{false};
// Which of kStopSignals the process was started to ignore (they stay ignored).
volatile std::sig_atomic_t g_ignored[3] = {0, 0, 0};

// The first stop signal sets the flag and gives every stop signal its default action back, so
// that a second one ends the process at once, while the first still winds down (signal() is
// async-signal-safe in POSIX).
extern "C" void OnStopSignal(int) {
  g_stop = true;
  for (int i = 0; i < 3; ++i) {
    if (!g_ignored[i]) std::signal(kStopSignals[i], SIG_DFL);
  }
}

}  // namespace

std::atomic<bool>& StopRequested() { return g_stop; }

static_assert(std::atomic<bool>::is_always_lock_free, "the handler's store must be signal-safe");

StopSignals::StopSignals() {
  g_stop = false;
  for (int i = 0; i < 3; ++i) {
    previous_[i] = std::signal(kStopSignals[i], OnStopSignal);
    // A signal the process was started to ignore (nohup: SIGHUP; a background job: SIGINT)
    // stays ignored.
    g_ignored[i] = previous_[i] == SIG_IGN;
    if (g_ignored[i]) std::signal(kStopSignals[i], SIG_IGN);
  }
}

StopSignals::~StopSignals() {
  for (int i = 0; i < 3; ++i) std::signal(kStopSignals[i], previous_[i]);
}

}  // namespace smctune
