#pragma once
// ParallelFor: the one parallel loop of smctune (members of an objective evaluation, report
// simulations, adversarial checks), on a process-wide pool of persistent worker threads.

#include <functional>

namespace smctune {

// Runs fn(i) for every i in [0, n) on up to `threads` threads (the caller is one of them) and
// returns when all have finished. Indices are handed out one at a time from a shared counter,
// so a thread that finishes a cheap member takes the next one (members of unequal cost balance
// themselves). Workers are created once, on first use, and reused; no thread is created per call.
// Calls from several threads at once run at once: each caller works on its own loop, and a
// free worker joins the oldest loop that still has indices (each loop has at most threads - 1
// helpers), so one loop's last member no longer leaves a core idle while another has work.
// A ParallelFor called from inside fn runs its loop on the calling thread (no nested pools).
// If fn throws, the first exception is rethrown here after every started call has returned.
void ParallelFor(int n, int threads, const std::function<void(int)>& fn);

}  // namespace smctune
