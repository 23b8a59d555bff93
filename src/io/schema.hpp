// The strict reader and the writer of config structs: one visit(V&, Struct&) per struct lists
// its keys once, Reader checks a tree against it (types, ranges, unknown keys with a "did you
// mean" hint), Writer emits it. Also used for the sweep file. Private to src/io.
#pragma once

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "dobibs/io/config.hpp"

namespace dobibs::schema {

/// How a node is shown in a message: 'text', null, a list of N, a mapping.
std::string shown(const ConfigNode& n);
/// ConfigError "<where>: <key>: expected <expected>, got <shown>".
[[noreturn]] void bad(const ConfigNode& n, const std::string& key, const std::string& expected);
bool is_null(const ConfigNode& n);
/// A YAML number (decimal, .inf, .nan); *ok false when the text is not one.
double parse_double(const ConfigNode& n, bool* ok);
std::string join_names(const std::vector<std::string>& v);
size_t edit_distance(const std::string& a, const std::string& b);
/// Shortest decimal text that reads back to exactly the same double.
std::string format_double(double v);

struct Check {
  enum class Kind { kFinite, kPositive, kNonNegative, kRange } kind = Kind::kFinite;
  double lo = 0.0, hi = 0.0;
  bool ok(double x) const {
    switch (kind) {
      case Kind::kFinite:
        return std::isfinite(x);
      case Kind::kPositive:
        return x > 0.0;
      case Kind::kNonNegative:
        return x >= 0.0;
      case Kind::kRange:
        return x >= lo && x <= hi;
    }
    return false;
  }
  std::string describe() const {
    std::ostringstream o;
    switch (kind) {
      case Kind::kFinite:
        return "a finite number";
      case Kind::kPositive:
        return "a positive number";
      case Kind::kNonNegative:
        return "a non-negative number";
      case Kind::kRange:
        o << "a number in [" << lo << ", " << hi << "]";
        return o.str();
    }
    return "?";
  }
};
inline constexpr Check finite() { return {}; }
inline constexpr Check positive() { return {Check::Kind::kPositive}; }
inline constexpr Check nonneg() { return {Check::Kind::kNonNegative}; }
inline constexpr Check range(double lo, double hi) { return {Check::Kind::kRange, lo, hi}; }

template <class E>
using Names = std::vector<std::pair<const char*, E>>;

/// Where each key was read, for cross-field checks.
using Locations = std::map<std::string, std::string>;

class Reader {
 public:
  Reader(const ConfigNode& n, std::string path, Locations& loc)
      : n_(n), path_(std::move(path)), loc_(loc) {
    if (n_.kind != ConfigNode::Kind::kMap)
      bad(n_, path_.empty() ? "top level" : path_, "a mapping");
  }

  std::string key_path(const char* key) const { return path_.empty() ? key : path_ + "." + key; }
  const ConfigNode* get(const char* key) {
    known_.emplace_back(key);
    const ConfigNode* c = n_.find(key);
    if (c) loc_[key_path(key)] = c->where();
    return c;
  }

  void operator()(const char* key, double& out, Check chk = finite()) {
    if (const ConfigNode* c = get(key)) out = read_double(*c, key_path(key), chk);
  }
  void operator()(const char* key, Vec3& out, Check chk = finite()) {
    if (const ConfigNode* c = get(key)) out = read_vec3(*c, key_path(key), chk);
  }
  void operator()(const char* key, bool& out) {
    const ConfigNode* c = get(key);
    if (!c) return;
    const std::string& s = c->scalar;
    if (c->kind == ConfigNode::Kind::kScalar && (s == "true" || s == "True" || s == "yes"))
      out = true;
    else if (c->kind == ConfigNode::Kind::kScalar && (s == "false" || s == "False" || s == "no"))
      out = false;
    else
      bad(*c, key_path(key), "true or false");
  }
  void operator()(const char* key, std::string& out) {
    if (const ConfigNode* c = get(key)) out = node_to_string(*c, key_path(key));
  }
  void operator()(const char* key, long& out, Check chk = finite()) {
    if (const ConfigNode* c = get(key))
      out = static_cast<long>(read_integer(*c, key_path(key), chk));
  }
  void operator()(const char* key, std::uint64_t& out) {
    const ConfigNode* c = get(key);
    if (!c) return;
    out = node_to_uint64(*c, key_path(key));
  }
  template <class T>
  void operator()(const char* key, std::optional<T>& out, Check chk = finite()) {
    const ConfigNode* c = n_.find(key);
    if (c && is_null(*c)) {
      get(key);
      out.reset();
      return;
    }
    if (!c) {
      get(key);
      return;
    }
    T v;
    if constexpr (std::is_same_v<T, Vec3>)
      v = out.value_or(Vec3::Zero());
    else
      v = out.value_or(T{});
    if constexpr (std::is_same_v<T, double> || std::is_same_v<T, Vec3>)
      (*this)(key, v, chk);
    else
      (*this)(key, v);
    out = v;
  }
  template <class E>
  void choice(const char* key, E& out, const Names<E>& names) {
    const ConfigNode* c = get(key);
    if (!c) return;
    std::vector<std::string> all;
    for (const auto& [n, e] : names) {
      all.emplace_back(n);
      if (c->kind == ConfigNode::Kind::kScalar && c->scalar == n) {
        out = e;
        return;
      }
    }
    bad(*c, key_path(key), "one of " + join_names(all));
  }
  template <class S>
  void section(const char* key, S& s) {
    const ConfigNode* c = get(key);
    if (!c) return;
    Reader sub(*c, key_path(key), loc_);
    visit(sub, s);
    sub.finish();
  }
  void finish() const {
    for (const auto& [k, v] : n_.map) {
      if (std::find(known_.begin(), known_.end(), k) != known_.end()) continue;
      std::string hint;
      size_t best = 3;
      for (const auto& kn : known_) {
        const size_t d = edit_distance(k, kn);
        if (d < best) {
          best = d;
          hint = " (did you mean '" + kn + "'?)";
        }
      }
      throw ConfigError(v.where() + ": unknown key '" + key_path(k.c_str()) + "'" + hint +
                        "; expected one of: " + join_names(known_));
    }
  }
  const ConfigNode& node() const { return n_; }
  const std::string& path() const { return path_; }
  Locations& locations() { return loc_; }

 private:
  static double read_double(const ConfigNode& c, const std::string& key, Check chk) {
    bool ok = false;
    const double v = parse_double(c, &ok);
    if (!ok) bad(c, key, chk.describe());
    if (!std::isfinite(v))
      bad(c, key,
          chk.kind == Check::Kind::kFinite ? chk.describe()
                                           : "a finite number (" + chk.describe() + ")");
    if (!chk.ok(v)) bad(c, key, chk.describe());
    return v;
  }
  static double read_integer(const ConfigNode& c, const std::string& key, Check chk) {
    const double v = read_double(c, key, chk);
    if (v != std::floor(v) || std::abs(v) > 9e15) bad(c, key, "an integer");
    return v;
  }
  static Vec3 read_vec3(const ConfigNode& c, const std::string& key, Check chk) {
    if (c.kind != ConfigNode::Kind::kSeq || c.seq.size() != 3)
      bad(c, key, "a list of 3 numbers (" + chk.describe() + " each)");
    Vec3 v;
    for (int i = 0; i < 3; ++i)
      v[i] = read_double(c.seq[i], key + "[" + std::to_string(i) + "]", chk);
    return v;
  }

  const ConfigNode& n_;
  std::string path_;
  Locations& loc_;
  std::vector<std::string> known_;
};

class Writer {
 public:
  explicit Writer(YAML::Emitter& e) : e_(e) {}
  YAML::Emitter& emitter() { return e_; }
  void operator()(const char* key, double& v, Check = finite()) {
    e_ << YAML::Key << key << YAML::Value << format_double(v);
  }
  void operator()(const char* key, Vec3& v, Check = finite()) {
    e_ << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq << format_double(v.x())
       << format_double(v.y()) << format_double(v.z()) << YAML::EndSeq;
  }
  void operator()(const char* key, bool& v) { e_ << YAML::Key << key << YAML::Value << v; }
  void operator()(const char* key, std::string& v) {
    e_ << YAML::Key << key << YAML::Value << YAML::DoubleQuoted << v;
  }
  void operator()(const char* key, long& v, Check = finite()) {
    e_ << YAML::Key << key << YAML::Value << v;
  }
  void operator()(const char* key, std::uint64_t& v) { e_ << YAML::Key << key << YAML::Value << v; }
  template <class T>
  void operator()(const char* key, std::optional<T>& v, Check c = finite()) {
    if (!v) {
      e_ << YAML::Key << key << YAML::Value << YAML::Null;
      return;
    }
    if constexpr (std::is_same_v<T, double> || std::is_same_v<T, Vec3>)
      (*this)(key, *v, c);
    else
      (*this)(key, *v);
  }
  template <class E>
  void choice(const char* key, E& v, const Names<E>& names) {
    for (const auto& [n, e] : names)
      if (e == v) e_ << YAML::Key << key << YAML::Value << n;
  }
  template <class S>
  void section(const char* key, S& s) {
    e_ << YAML::Key << key << YAML::Value << YAML::BeginMap;
    visit(*this, s);
    e_ << YAML::EndMap;
  }

 private:
  YAML::Emitter& e_;
};

/// The cross-field checks of a scenario whose keys were read at `loc` (scenario_checks.cpp);
/// throws ConfigError naming the key and where it was read.
void check_scenario_at(const Scenario& s, const Locations& loc);

}  // namespace dobibs::schema
