// Atomic output files (see atomic_file.hpp).
#include "dobibs/io/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <system_error>

namespace dobibs {

namespace fs = std::filesystem;

void output_fail(const std::string& path, const std::string& reason) {
  throw OutputError("cannot write " + path + ": " + reason);
}

namespace {

// Distinguishes temporary names of concurrent writers within one process; the pid separates
// processes.
std::atomic<unsigned long> g_temp_counter{0};

// Paths of one output: the final name, and the directory its temporary siblings go in.
struct OutputPath {
  fs::path final_path;
  fs::path dir;  // empty for a bare file name (the current directory)
  std::string name;
};

// Validate the path and create missing parent directories.
OutputPath prepare_output(const std::string& path) {
  if (path.empty()) output_fail("\"\"", "empty path");
  OutputPath out;
  out.final_path = fs::path(path);
  out.name = out.final_path.filename().string();
  if (out.name.empty() || out.name == "." || out.name == "..")
    output_fail(path, "the path does not name a file");
  out.dir = out.final_path.parent_path();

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
  std::error_code ec;
  fs::rename(temp, out.final_path, ec);
  if (ec) {
    remove_quietly(temp);
    output_fail(path, "cannot rename " + temp.string() + " into place: " + ec.message());
  }
}

// Write `size` bytes to the (new, empty) temporary file, close it and rename it into place. On
// any failure the temporary file is removed and OutputError names the final path.
void finish_atomic(const std::string& path, const OutputPath& out, const TempFile& tmp,
                   const char* data, std::size_t size) {
  const auto& [temp, f] = tmp;
  // Keep the errno of the first failing step (later calls may overwrite it); stdio need not
  // set errno, hence the EIO fallback.
  int err = 0;
  auto note = [&err](bool failed) {
    if (failed && err == 0) err = errno != 0 ? errno : EIO;
  };
  errno = 0;
  note(std::fwrite(data, 1, size, f) != size);
  note(std::fflush(f) != 0);
  note(std::ferror(f) != 0);
  note(std::fclose(f) != 0);
  if (err != 0) {
    remove_quietly(temp);
    output_fail(path, "cannot write temporary file " + temp.string() + " (" +
                          std::generic_category().message(err) + ")");
  }
  commit_temp(path, temp, out);
}

}  // namespace

void check_output_path(const std::string& path) {
  const OutputPath out = prepare_output(path);
  const auto [probe, f] = create_temp(path, out);
  std::fclose(f);  // nothing was written, so nothing can be lost
  remove_quietly(probe);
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
  if (!stream_) return;
  std::fclose(stream_);
  stream_ = nullptr;
  remove_quietly(temp_);
}

void AtomicFile::commit(const char* data, std::size_t size) {
  OutputPath out;
  out.final_path = final_path_;
  out.dir = final_path_.parent_path();
  out.name = final_path_.filename().string();
  const TempFile tmp{temp_, stream_};
  stream_ = nullptr;  // finish_atomic closes (and on failure removes) it
  finish_atomic(path_, out, tmp, data, size);
}

void AtomicFile::fail(const std::string& reason) {
  discard();
  output_fail(path_, reason);
}

}  // namespace dobibs
