#include "journal.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "dobibs/core/random.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/config.hpp"

namespace dobibs::journal {

namespace fs = std::filesystem;

std::string directory(const std::string& sweep_dir) {
  return (fs::path(sweep_dir) / "journal").string();
}

std::string path(const std::string& sweep_dir, const Shard& shard) {
  return (fs::path(directory(sweep_dir)) /
          (std::to_string(shard.k) + "-of-" + std::to_string(shard.n) + ".journal"))
      .string();
}

std::string escape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    switch (c) {
      case '\\':
        out += "\\\\";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string unescape(std::string_view s) {
  if (s.find('\\') == std::string_view::npos) return std::string(s);
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '\\' || i + 1 == s.size()) {
      out += s[i];
      continue;
    }
    const char n = s[++i];
    out += n == 't' ? '\t' : n == 'n' ? '\n' : n == 'r' ? '\r' : n;
  }
  return out;
}

namespace {

std::string hex16(std::uint64_t v) {
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

}  // namespace

std::string encode(char kind, const std::vector<std::string>& fields) {
  std::string line(1, kind);
  for (const auto& f : fields) {
    line += '\t';
    line += escape(f);
  }
  const std::uint64_t sum = fnv1a(line);
  line += '\t';
  line += hex16(sum);
  line += '\n';
  return line;
}

bool decode(std::string_view line, char& kind, std::vector<std::string>& fields, std::string& why) {
  const auto tab = line.rfind('\t');
  if (line.size() < 2 || tab == std::string_view::npos || tab < 1 || line[1] != '\t') {
    fields.clear();
    why = "not a journal entry (no kind and checksum)";
    return false;
  }
  const std::string_view body = line.substr(0, tab), sum = line.substr(tab + 1);
  if (sum != hex16(fnv1a(body))) {
    fields.clear();
    why = "checksum mismatch (damaged or edited)";
    return false;
  }
  kind = line[0];
  std::size_t at = 2, k = 0;
  while (at <= body.size()) {
    const auto next = body.find('\t', at);
    const std::size_t end = next == std::string_view::npos ? body.size() : next;
    // Reuse the caller's strings (a scan decodes millions of lines with one vector).
    if (k == fields.size()) fields.emplace_back();
    fields[k++] = unescape(body.substr(at, end - at));
    if (next == std::string_view::npos) break;
    at = next + 1;
  }
  fields.resize(k);
  return true;
}

std::vector<std::string> session_fields(const Session& s) {
  std::string names;
  for (const auto& f : s.fields) names += (names.empty() ? "" : ",") + f;
  return {"format=" + std::to_string(kFormatVersion),
          "code_version=" + s.code_version,
          "sweep=" + s.sweep,
          "shard=" + s.shard,
          "pid=" + std::to_string(s.pid),
          "host=" + s.host,
          "started=" + s.started,
          "fields=" + names};
}

bool parse_session(const std::vector<std::string>& fields, Session& out, std::string& why) {
  out = Session{};
  bool format_ok = false;
  for (const auto& f : fields) {
    const auto eq = f.find('=');
    if (eq == std::string::npos) continue;
    const std::string k = f.substr(0, eq), v = f.substr(eq + 1);
    if (k == "format") format_ok = v == std::to_string(kFormatVersion);
    if (k == "code_version") out.code_version = v;
    if (k == "sweep") out.sweep = v;
    if (k == "shard") out.shard = v;
    if (k == "host") out.host = v;
    if (k == "started") out.started = v;
    if (k == "pid") out.pid = std::strtol(v.c_str(), nullptr, 10);
    if (k == "fields") {
      std::size_t at = 0;
      while (at <= v.size() && !v.empty()) {
        const auto c = v.find(',', at);
        out.fields.push_back(v.substr(at, c == std::string::npos ? std::string::npos : c - at));
        if (c == std::string::npos) break;
        at = c + 1;
      }
    }
  }
  if (!format_ok) why = "a session of another journal format";
  return format_ok;
}

namespace {

/// The last session header of a journal (to name the process holding it), or "".
std::string last_session_text(const std::string& file) {
  std::string who;
  try {
    scan(
        file,
        [&](const ScannedLine& l) {
          char kind = 0;
          std::vector<std::string> f;
          std::string why;
          Session s;
          if (l.complete && decode(l.text, kind, f, why) && kind == 'S' && parse_session(f, s, why))
            who = "pid " + std::to_string(s.pid) + " on host " + s.host + ", started " + s.started;
        },
        [](const std::string&) {});
  } catch (const std::exception&) {
  }
  return who;
}

}  // namespace

Writer::Writer(const std::string& sweep_dir, const Shard& shard, const Session& session,
               std::string* lock_note)
    : path_(path(sweep_dir, shard)) {
  const fs::path dir = directory(sweep_dir);
  std::error_code ec;
  const auto st = fs::symlink_status(dir, ec);
  if (!fs::exists(st)) {
    fs::create_directories(dir, ec);
    if (ec) output_fail(path_, "cannot create directory " + dir.string() + ": " + ec.message());
  } else if (!fs::is_directory(st)) {
    throw ConfigError("cannot write " + dir.string() + ": expected a directory");
  }
  file_ = std::make_unique<sweeplock::LockFile>(path_);
  switch (file_->lock_all_exclusive()) {
    case sweeplock::LockFile::Result::kLocked:
      break;
    case sweeplock::LockFile::Result::kBusy: {
      const std::string who = last_session_text(path_);
      throw ConfigError(path_ + ": shard " + session.shard +
                        " of this sweep is being run by another process" +
                        (who.empty() ? "" : " (" + who + ")") +
                        "; wait for it to end (or stop it), then run the command again");
    }
    case sweeplock::LockFile::Result::kUnsupported:
      if (lock_note)
        *lock_note = "warning: " + path_ + ": the file system does not support locks (" +
                     file_->unsupported_reason() +
                     "): two processes running the same shard are not detected";
      break;
  }
  const int fd = file_->fd();
  struct stat st2 {};
  if (::fstat(fd, &st2) != 0) output_fail(path_, std::strerror(errno));
  off_t size = st2.st_size;
  if (size > 0) {
    // The file must be a journal; its end must be a complete line (cut a torn one back).
    char head[kMagic.size() + 1] = {};
    if (::pread(fd, head, sizeof head, 0) != static_cast<ssize_t>(sizeof head) ||
        std::string_view(head, kMagic.size()) != kMagic || head[kMagic.size()] != '\n')
      throw ConfigError(path_ + ": not a sweep journal (its first line is not '" +
                        std::string(kMagic) + "'); refusing to append to it");
    off_t end = size;
    char buf[4096];
    while (end > 0) {
      const off_t from = std::max<off_t>(0, end - static_cast<off_t>(sizeof buf));
      const ssize_t n = ::pread(fd, buf, static_cast<size_t>(end - from), from);
      if (n <= 0) output_fail(path_, "cannot read its end: " + std::string(std::strerror(errno)));
      const char* nl = static_cast<const char*>(memrchr(buf, '\n', static_cast<size_t>(n)));
      if (nl) {
        end = from + (nl - buf) + 1;
        break;
      }
      end = from;
    }
    if (end < size) {
      if (::ftruncate(fd, end) != 0)
        output_fail(path_,
                    "cannot cut back a torn last line: " + std::string(std::strerror(errno)));
      repaired_ = static_cast<long>(size - end);
      size = end;
    }
  }
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || ::fcntl(fd, F_SETFL, (flags | O_APPEND) & ~O_NONBLOCK) != 0)
    output_fail(path_, "cannot open for appending: " + std::string(std::strerror(errno)));
  std::string first;
  if (size == 0) first = std::string(kMagic) + "\n";
  first += encode('S', session_fields(session));
  write_all(first);
}

Writer::~Writer() = default;

void Writer::write_all(const std::string& data) {
  const char* p = data.data();
  std::size_t left = data.size();
  while (left > 0) {
    const ssize_t n = ::write(file_->fd(), p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      output_fail(path_, std::strerror(errno));
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

void Writer::append(const std::string& line) {
  std::lock_guard<std::mutex> lk(mutex_);
  write_all(line);
}

void Writer::finish(const std::vector<std::string>& end_fields) {
  std::lock_guard<std::mutex> lk(mutex_);
  write_all(encode('E', end_fields));
  if (::fdatasync(file_->fd()) != 0 && errno != EINVAL && errno != EROFS)
    output_fail(path_, std::strerror(errno));
}

std::vector<std::string> files(const std::string& sweep_dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(directory(sweep_dir), ec)) {
    const std::string n = e.path().filename().string();
    if (n.empty() || n[0] == '.' || e.path().extension() != ".journal") continue;
    out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

void scan(const std::string& file, const std::function<void(const ScannedLine&)>& line,
          const std::function<void(const std::string& why)>& bad_file) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    bad_file(std::string("cannot be opened: ") + std::strerror(errno));
    return;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    bad_file("not a regular file");
    return;
  }
  constexpr std::size_t kPiece = std::size_t{1} << 20;
  std::vector<char> buf(kPiece);
  std::string carry;  // a line that continues into the next piece
  std::uint64_t carry_offset = 0, offset = 0;
  long number = 0;
  bool magic_checked = false, bad = false;
  auto deliver = [&](std::string_view text, std::uint64_t at, bool complete) {
    ++number;
    if (!magic_checked) {
      magic_checked = true;
      if (text != kMagic || !complete) {
        bad = true;
        bad_file("not a sweep journal (its first line is not '" + std::string(kMagic) + "')");
      }
      return;
    }
    line({at, text, number, complete});
  };
  while (!bad) {
    const ssize_t n = ::read(fd, buf.data(), buf.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      throw ConfigError(file + ": cannot be read: " + std::strerror(err));
    }
    if (n == 0) break;
    std::size_t start = 0;
    const auto size = static_cast<std::size_t>(n);
    while (!bad && start < size) {
      const char* nl =
          static_cast<const char*>(std::memchr(buf.data() + start, '\n', size - start));
      if (!nl) {
        if (carry.empty()) carry_offset = offset + start;
        carry.append(buf.data() + start, size - start);
        break;
      }
      const std::size_t end = static_cast<std::size_t>(nl - buf.data());
      if (!carry.empty()) {
        carry.append(buf.data() + start, end - start);
        deliver(carry, carry_offset, true);
        carry.clear();
      } else {
        deliver(std::string_view(buf.data() + start, end - start), offset + start, true);
      }
      start = end + 1;
    }
    offset += size;
  }
  ::close(fd);
  if (!bad && !carry.empty()) deliver(carry, carry_offset, false);
  if (!bad && !magic_checked && st.st_size == 0) bad_file("empty file");
}

}  // namespace dobibs::journal
