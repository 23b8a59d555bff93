#include "dobibs/io/csv.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace dobibs {

bool csv_skip_line(const std::string& line) {
  for (char c : line) {
    if (c == '#') return true;
    if (c != ' ' && c != '\t') return false;
  }
  return true;
}

std::size_t csv_control_character(const std::string& line) {
  for (std::size_t i = 0; i < line.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(line[i]);
    if ((c < 0x20 && c != '\t') || c == 0x7f) return i;
  }
  return std::string::npos;
}

std::string csv_control_name(unsigned char c) {
  char hex[8];
  std::snprintf(hex, sizeof hex, "\\x%02x", c);
  const char* name = c == 0x00   ? " (NUL)"
                     : c == '\r' ? " (carriage return)"
                     : c == 0x1b ? " (escape)"
                     : c == 0x0b ? " (vertical tab)"
                     : c == 0x0c ? " (form feed)"
                     : c == 0x7f ? " (delete)"
                                 : "";
  return hex + std::string(name);
}

CsvLine csv_split(const std::string& line) {
  CsvLine out;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    const size_t end = comma == std::string::npos ? line.size() : comma;
    size_t a = start, b = end;
    while (a < b && (line[a] == ' ' || line[a] == '\t')) ++a;
    while (b > a && (line[b - 1] == ' ' || line[b - 1] == '\t')) --b;
    out.fields.push_back({line.substr(a, b - a), static_cast<int>(a) + 1});
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::optional<double> csv_number(const std::string& field, bool* overflow) {
  if (overflow) *overflow = false;
  if (field.empty()) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(field.c_str(), &end);
  // end must reach the field's end: the field holds no NUL (csv_split), so c_str() is all of it.
  if (end != field.c_str() + field.size()) return std::nullopt;
  if (errno == ERANGE && std::isinf(v)) {
    if (overflow) *overflow = true;
    return std::nullopt;
  }
  return v;
}

}  // namespace dobibs
