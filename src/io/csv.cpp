#include "dobibs/io/csv.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "dobibs/io/config.hpp"

namespace dobibs {

namespace {

const char* control_name(unsigned char c) {
  switch (c) {
    case 0x00:
      return " (NUL)";
    case '\r':
      return " (carriage return)";
    case 0x1b:
      return " (escape)";
    case 0x0b:
      return " (vertical tab)";
    case 0x0c:
      return " (form feed)";
    default:
      return "";
  }
}

}  // namespace

bool csv_skip_line(const std::string& line) {
  for (char c : line) {
    if (c == '#') return true;
    if (c != ' ' && c != '\t') return false;
  }
  return true;
}

CsvLine csv_split(const std::string& line, const std::string& file, long n, const char* what) {
  for (size_t i = 0; i < line.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(line[i]);
    if ((c < 0x20 && c != '\t') || c == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      throw ConfigError(file + ":" + std::to_string(n) + ":" + std::to_string(i + 1) + ": " + what +
                        ": a control character " + hex + control_name(c) +
                        " in the line; expected text fields separated by commas");
    }
  }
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
