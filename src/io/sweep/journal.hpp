// The sweep journal (docs/sweep-directory.md): one append-only text file per shard,
// DIR/journal/<K>-of-<N>.journal, that the process running the shard holds locked. After the
// first line ("dobibs-sweep-journal 1"), every line is one checksummed, self-delimiting entry:
//   <kind> TAB <field> TAB ... TAB <field> TAB <FNV-1a 64 of the bytes before this TAB, hex> LF
// kind S opens a session (one process: code version, shard, field names, ...), R is one finished
// run, E closes a session. Fields escape backslash, TAB, LF and CR as \\ \t \n \r.
// Private to src/io.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "dobibs/io/sweep.hpp"
#include "lock.hpp"

namespace dobibs::journal {

inline constexpr int kFormatVersion = 1;
/// The first line of every journal file (then LF).
inline constexpr std::string_view kMagic = "dobibs-sweep-journal 1";

/// DIR/journal
std::string directory(const std::string& sweep_dir);
/// DIR/journal/<K>-of-<N>.journal
std::string path(const std::string& sweep_dir, const Shard& shard);

/// One entry's line (with the trailing LF).
std::string encode(char kind, const std::vector<std::string>& fields);
/// Split and check one line (without its LF): false with `why` when the checksum or the layout
/// does not hold.
bool decode(std::string_view line, char& kind, std::vector<std::string>& fields, std::string& why);

/// A session header: key=value fields (format, code_version, sweep, shard, pid, host, started,
/// fields).
struct Session {
  std::string code_version, sweep, shard, host, started;
  long pid = 0;
  std::vector<std::string> fields;  ///< the names of an R entry's fields, in order
};
std::vector<std::string> session_fields(const Session& s);
/// Parse S fields (unknown keys are kept out; missing ones leave defaults). False when the
/// format is not this one.
bool parse_session(const std::vector<std::string>& fields, Session& out, std::string& why);

/// The journal of one shard, open for appending by this process alone (an exclusive lock on the
/// whole file). Opening repairs a torn last line (a process killed while it appended) by
/// cutting the file back to its last complete line, then writes a session header. Appends are
/// one write(2) each, serialised between threads, so that a process killed at any instant
/// leaves complete lines and at most one torn last line.
class Writer {
 public:
  /// Throws ConfigError when another process holds the shard's journal (naming it) or the file
  /// is not a regular file, OutputError when it cannot be written. `lock_note` receives a
  /// warning when the file system does not support locks.
  Writer(const std::string& sweep_dir, const Shard& shard, const Session& session,
         std::string* lock_note);
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  /// Append one entry (thread-safe). Throws OutputError (disk full, I/O error).
  void append(const std::string& line);
  /// Append the session's end entry and flush the file to stable storage.
  void finish(const std::vector<std::string>& end_fields);
  const std::string& file() const { return path_; }
  /// Bytes removed from the end of the file when it was opened (a torn last line).
  long repaired_bytes() const { return repaired_; }

 private:
  void write_all(const std::string& data);
  std::string path_;
  std::unique_ptr<sweeplock::LockFile> file_;
  std::mutex mutex_;
  long repaired_ = 0;
};

/// Every journal file of a sweep directory, in name order (regular files named *.journal).
std::vector<std::string> files(const std::string& sweep_dir);

/// One line of a journal as a scan delivers it.
struct ScannedLine {
  std::uint64_t offset = 0;  ///< of the line's first byte in the file
  std::string_view text;     ///< without the LF
  long line_number = 0;      ///< 1-based
  bool complete = true;      ///< false for a last line without LF (torn)
};
/// Read a journal file front to back in large pieces, calling `line` for each line after the
/// first (the magic line is checked: a file that does not start with it gives `bad_file`).
/// Throws ConfigError when the file cannot be read.
void scan(const std::string& file, const std::function<void(const ScannedLine&)>& line,
          const std::function<void(const std::string& why)>& bad_file);

/// Escape a field (backslash, TAB, LF, CR) and back.
std::string escape(std::string_view s);
std::string unescape(std::string_view s);

}  // namespace dobibs::journal
