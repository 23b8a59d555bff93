// The field splitting and number parsing shared by the strict CSV loaders (wind series,
// reference paths): comma-separated fields padded with spaces or tabs, '#' comment lines.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

namespace dobibs::csv {

struct Field {
  std::string text;
  int column;  ///< 1-based character column of the field's first non-blank character
};

/// The fields of one line, trimmed of blanks (and a trailing '\r').
inline std::vector<Field> fields(const std::string& line) {
  std::vector<Field> out;
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    const size_t end = comma == std::string::npos ? line.size() : comma;
    size_t a = start, b = end;
    while (a < b && (line[a] == ' ' || line[a] == '\t')) ++a;
    while (b > a && (line[b - 1] == ' ' || line[b - 1] == '\t' || line[b - 1] == '\r')) --b;
    out.push_back({line.substr(a, b - a), static_cast<int>(a) + 1});
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

/// A blank line or a comment line (first non-blank character '#').
inline bool skip(const std::string& line) {
  for (char c : line) {
    if (c == '#') return true;
    if (c != ' ' && c != '\t' && c != '\r') return false;
  }
  return true;
}

/// The whole field as a finite number, or nullopt (empty, trailing characters, out of range,
/// inf, nan).
inline std::optional<double> number(const std::string& x) {
  if (x.empty()) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(x.c_str(), &end);
  if (*end != '\0' || errno == ERANGE || !std::isfinite(v)) return std::nullopt;
  return v;
}

}  // namespace dobibs::csv
