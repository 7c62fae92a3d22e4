#pragma once
// Output files are written atomically: the content goes to a temporary file in the same folder,
// is flushed to disk, and is then renamed over the target, so a reader never sees a half-written
// file, even after the writer was killed. Output folders are locked while a run writes them.

#include <string>

namespace smctune {

// Creates the parent folders as needed. Throws std::runtime_error naming the path on I/O failure.
void WriteFileAtomically(const std::string& path, const std::string& content);

// True for the name of WriteFileAtomically's temporary files (".NAME.tmp.PID").
bool IsTemporaryFileName(const std::string& filename);

// An exclusive lock on an output folder (flock on the folder itself, so no lock file is left
// behind), held while the object lives. The kernel releases it when the process ends, however
// it ends (SIGKILL included), so a killed run never leaves a stale lock.
class FolderLock {
 public:
  // Creates the folder if needed and tries to lock it without waiting. Throws std::runtime_error
  // on I/O failure; held() is false when another process holds the lock.
  explicit FolderLock(const std::string& dir);
  ~FolderLock();
  FolderLock(FolderLock&& other) noexcept;
  FolderLock& operator=(FolderLock&&) = delete;
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

  bool held() const { return fd_ >= 0; }
  // With the lock held: removes the temporary files a killed run left in the folder and its
  // subfolders (no live writer can own them). Returns how many were removed.
  int RemoveStaleTemporaries() const;

 private:
  std::string dir_;
  int fd_ = -1;
};

}  // namespace smctune
