// Reading input files safely: only regular files (never blocking on a FIFO or reading a
// device), within a size limit, and remembered so that no command writes over a file it read.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <mutex>
#include <utility>
#include <vector>

#include "dobibs/io/config.hpp"

namespace dobibs {

namespace {

constexpr std::uintmax_t kMaxConfigBytes = 1 << 20;  // a config, base, section or sweep file

std::mutex g_inputs_mutex;
/// A file read as input: its identity and the inode change time when it was read.
struct InputId {
  dev_t dev;
  ino_t ino;
  struct timespec ctime;
};
std::vector<InputId> g_inputs;  // every file this process read as input

/// An open descriptor of a regular file (never blocks on a FIFO), or ConfigError naming why not.
int open_regular(const std::string& path, struct stat& st) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    if (e == ENOENT) throw ConfigError(path + ": no such file");
    throw ConfigError(path + ": cannot be read (" + std::strerror(e) + ")");
  }
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    const bool dir = S_ISDIR(st.st_mode);
    ::close(fd);
    if (dir) throw ConfigError(path + ": is a directory, expected a YAML file");
    throw ConfigError(path +
                      ": not a regular file (a named pipe, device or socket cannot be read)");
  }
  std::lock_guard<std::mutex> lock(g_inputs_mutex);
  g_inputs.push_back({st.st_dev, st.st_ino, st.st_ctim});
  return fd;
}

std::string read_file_impl(const std::string& path) {
  struct stat st {};
  const int fd = open_regular(path, st);
  if (static_cast<std::uintmax_t>(st.st_size) > kMaxConfigBytes) {
    ::close(fd);
    throw ConfigError(path + ": file too large: " + std::to_string(st.st_size) +
                      " bytes, the limit is 1 MiB (" + std::to_string(kMaxConfigBytes) + " bytes)");
  }
  std::string text;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int e = errno;
      ::close(fd);
      throw ConfigError(path + ": cannot be read (" + std::strerror(e) + ")");
    }
    if (n == 0) break;
    text.append(buf, static_cast<size_t>(n));
    if (text.size() > kMaxConfigBytes) {
      ::close(fd);
      throw ConfigError(path + ": file too large: more than 1 MiB (the limit)");
    }
  }
  ::close(fd);
  return text;
}

}  // namespace

std::string read_text_file(const std::string& path) { return read_file_impl(path); }

void require_regular_file(const std::string& path) {
  struct stat st {};
  ::close(open_regular(path, st));
}

bool is_input_file(const struct stat& st) {
  std::lock_guard<std::mutex> lock(g_inputs_mutex);
  for (const auto& f : g_inputs)
    if (f.dev == st.st_dev && f.ino == st.st_ino && f.ctime.tv_sec == st.st_ctim.tv_sec &&
        f.ctime.tv_nsec == st.st_ctim.tv_nsec)
      return true;
  return false;
}

}  // namespace dobibs
