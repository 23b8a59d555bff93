// Atomic output files (see atomic_file.hpp).
#include "dobibs/io/atomic_file.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <climits>
#include <system_error>

#include "dobibs/core/interrupt.hpp"
#include "dobibs/io/config.hpp"

namespace dobibs {

namespace fs = std::filesystem;

void output_fail(const std::string& path, const std::string& reason) {
  throw OutputError("cannot write " + path + ": " + reason);
}

namespace {

// Distinguishes temporary names of concurrent writers within one process; the pid separates
// processes.
std::atomic<unsigned long> g_temp_counter{0};

// Bad output paths are bad input (exit 2): nothing was done yet, nothing is touched.
[[noreturn]] void refuse(const std::string& path, const std::string& reason) {
  throw ConfigError("cannot write " + path + ": " + reason);
}

// An existing output is replaced only when it is a regular file that this process did not read
// as an input: never a symlink (however it was reached), FIFO, device, directory or socket.
void check_replaceable(const std::string& path, const fs::path& final_path) {
  struct stat st {};
  if (::lstat(final_path.c_str(), &st) != 0) return;  // a new path
  if (S_ISLNK(st.st_mode))
    refuse(path, "the path is a symbolic link; refusing to replace it (give the file itself)");
  if (S_ISDIR(st.st_mode)) refuse(path, "the path is a directory");
  if (!S_ISREG(st.st_mode))
    refuse(path, "not a regular file (a named pipe, device or socket); refusing to replace it");
  if (is_input_file(st))
    refuse(path, "this is a file the command read as input; refusing to overwrite it");
}

// Paths of one output: the final name, and the directory its temporary siblings go in.
struct OutputPath {
  fs::path final_path;
  fs::path dir;  // empty for a bare file name (the current directory)
  std::string name;
};

// Validate the path and create missing parent directories.
OutputPath prepare_output(const std::string& path) {
  if (path.empty()) refuse("\"\"", "empty output path");
  OutputPath out;
  out.final_path = fs::path(path);
  out.name = out.final_path.filename().string();
  if (out.name.empty() || out.name == "." || out.name == "..")
    output_fail(path, "the path does not name a file");
  out.dir = out.final_path.parent_path();
  // The temporary sibling ".NAME.tmp.PID.N" must fit in NAME_MAX: check before creating any
  // directory, so that a name that cannot work leaves nothing behind.
  constexpr std::size_t kTempSuffix = 1 + 5 + 10 + 1 + 20;  // ".", ".tmp.", pid, ".", counter
  if (out.name.size() + kTempSuffix > NAME_MAX)
    refuse(path, "file name too long (" + std::to_string(out.name.size()) + " bytes; at most " +
                     std::to_string(NAME_MAX - kTempSuffix) + ")");
  for (const auto& part : out.dir)
    if (part.native().size() > NAME_MAX)
      refuse(path, "a directory name is too long (" + std::to_string(part.native().size()) +
                       " bytes; at most " + std::to_string(NAME_MAX) + ")");
  check_replaceable(path, out.final_path);

  std::error_code ec;
  if (!out.dir.empty()) {
    const auto st = fs::status(out.dir, ec);
    if (fs::exists(st)) {
      if (!fs::is_directory(st)) output_fail(path, out.dir.string() + " is not a directory");
    } else {
      fs::create_directories(out.dir, ec);
      if (ec)
        output_fail(path, "cannot create directory " + out.dir.string() + ": " + ec.message());
    }
  }
  if (fs::is_directory(out.final_path, ec)) output_fail(path, "the path is a directory");
  return out;
}

void remove_quietly(const fs::path& p) {
  std::error_code ec;
  fs::remove(p, ec);
}

// A new temporary file next to the final path, open for writing.
struct TempFile {
  fs::path path;
  std::FILE* stream;
};

// Create the temporary file exclusively ("x"): a name collision fails instead of sharing a file,
// and errno tells an unwritable directory from other failures.
TempFile create_temp(const std::string& path, const OutputPath& out) {
  const std::string temp_name = "." + out.name + ".tmp." + std::to_string(::getpid()) + "." +
                                std::to_string(g_temp_counter.fetch_add(1));
  const fs::path temp = out.dir / temp_name;
  std::FILE* f = std::fopen(temp.c_str(), "wbx");
  if (f == nullptr) {
    const int err = errno;
    const std::string msg = std::generic_category().message(err);
    // The directory exists (prepare_output made sure), so ENOENT too means that nothing can be
    // created in it (e.g. /proc).
    if (err == EACCES || err == EPERM || err == EROFS || err == ENOENT)
      output_fail(path, "directory is not writable (" + msg + ")");
    output_fail(path, "cannot create temporary file " + temp.string() + " (" + msg + ")");
  }
  return {temp, f};
}

void commit_temp(const std::string& path, const fs::path& temp, const OutputPath& out) {
  try {
    check_replaceable(path, out.final_path);  // again: the path may have changed meanwhile
  } catch (...) {
    remove_quietly(temp);
    throw;
  }
  std::error_code ec;
  fs::rename(temp, out.final_path, ec);
  if (ec) {
    remove_quietly(temp);
    output_fail(path, "cannot rename " + temp.string() + " into place: " + ec.message());
  }
}

// Write `size` bytes to the temporary file (in pieces, so that an interrupt stops a large write)
// and close it. On any failure the temporary file is removed and OutputError names the final
// path.
void write_and_close(const std::string& path, const TempFile& tmp, const char* data,
                     std::size_t size) {
  const auto& [temp, f] = tmp;
  // Keep the errno of the first failing step (later calls may overwrite it); stdio need not
  // set errno, hence the EIO fallback.
  int err = 0;
  auto note = [&err](bool failed) {
    if (failed && err == 0) err = errno != 0 ? errno : EIO;
  };
  errno = 0;
  // A file of one piece is always written whole: a sweep records its state after an interrupt.
  constexpr std::size_t kPiece = std::size_t{4} << 20;
  bool interrupted = false;
  for (std::size_t at = 0; at < size && err == 0; at += kPiece) {
    if (at > 0 && (interrupted = interrupt_requested())) break;
    const std::size_t n = std::min(kPiece, size - at);
    note(std::fwrite(data + at, 1, n, f) != n);
  }
  if (interrupted) {
    std::fclose(f);
    remove_quietly(temp);
    check_interrupt(("writing " + path).c_str());
  }
  note(std::fflush(f) != 0);
  note(std::ferror(f) != 0);
  note(std::fclose(f) != 0);
  if (err != 0) {
    remove_quietly(temp);
    output_fail(path, "cannot write temporary file " + temp.string() + " (" +
                          std::generic_category().message(err) + ")");
  }
}

// Write `size` bytes to the (new, empty) temporary file, close it and rename it into place.
void finish_atomic(const std::string& path, const OutputPath& out, const TempFile& tmp,
                   const char* data, std::size_t size) {
  write_and_close(path, tmp, data, size);
  commit_temp(path, tmp.path, out);
}

}  // namespace

void check_output_path(const std::string& path) {
  // Up front, before any work: an unusable output is bad input (exit 2).
  try {
    const OutputPath out = prepare_output(path);
    const auto [probe, f] = create_temp(path, out);
    std::fclose(f);  // nothing was written, so nothing can be lost
    remove_quietly(probe);
  } catch (const OutputError& e) {
    throw ConfigError(e.what());
  }
}

void check_replaceable_output(const std::string& path) {
  if (path.empty()) refuse("\"\"", "empty output path");
  check_replaceable(path, fs::path(path));
}

void write_file_atomic(const std::string& path, const std::string& contents) {
  const OutputPath out = prepare_output(path);
  finish_atomic(path, out, create_temp(path, out), contents.data(), contents.size());
}

AtomicFile::AtomicFile(const std::string& path) : path_(path) {
  const OutputPath out = prepare_output(path);
  const TempFile tmp = create_temp(path, out);
  final_path_ = out.final_path;
  temp_ = tmp.path;
  stream_ = tmp.stream;
}

AtomicFile::~AtomicFile() { discard(); }

void AtomicFile::discard() {
  if (stream_) {
    std::fclose(stream_);
    stream_ = nullptr;
    remove_quietly(temp_);
  } else if (written_) {
    written_ = false;
    remove_quietly(temp_);  // closed but never put in place
  }
}

void AtomicFile::commit(const char* data, std::size_t size) {
  write(data, size);
  publish();
}

void AtomicFile::write(const char* data, std::size_t size) {
  if (!stream_) output_fail(path_, "the temporary file is already closed");
  const TempFile tmp{temp_, stream_};
  stream_ = nullptr;  // write_and_close closes (and on failure removes) it
  written_ = true;
  write_and_close(path_, tmp, data, size);
}

void AtomicFile::close() { write(nullptr, 0); }

void AtomicFile::publish() {
  if (stream_) close();
  if (!written_) output_fail(path_, "nothing was written");
  OutputPath out;
  out.final_path = final_path_;
  out.dir = final_path_.parent_path();
  out.name = final_path_.filename().string();
  written_ = false;  // renamed (or removed on failure): nothing left to discard
  commit_temp(path_, temp_, out);
  published_ = true;
}

void AtomicFile::append(const char* data, std::size_t size) {
  if (!stream_) output_fail(path_, "already committed");
  errno = 0;
  if (std::fwrite(data, 1, size, stream_) != size) {
    const int err = errno != 0 ? errno : EIO;
    fail("cannot write temporary file " + temp_.string() + " (" +
         std::generic_category().message(err) + ")");
  }
}

void AtomicFile::fail(const std::string& reason) {
  discard();
  output_fail(path_, reason);
}

}  // namespace dobibs
