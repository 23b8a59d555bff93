// Atomic output files: written under a temporary name in the target directory and renamed into
// place, so a crash never leaves a half-written file under the final name.
#pragma once

#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace dobibs {

/// Raised when an output cannot be written (unwritable directory, full disk, HDF5 failure).
class OutputError : public std::runtime_error {
 public:
  explicit OutputError(const std::string& what) : std::runtime_error(what) {}
};

/// OutputError "cannot write <path>: <reason>".
[[noreturn]] void output_fail(const std::string& path, const std::string& reason);

/// Check early that `path` can be created (its directory exists or can be made, and is
/// writable); throws OutputError naming the path otherwise. Creates missing parent directories.
void check_output_path(const std::string& path);

/// The rule every writer here applies to an existing output, checked up front and creating
/// nothing: throws ConfigError naming `path` unless it is a new path or a regular file that the
/// command did not read (never a symlink, FIFO, device, socket or directory).
void check_replaceable_output(const std::string& path);

/// Write `contents` to `path` atomically (temporary file in the same directory, then rename).
void write_file_atomic(const std::string& path, const std::string& contents);

/// The two halves of write_file_atomic, for writers that should fail on an unusable path before
/// they do expensive work: the constructor creates the temporary file, commit() fills it and
/// renames it into place. Destroyed uncommitted, the temporary file is removed.
///
/// A set of files that must appear together (a sweep's summaries) uses the steps separately:
/// fill each temporary file (stream() or append() piece by piece, or write()), close() it, and only
/// when every file of the set is complete publish() each one.
class AtomicFile {
 public:
  explicit AtomicFile(const std::string& path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  void commit(const char* data, std::size_t size);
  /// The temporary file's stream, open for writing until write() or close().
  std::FILE* stream() const { return stream_; }
  /// Write `size` more bytes and close the temporary file (OutputError, and the temporary file
  /// removed, on a write error: full disk, I/O error; also for an error of earlier writes
  /// through stream()).
  void write(const char* data, std::size_t size);
  /// close(): write(nullptr, 0).
  void close();
  /// Rename the closed temporary file into place (closing it first if still open).
  void publish();
  bool published() const { return published_; }
  /// Write part of the contents now (for output produced row by row); commit(nullptr, 0) then
  /// puts the file in place. A failed write removes the temporary file (OutputError).
  void append(const char* data, std::size_t size);
  /// Remove the temporary file and throw OutputError naming the final path.
  [[noreturn]] void fail(const std::string& reason);

 private:
  void discard();
  std::string path_;
  std::filesystem::path final_path_, temp_;
  std::FILE* stream_ = nullptr;
  bool written_ = false;  ///< closed, not yet renamed
  bool published_ = false;
};

}  // namespace dobibs
