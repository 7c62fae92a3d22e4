#include "smctune/core/atomic_file.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <thread>

namespace smctune {
namespace {

constexpr const char* kTemporaryMark = ".tmp.";

std::string ErrnoText() { return std::strerror(errno); }

// Fault injection for the kill test (tests/cli/kill_test.cc): SMCTUNE_TEST_WRITE_PAUSE_S = s
// pauses s seconds after the first half of every file, so that a SIGKILL lands mid-write often
// enough to show that a reader never sees the half (it is in the temporary, not the target).
double WritePause() {
  static const double pause = [] {
    const char* text = std::getenv("SMCTUNE_TEST_WRITE_PAUSE_S");
    const double s = text != nullptr ? std::strtod(text, nullptr) : 0.0;
    return s > 0 && s < 10 ? s : 0.0;
  }();
  return pause;
}

// Writes all of `content` to `fd` and flushes it to disk; false on failure (errno set).
bool WriteAllAndSync(int fd, const std::string& content) {
  const char* p = content.data();
  std::size_t left = content.size();
  if (WritePause() > 0 && left > 1) {
    const ssize_t n = ::write(fd, p, left / 2);
    if (n <= 0) return false;
    p += n;
    left -= static_cast<std::size_t>(n);
    std::this_thread::sleep_for(std::chrono::duration<double>(WritePause()));
  }
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return ::fsync(fd) == 0;
}

}  // namespace

void WriteFileAtomically(const std::string& path, const std::string& content) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) {
    fs::create_directories(target.parent_path(), ec);
    if (ec) {
      throw std::runtime_error("cannot create folder " + target.parent_path().string() + ": " +
                               ec.message());
    }
  }
  const fs::path temporary = target.parent_path() / ("." + target.filename().string() +
                                                     kTemporaryMark + std::to_string(::getpid()));
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write " + temporary.string() + ": " + ErrnoText());
  const bool written = WriteAllAndSync(fd, content);
  const std::string why = written ? "" : ErrnoText();
  if (::close(fd) != 0 || !written) {
    fs::remove(temporary, ec);
    throw std::runtime_error("cannot write " + temporary.string() + ": " + why);
  }
  fs::rename(temporary, target, ec);
  if (ec) {
    fs::remove(temporary, ec);
    throw std::runtime_error("cannot rename " + temporary.string() + " to " + path);
  }
}

bool IsTemporaryFileName(const std::string& filename) {
  const auto mark = filename.rfind(kTemporaryMark);
  if (filename.empty() || filename[0] != '.' || mark == std::string::npos || mark == 0) return false;
  const std::string pid = filename.substr(mark + std::strlen(kTemporaryMark));
  return !pid.empty() && pid.find_first_not_of("0123456789") == std::string::npos;
}

FolderLock::FolderLock(const std::string& dir) : dir_(dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create folder " + dir + ": " + ec.message());
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot open folder " + dir + ": " + ErrnoText());
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    ::close(fd);
    if (error == EWOULDBLOCK) return;  // held by another process
    throw std::runtime_error("cannot lock folder " + dir + ": " + std::strerror(error));
  }
  fd_ = fd;
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the last descriptor releases the flock
}

FolderLock::FolderLock(FolderLock&& other) noexcept : dir_(std::move(other.dir_)), fd_(other.fd_) {
  other.fd_ = -1;
}

int FolderLock::RemoveStaleTemporaries() const {
  namespace fs = std::filesystem;
  if (!held()) return 0;
  int removed = 0;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir_, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    if (it->is_regular_file(ec) && IsTemporaryFileName(it->path().filename().string())) {
      removed += fs::remove(it->path(), ec) ? 1 : 0;
    }
  }
  return removed;
}

}  // namespace smctune
