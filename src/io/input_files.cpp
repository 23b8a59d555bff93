// Reading input files safely: only regular files (never blocking on a FIFO or reading a
// device), within a size limit, and remembered so that no command writes over a file it read.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <utility>
#include <vector>

#include "dobibs/core/interrupt.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/input_file.hpp"
#include "schema.hpp"

namespace dobibs {

namespace {

std::mutex g_inputs_mutex;
/// A file read as input: its identity and the inode change time when it was read.
struct InputId {
  dev_t dev;
  ino_t ino;
  struct timespec ctime;
};
std::vector<InputId> g_inputs;  // every file this process read as input (each once)

/// An open descriptor of a regular file (never blocks on a FIFO), or ConfigError naming why not.
int open_regular(const std::string& path, struct stat& st, const std::string& expected) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    if (e == ENOENT) throw ConfigError(path + ": no such file (expected " + expected + ")");
    throw ConfigError(path + ": cannot be read (" + std::strerror(e) + ")");
  }
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    const bool dir = S_ISDIR(st.st_mode);
    ::close(fd);
    if (dir) throw ConfigError(path + ": is a directory, expected " + expected);
    throw ConfigError(path + ": not a regular file (a named pipe, device or socket cannot be " +
                      "read; expected " + expected + ")");
  }
  std::lock_guard<std::mutex> lock(g_inputs_mutex);
  const bool known = std::any_of(g_inputs.begin(), g_inputs.end(), [&](const InputId& f) {
    return f.dev == st.st_dev && f.ino == st.st_ino && f.ctime.tv_sec == st.st_ctim.tv_sec &&
           f.ctime.tv_nsec == st.st_ctim.tv_nsec;
  });
  if (!known) g_inputs.push_back({st.st_dev, st.st_ino, st.st_ctim});
  return fd;
}

constexpr char kBom[] = "\xEF\xBB\xBF";

}  // namespace

std::string byte_limit_text(std::uintmax_t bytes) {
  if (bytes % (std::uintmax_t{1} << 20) == 0) return std::to_string(bytes >> 20) + " MiB";
  if (bytes % (std::uintmax_t{1} << 10) == 0) return std::to_string(bytes >> 10) + " KiB";
  return std::to_string(bytes) + " bytes";
}

InputFile::InputFile(const std::string& path, std::string expected, std::uintmax_t max_bytes)
    : path_(path), expected_(std::move(expected)), max_bytes_(max_bytes) {
  struct stat st {};
  fd_ = open_regular(path, st, expected_);
  size_ = static_cast<std::uintmax_t>(st.st_size);
  if (size_ > max_bytes_) {
    ::close(fd_);
    fd_ = -1;
    throw ConfigError(path + ": file too large: " + std::to_string(size_) +
                      " bytes, the limit is " + byte_limit_text(max_bytes_) + " (" +
                      std::to_string(max_bytes_) + " bytes) for " + expected_);
  }
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

bool InputFile::fill() {
  if (eof_) return false;
  check_interrupt(("reading " + path_).c_str());
  // Keep the unread tail, then append one block.
  buf_.erase(0, pos_);
  pos_ = 0;
  char block[65536];
  ssize_t n;
  do {
    n = ::read(fd_, block, sizeof block);
  } while (n < 0 && errno == EINTR && !interrupt_requested());
  if (n < 0) {
    check_interrupt(("reading " + path_).c_str());
    throw ConfigError(path_ + ": cannot be read (" + std::strerror(errno) + ")");
  }
  if (n == 0) {
    eof_ = true;
  } else {
    read_ += static_cast<std::uintmax_t>(n);
    for (ssize_t i = 0; i < n; ++i)
      digest_ = (digest_ ^ static_cast<unsigned char>(block[i])) * 0x100000001b3ULL;
    // The file may grow while it is read: the limit holds for what is read, not only for the
    // size it had when opened.
    if (read_ > max_bytes_)
      throw ConfigError(path_ + ": file too large: more than " + byte_limit_text(max_bytes_) +
                        " (the limit for " + expected_ + ")");
    buf_.append(block, static_cast<std::size_t>(n));
  }
  // A UTF-8 byte-order mark at the start (written by some editors and spreadsheets) is not
  // content.
  if (!started_ && (eof_ || buf_.size() >= 3)) {
    started_ = true;
    if (buf_.compare(0, 3, kBom) == 0) pos_ = 3;
  }
  return !eof_;
}

bool InputFile::next_line(std::string& line, std::size_t max_line) {
  auto too_long = [&] {
    throw ConfigError(path_ + ":" + std::to_string(line_no_ + 1) + ": line too long: more than " +
                      byte_limit_text(max_line) + " (the limit for a line of " + expected_ + ")");
  };
  while (true) {
    if (started_) {
      const std::size_t nl = buf_.find('\n', pos_);
      if (nl != std::string::npos || eof_) {
        if (nl == std::string::npos && pos_ >= buf_.size()) return false;
        const std::size_t stop = nl == std::string::npos ? buf_.size() : nl;
        if (stop - pos_ > max_line) too_long();
        std::size_t end = stop;
        if (end > pos_ && buf_[end - 1] == '\r') --end;
        line.assign(buf_, pos_, end - pos_);
        pos_ = nl == std::string::npos ? buf_.size() : nl + 1;
        ++line_no_;
        return true;
      }
    }
    if (buf_.size() - pos_ > max_line) too_long();
    fill();
  }
}

void InputFile::rewind() {
  if (::lseek(fd_, 0, SEEK_SET) != 0)
    throw ConfigError(path_ + ": cannot be read twice (" + std::strerror(errno) + ")");
  buf_.clear();
  pos_ = 0;
  line_no_ = 0;
  read_ = 0;
  eof_ = started_ = false;
  digest_ = 0xcbf29ce484222325ULL;
}

std::string InputFile::read_all() {
  while (fill()) {
  }
  std::string rest = buf_.substr(pos_);
  pos_ = buf_.size();
  return rest;
}

std::string read_text_file(const std::string& path) {
  InputFile f(path, "a YAML file", kMaxConfigBytes);
  return f.read_all();
}

void require_regular_file(const std::string& path) {
  struct stat st {};
  ::close(open_regular(path, st, "a regular file"));
}

bool is_input_file(const struct stat& st) {
  std::lock_guard<std::mutex> lock(g_inputs_mutex);
  for (const auto& f : g_inputs)
    if (f.dev == st.st_dev && f.ino == st.st_ino && f.ctime.tv_sec == st.st_ctim.tv_sec &&
        f.ctime.tv_nsec == st.st_ctim.tv_nsec)
      return true;
  return false;
}

std::string visible_text(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    char buf[16];
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c < 0x20 || c == 0x7f) {
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else if (c >= 0xc2 && c <= 0xef) {
      // A two- or three-byte UTF-8 sequence: name the code points that show as nothing or as a
      // plain space (BOM, zero-width spaces and joiners, no-break spaces, word joiner).
      const std::size_t len = c < 0xe0 ? 2 : 3;
      unsigned cp = 0;
      bool ok = i + len <= text.size();
      for (std::size_t k = 1; ok && k < len; ++k)
        ok = (static_cast<unsigned char>(text[i + k]) & 0xc0) == 0x80;
      if (ok) {
        cp = len == 2 ? (c & 0x1fu) << 6 | (static_cast<unsigned char>(text[i + 1]) & 0x3fu)
                      : (c & 0x0fu) << 12 | (static_cast<unsigned char>(text[i + 1]) & 0x3fu) << 6 |
                            (static_cast<unsigned char>(text[i + 2]) & 0x3fu);
      }
      const bool invisible =
          ok && (cp == 0xfeff || cp == 0x00a0 || cp == 0x00ad || (cp >= 0x200b && cp <= 0x200f) ||
                 cp == 0x2060 || cp == 0x202f || (cp >= 0x2028 && cp <= 0x202e));
      if (invisible) {
        std::snprintf(buf, sizeof buf, "\\u{%04X}", cp);
        out += buf;
        i += len - 1;
      } else {
        out += static_cast<char>(c);
      }
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

std::string closest_name(const std::string& got, const std::vector<std::string>& known) {
  std::string best;
  size_t best_d = 3;
  for (const auto& k : known) {
    const size_t d = schema::edit_distance(got, k);
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  return best;
}

}  // namespace dobibs
