// Scalar parsing and formatting shared by every config reader (see schema.hpp).
#include "schema.hpp"

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>

namespace dobibs {

std::optional<std::uint64_t> parse_decimal_uint64(const std::string& text, std::uint64_t hi) {
  if (text.empty()) return std::nullopt;
  std::uint64_t v = 0;
  for (const char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
    const auto d = static_cast<std::uint64_t>(c - '0');
    if (v > (UINT64_MAX - d) / 10) return std::nullopt;  // v * 10 + d overflows
    v = v * 10 + d;
  }
  if (v > hi) return std::nullopt;
  return v;
}

std::string decimal_expectation(std::uint64_t lo, std::uint64_t hi) {
  if (lo == 0 && hi == UINT64_MAX)
    return "a non-negative integer below 2^64";  // decimal digits only
  return "a decimal integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
}

namespace schema {

std::string shown(const ConfigNode& n) {
  switch (n.kind) {
    case ConfigNode::Kind::kNull:
      return "null";
    case ConfigNode::Kind::kScalar:
      return "'" + n.scalar + "'";
    case ConfigNode::Kind::kSeq:
      return "a list of " + std::to_string(n.seq.size());
    case ConfigNode::Kind::kMap:
      return "a mapping";
  }
  return "?";
}

[[noreturn]] void bad(const ConfigNode& n, const std::string& key, const std::string& expected) {
  throw ConfigError(n.where() + ": " + key + ": expected " + expected + ", got " + shown(n));
}

bool is_null(const ConfigNode& n) {
  return n.kind == ConfigNode::Kind::kNull ||
         (n.kind == ConfigNode::Kind::kScalar && (n.scalar == "null" || n.scalar == "~"));
}

double parse_double(const ConfigNode& n, bool* ok) {
  *ok = false;
  if (n.kind != ConfigNode::Kind::kScalar || n.scalar.empty()) return 0.0;
  std::string s = n.scalar;
  // YAML 1.2 spellings of the special values.
  if (s == ".nan" || s == ".NaN" || s == ".NAN") s = "nan";
  if (s == ".inf" || s == ".Inf" || s == "+.inf") s = "inf";
  if (s == "-.inf" || s == "-.Inf") s = "-inf";
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0') return 0.0;
  if (s.find_first_of("xXpP") != std::string::npos) return 0.0;  // no hexadecimal floats
  *ok = true;
  return v;
}

std::string join_names(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s;
}

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> d(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) d[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t prev = d[0];
    d[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t cur = d[j];
      d[j] = std::min({d[j] + 1, d[j - 1] + 1, prev + (a[i - 1] != b[j - 1])});
      prev = cur;
    }
  }
  return d[b.size()];
}

}  // namespace schema

using schema::bad;
using schema::parse_double;

double node_to_double(const ConfigNode& n, const std::string& key) {
  bool ok = false;
  const double v = parse_double(n, &ok);
  if (!ok) bad(n, key, "a number");
  if (!std::isfinite(v)) bad(n, key, "a finite number");
  return v;
}

std::string node_to_string(const ConfigNode& n, const std::string& key) {
  if (n.kind != ConfigNode::Kind::kScalar) bad(n, key, "a string");
  return n.scalar;
}

std::uint64_t node_to_uint64(const ConfigNode& n, const std::string& key) {
  // Parsed as an integer (not through a double) so that every uint64 is exact; the same parser
  // as --seed on the command line.
  const auto v =
      n.kind == ConfigNode::Kind::kScalar ? parse_decimal_uint64(n.scalar) : std::nullopt;
  if (!v) bad(n, key, decimal_expectation(0, UINT64_MAX));
  return *v;
}

long node_to_integer(const ConfigNode& n, const std::string& key, long lo, long hi) {
  // Decimal digits with an optional '-', never through a double ('1e3', '1.0' are not integers).
  const std::string& t = n.scalar;
  const bool neg = !t.empty() && t[0] == '-';
  const size_t first = neg ? 1 : 0;
  bool ok = n.kind == ConfigNode::Kind::kScalar && t.size() > first && t.size() <= first + 18;
  long v = 0;
  for (size_t i = first; ok && i < t.size(); ++i) {
    if (t[i] < '0' || t[i] > '9')
      ok = false;
    else
      v = v * 10 + (t[i] - '0');  // at most 18 digits: no overflow
  }
  if (neg) v = -v;
  if (!ok || v < lo || v > hi)
    throw ConfigError(n.where() + ": " + key + ": expected an integer in [" + std::to_string(lo) +
                      ", " + std::to_string(hi) + "], got '" + n.scalar + "'");
  return v;
}

}  // namespace dobibs
