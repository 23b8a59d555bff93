// The CSV rules shared by the wind CSV (io/wind_csv.hpp), the reference CSV
// (io/reference_csv.hpp) and eval-controller's CSV of states: comma-separated fields padded with
// spaces or tabs, blank lines and lines starting with '#' skipped, a UTF-8 byte-order mark at the
// start skipped (io/input_file.hpp), and every field a number written in full. A control
// character (a NUL byte, a stray carriage return, an escape) anywhere in a line is an error
// naming its line and column: it would otherwise cut a field short or hide in a message.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace dobibs {

struct CsvField {
  std::string text;  ///< the field without its padding
  int column;        ///< 1-based character column of its first non-blank character
};
struct CsvLine {
  std::vector<CsvField> fields;
};

/// A blank line or a comment (first non-blank character '#').
bool csv_skip_line(const std::string& line);
/// The position of the first control character in a line (a byte below 0x20 other than a tab,
/// or 0x7f), or std::string::npos.
std::size_t csv_control_character(const std::string& line);
/// How a message shows that byte: "\x00 (NUL)", "\x0d (carriage return)", "\x1b (escape)".
std::string csv_control_name(unsigned char c);
/// The fields of one line, split at commas, each without its padding.
CsvLine csv_split(const std::string& line);
/// Calls on_line(line, number) for every line of an in-memory text, numbered from 1, as
/// InputFile::next_line reads a file: a leading UTF-8 byte-order mark skipped, "\n" or "\r\n"
/// line ends removed, no empty last line after a final line end.
template <class OnLine>
void csv_for_each_line(const std::string& text, OnLine&& on_line) {
  std::size_t at = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  int n = 0;
  while (at < text.size()) {
    std::size_t nl = text.find('\n', at);
    if (nl == std::string::npos) nl = text.size();
    std::size_t end = nl;
    if (end > at && text[end - 1] == '\r') --end;
    on_line(text.substr(at, end - at), ++n);
    at = nl + 1;
  }
}
/// The field as a double when it is a number written in full (strtod syntax, including inf and
/// nan; no trailing characters); nullopt otherwise. `overflow` (optional) is set when the number
/// is beyond the range of a double (1e400: strtod's +-HUGE_VAL), which is then also nullopt.
std::optional<double> csv_number(const std::string& field, bool* overflow = nullptr);

}  // namespace dobibs
