#pragma once
// Output files are written atomically: the content goes to a temporary file in the same folder,
// which is then renamed over the target, so a reader never sees a half-written file.

#include <string>

namespace smctune {

// Creates the parent folders as needed. Throws std::runtime_error naming the path on I/O failure.
void WriteFileAtomically(const std::string& path, const std::string& content);

}  // namespace smctune
