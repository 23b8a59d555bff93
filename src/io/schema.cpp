// Scalar parsing and formatting shared by every config reader (see schema.hpp).
#include "schema.hpp"

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>

namespace dobibs {
namespace schema {

std::string shown(const ConfigNode& n) {
  switch (n.kind) {
    case ConfigNode::Kind::kNull: return "null";
    case ConfigNode::Kind::kScalar: return "'" + n.scalar + "'";
    case ConfigNode::Kind::kSeq: return "a list of " + std::to_string(n.seq.size());
    case ConfigNode::Kind::kMap: return "a mapping";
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

/// Shortest decimal text that reads back to exactly the same double.
std::string format_double(double v) {
  char buf[32];
  if (v == std::floor(v) && std::abs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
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
  // Parsed as an integer (not through a double) so that every uint64 is exact.
  const std::string& s = n.scalar;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(s.c_str(), &end, 10);
  if (n.kind != ConfigNode::Kind::kScalar || s.empty() || *end != '\0' || errno == ERANGE ||
      !std::isdigit(static_cast<unsigned char>(s[0])))
    bad(n, key, "a non-negative integer below 2^64");
  return v;
}

long node_to_integer(const ConfigNode& n, const std::string& key, long lo, long hi) {
  const double v = node_to_double(n, key);
  if (v != std::floor(v) || v < static_cast<double>(lo) || v > static_cast<double>(hi))
    throw ConfigError(n.where() + ": " + key + ": expected an integer in [" + std::to_string(lo) +
                      ", " + std::to_string(hi) + "], got '" + n.scalar + "'");
  return static_cast<long>(v);
}

}  // namespace dobibs
