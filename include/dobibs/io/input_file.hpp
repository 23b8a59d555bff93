// Reading an input file safely, for every reader of user files (configs, wind CSVs, states
// CSVs, traces): only a regular file is opened (a FIFO, device, socket or directory fails at
// once, without blocking), the bytes read are bounded by a stated limit, the file is noted as an
// input so that no command of this process writes over it, and a long read stops on an
// interrupt. Limits: docs/configuration.md, "Limits on input".
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace dobibs {

/// An input file open for reading, by blocks or by lines. Throws ConfigError naming the file
/// (and what was expected of it, e.g. "a CSV file t,wn,we,wd") when it is missing, unreadable,
/// not a regular file, or larger than `max_bytes`.
class InputFile {
 public:
  /// `expected` completes "expected ..." in messages ("a YAML file", "a CSV file of states").
  InputFile(const std::string& path, std::string expected, std::uintmax_t max_bytes);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  /// The next line without its '\n' (a '\r' before it is removed too); false at the end of the
  /// file. A line longer than `max_line` bytes is a ConfigError naming the line number. A UTF-8
  /// byte-order mark at the start of the file is skipped.
  bool next_line(std::string& line, std::size_t max_line);
  /// The rest of the file (BOM kept: the YAML parser handles it).
  std::string read_all();
  /// Read the file again from its start (the same open file, for a second pass).
  void rewind();
  /// FNV-1a 64 of every byte read since the file was opened or rewound: two passes over a file
  /// that did not change while it was read have the same digest.
  std::uint64_t digest() const { return digest_; }
  /// 1-based number of the line next_line returned last.
  long line_number() const { return line_no_; }
  const std::string& path() const { return path_; }
  /// The size the file had when it was opened [bytes].
  std::uintmax_t size() const { return size_; }

 private:
  /// Refill buf_ from the descriptor; false at the end of the file.
  bool fill();
  std::string path_, expected_;
  std::uintmax_t max_bytes_, size_ = 0, read_ = 0;
  int fd_ = -1;
  std::string buf_;
  std::size_t pos_ = 0;
  long line_no_ = 0;
  bool eof_ = false, started_ = false;
  std::uint64_t digest_ = 0xcbf29ce484222325ULL;
};

/// The limit of a config, base, section or sweep file (1 MiB).
constexpr std::uintmax_t kMaxConfigBytes = std::uintmax_t{1} << 20;
/// The limit of a wind CSV file (64 MiB: 2e6 rows at 30 bytes, a 1 kHz series for 30 min).
constexpr std::uintmax_t kMaxWindCsvBytes = std::uintmax_t{64} << 20;
/// The limit of eval-controller's CSV of states (256 MiB, read row by row).
constexpr std::uintmax_t kMaxStatesCsvBytes = std::uintmax_t{256} << 20;
/// The longest line of a CSV input (64 KiB; a row of states is ~1 KiB).
constexpr std::size_t kMaxCsvLine = std::size_t{64} << 10;

/// "1 MiB", "64 MiB": a limit for messages.
std::string byte_limit_text(std::uintmax_t bytes);

/// Text for messages with what cannot be seen shown: control characters as \n, \r, \xNN, and
/// invisible or look-alike code points (a byte-order mark, zero-width and no-break spaces) as
/// \u{FEFF} etc., so that "got 't'" never hides a BOM.
std::string visible_text(const std::string& text);

/// The name in `known` closest to `got` (edit distance below 3, as the config's "did you
/// mean"), or "" when none is that close.
std::string closest_name(const std::string& got, const std::vector<std::string>& known);

}  // namespace dobibs
