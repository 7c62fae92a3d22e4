#pragma once
// Child processes (gnuplot for the figures, the C++ compiler for native plant files): the only
// unit that forks.

#include <string>
#include <vector>

namespace smctune {

// Runs args[0] (searched in PATH) with args in `dir` ("": here), its stdout and stderr into
// *output; returns the wait status (0: exited with 0; -1: could not start). No shell is involved,
// so arguments need no quoting. The child gets SIGKILL when the thread that started it dies
// (PR_SET_PDEATHSIG; that thread waits for it, so this means smctune was killed): a killed run
// leaves no child behind that would write its temporary after the next run has cleaned the
// folder (seen in the kill test under load).
int RunProcess(const std::string& dir, const std::vector<std::string>& args, std::string* output);

}  // namespace smctune
