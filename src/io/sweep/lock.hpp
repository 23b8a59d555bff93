// Advisory locks of a sweep's output directory (docs/sweep-directory.md, "Locks"): Linux
// open-file-description locks (fcntl F_OFD_SETLK), which conflict between any two open files
// (two processes, or two opens in one process) and which NFS (v3 with lockd, v4) forwards to the
// server, so that they also hold between hosts. Private to src/io.
#pragma once

#include <string>

namespace dobibs::sweeplock {

/// Byte ranges of DIR/sweep.lock, each a lock of its own.
enum class Range : long {
  kMember = 0,   ///< shared by every process working in the directory (sweep, merge)
  kClaim = 1,    ///< exclusive while a process reads or creates sweep.origin
  kSummary = 2,  ///< exclusive while a process writes the set of summary files
};

/// An open lock file. Locks are released when the object is destroyed (or the process ends,
/// however it ends: the kernel drops them).
class LockFile {
 public:
  /// Opens (creating) `path`; a symlink, FIFO or other non-regular file is refused
  /// (ConfigError). Locking that the file system does not support makes every lock call below
  /// return kUnsupported instead of failing.
  explicit LockFile(const std::string& path);
  ~LockFile();
  LockFile(const LockFile&) = delete;
  LockFile& operator=(const LockFile&) = delete;

  enum class Result { kLocked, kBusy, kUnsupported };
  /// Take the range shared or exclusive; `wait`: block until it is free.
  Result lock(Range r, bool exclusive, bool wait);
  /// Lock the whole file exclusively without waiting (a journal).
  Result lock_all_exclusive();
  void unlock(Range r);
  /// Why locking is unsupported (errno text), empty when it works.
  const std::string& unsupported_reason() const { return unsupported_; }
  int fd() const { return fd_; }
  const std::string& path() const { return path_; }

 private:
  Result set(long start, long len, short type, bool wait);
  std::string path_;
  int fd_ = -1;
  std::string unsupported_;
};

}  // namespace dobibs::sweeplock
