#include "lock.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "dobibs/io/config.hpp"

namespace dobibs::sweeplock {

LockFile::LockFile(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const int err = errno;
    if (err == ELOOP)
      throw ConfigError("cannot write " + path +
                        ": the path is a symbolic link; refusing to use it as the lock file");
    throw ConfigError("cannot open the lock file " + path + ": " + std::strerror(err));
  }
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode) || is_input_file(st)) {
    ::close(fd_);
    fd_ = -1;
    throw ConfigError("cannot write " + path +
                      ": not a regular file (a named pipe, device or socket), or a file the "
                      "command read as input; refusing to use it as the lock file");
  }
}

LockFile::~LockFile() {
  if (fd_ >= 0) ::close(fd_);
}

LockFile::Result LockFile::set(long start, long len, short type, bool wait) {
  if (!unsupported_.empty()) return Result::kUnsupported;
  struct flock fl {};
  fl.l_type = type;
  fl.l_whence = SEEK_SET;
  fl.l_start = start;
  fl.l_len = len;
  fl.l_pid = 0;  // required by F_OFD_*
  while (::fcntl(fd_, wait ? F_OFD_SETLKW : F_OFD_SETLK, &fl) != 0) {
    const int err = errno;
    if (err == EINTR) continue;
    if (err == EAGAIN || err == EACCES) return Result::kBusy;
    // ENOLCK (NFS without a lock manager), ENOSYS / EOPNOTSUPP (Lustre without -o flock),
    // EINVAL (a kernel without OFD locks): locks are not available here.
    unsupported_ = std::strerror(err);
    return Result::kUnsupported;
  }
  return Result::kLocked;
}

LockFile::Result LockFile::lock(Range r, bool exclusive, bool wait) {
  return set(static_cast<long>(r), 1, exclusive ? F_WRLCK : F_RDLCK, wait);
}

LockFile::Result LockFile::lock_all_exclusive() { return set(0, 0, F_WRLCK, false); }

void LockFile::unlock(Range r) {
  if (unsupported_.empty()) set(static_cast<long>(r), 1, F_UNLCK, false);
}

}  // namespace dobibs::sweeplock
