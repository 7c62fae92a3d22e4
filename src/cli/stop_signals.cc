#include "smctune/cli/stop_signals.h"

namespace smctune {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnStopSignal(int) { g_stop = true; }

}  // namespace

std::atomic<bool>& StopRequested() { return g_stop; }

StopSignals::StopSignals() {
  g_stop = false;
  for (int i = 0; i < 3; ++i) previous_[i] = std::signal(kSignals[i], OnStopSignal);
}

StopSignals::~StopSignals() {
  for (int i = 0; i < 3; ++i) std::signal(kSignals[i], previous_[i]);
}

void StopSignals::Default() {
  for (const int s : kSignals) std::signal(s, SIG_DFL);
}

}  // namespace smctune
