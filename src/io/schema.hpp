// The strict reader and the writer of config structs: one visit(V&, Struct&) per struct lists
// its keys once (core/params.hpp), Reader checks a tree against it (types, ranges, unknown keys
// with a "did you mean" hint, another alternative's keys of a "one of N"), Writer emits it.
// Also used for the sweep file. Private to src/io.
#pragma once

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "dobibs/core/params.hpp"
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

// The vocabulary of the visits (core/params.hpp), under the names the io code uses.
using dobibs::Check;
using dobibs::Choice;
using dobibs::finite;
using dobibs::format_double;
using dobibs::Names;
using dobibs::nonneg;
using dobibs::positive;
using dobibs::range;

/// Where each key was read, for cross-field checks.
using Locations = std::map<std::string, std::string>;

/// Lists the keys a visit declares at its own level, and which of them are sections. A choice
/// contributes its tag key (its alternatives' keys: alternative_keys).
struct KeyLister {
  std::vector<std::string> keys, sections;
  template <class T, class... Rest>
  void operator()(const char* key, T&, Rest&&...) {
    keys.emplace_back(key);
  }
  template <class E, class N>
  void choice(const char* key, E&, const N&) {
    keys.emplace_back(key);
  }
  template <class S>
  void section(const char* key, S&) {
    keys.emplace_back(key);
    sections.emplace_back(key);
  }
  template <class Tag, class Variant>
  void one_of(const char* key, Tag&, Variant&, const Choice<Tag>&) {
    keys.emplace_back(key);
  }
  template <class Path, class Data>
  void input(const char* key, Path&, Data&) {
    keys.emplace_back(key);
  }
  template <class S>
  void list(const char* key, std::vector<S>&) {
    keys.emplace_back(key);
  }
};

/// The keys of each alternative of a choice's variant (its visit_alternative), in index order.
template <class Variant>
const std::vector<std::vector<std::string>>& alternative_keys() {
  static const auto keys = [] {
    std::vector<std::vector<std::string>> out;
    for (std::size_t i = 0; i < std::variant_size_v<Variant>; ++i) {
      Variant a = make_alternative<Variant>(i);
      KeyLister l;
      std::visit([&](auto& x) { visit_alternative(l, x); }, a);
      out.push_back(std::move(l.keys));
    }
    return out;
  }();
  return keys;
}

/// "one of a, b, c" for a choice's spellings.
template <class Tag>
std::string option_names(const Choice<Tag>& c) {
  std::vector<std::string> all;
  for (const auto& o : c.options) all.emplace_back(o.name);
  return "one of " + join_names(all);
}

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
  /// A list of numbers, each within `chk` (null: the empty list; absent: kept).
  void operator()(const char* key, std::vector<double>& out, Check chk = finite()) {
    const ConfigNode* c = list_node(key, "a list of numbers (" + chk.describe() + " each)", out);
    if (!c) return;
    for (std::size_t i = 0; i < c->seq.size(); ++i)
      out.push_back(read_double(c->seq[i], key_path(key) + "[" + std::to_string(i) + "]", chk));
  }
  /// A list of points [x, y, z], each coordinate within `chk` (null: empty; absent: kept).
  void operator()(const char* key, std::vector<Vec3>& out, Check chk = finite()) {
    const ConfigNode* c =
        list_node(key, "a list of points [x, y, z] (" + chk.describe() + " each)", out);
    if (!c) return;
    for (std::size_t i = 0; i < c->seq.size(); ++i) {
      const ConfigNode& p = c->seq[i];
      const std::string k = key_path(key) + "[" + std::to_string(i) + "]";
      if (p.kind != ConfigNode::Kind::kSeq || p.seq.size() != 3)
        bad(p, k, "a point [x, y, z] (" + chk.describe() + " each)");
      out.push_back(read_vec3(p, k, chk));
    }
  }
  /// A value given either as 3 numbers (`diagonal`, within `chk`; `full` reset) or as a 3 x 3
  /// matrix (`full`, each entry within +-chk's upper bound; `diagonal` its diagonal).
  void operator()(const char* key, Vec3& diagonal, std::optional<Mat3>& full, Check chk) {
    const ConfigNode* c = n_.find(key);
    const bool matrix = c && c->kind == ConfigNode::Kind::kSeq && c->seq.size() == 3 &&
                        c->seq[0].kind == ConfigNode::Kind::kSeq;
    if (!matrix) {
      (*this)(key, diagonal, chk);
      if (c) full.reset();
      return;
    }
    get(key);
    const Check entry = chk.kind == Check::Kind::kRange ? range(-chk.hi, chk.hi) : finite();
    Mat3 m;
    for (int i = 0; i < 3; ++i) {
      const ConfigNode& row = c->seq[static_cast<std::size_t>(i)];
      const std::string rk = key_path(key) + "[" + std::to_string(i) + "]";
      if (row.kind != ConfigNode::Kind::kSeq || row.seq.size() != 3)
        bad(row, rk, "a row of 3 numbers (" + key_path(key) + ": 3 numbers or a 3 x 3 matrix)");
      for (int j = 0; j < 3; ++j)
        m(i, j) = read_double(row.seq[static_cast<std::size_t>(j)],
                              rk + "[" + std::to_string(j) + "]", entry);
    }
    full = m;
    diagonal = m.diagonal();
  }
  /// A list of mappings, each read against S's visit (null: empty; absent: kept).
  template <class S>
  void list(const char* key, std::vector<S>& out) {
    const ConfigNode* c = list_node(key, "a list of mappings", out);
    if (!c) return;
    for (std::size_t i = 0; i < c->seq.size(); ++i) {
      Reader sub(c->seq[i], key_path(key) + "[" + std::to_string(i) + "]", loc_);
      S item{};
      visit(sub, item);
      sub.finish();
      out.push_back(std::move(item));
    }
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
  /// A "one of N": the tag (when given) selects the alternative, which starts from its
  /// defaults when it changes; the alternative's keys are read here after the section's other
  /// keys (finish), and a key of another alternative is an error naming it and what the chosen
  /// one accepts.
  template <class Tag, class Variant>
  void one_of(const char* key, Tag& tag, Variant& alt, const Choice<Tag>& choice) {
    if (const ConfigNode* c = get(key)) {
      const auto* o = c->kind == ConfigNode::Kind::kScalar ? choice.find(c->scalar) : nullptr;
      if (!o) bad(*c, key_path(key), option_names(choice));
      tag = o->tag;
    }
    select_alternative(tag, alt, choice, tag);
    ChoiceRead r{key, choice.find(tag)->name, alt.index(), &alternative_keys<Variant>(), {}, {}};
    for (const auto& o : choice.options) r.options.emplace_back(o.name, o.alternative);
    for (const char* l : choice.labels) r.labels.emplace_back(l);
    choices_.push_back(std::move(r));
    deferred_.push_back(
        [this, &alt] { std::visit([this](auto& a) { visit_alternative(*this, a); }, alt); });
  }
  /// A data file named by a path relative to the config file that names it, read into `data`
  /// (scenario_io.cpp: one overload per kind of file).
  void input(const char* key, std::string& path, WindSeries& data);
  void input(const char* key, std::string& path, SampledPath& data);
  /// Reads what one_of deferred, then refuses the keys nobody declared.
  void finish() {
    while (!deferred_.empty()) {
      auto f = std::move(deferred_.front());
      deferred_.erase(deferred_.begin());
      f();
    }
    for (const auto& [k, v] : n_.map) {
      if (std::find(known_.begin(), known_.end(), k) != known_.end()) continue;
      for (const auto& c : choices_) c.refuse_another_alternatives_key(*this, k, v);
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
  /// The keys declared here so far (read or not).
  const std::vector<std::string>& known() const { return known_; }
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

  /// The sequence at `key` for a list; null when it is absent (`out` kept) or null (`out`
  /// emptied). `out` is emptied when a list is given.
  template <class T>
  const ConfigNode* list_node(const char* key, const std::string& expected, std::vector<T>& out) {
    const ConfigNode* c = get(key);
    if (!c) return nullptr;
    out.clear();
    if (is_null(*c)) return nullptr;
    if (c->kind != ConfigNode::Kind::kSeq) bad(*c, key_path(key), expected);
    return c;
  }

  /// What finish() needs of each choice read here to name another alternative's key.
  struct ChoiceRead {
    const char* tag_key;
    const char* chosen_name;
    std::size_t chosen;
    const std::vector<std::vector<std::string>>* keys;  // per alternative
    std::vector<std::pair<std::string, std::size_t>> options;
    std::vector<std::string> labels;
    /// ConfigError when `key` (found at `n`) is one of another alternative's keys: which
    /// alternatives have it, the chosen one, and every key accepted here.
    void refuse_another_alternatives_key(const Reader& r, const std::string& key,
                                         const ConfigNode& n) const;
  };

  const ConfigNode& n_;
  std::string path_;
  Locations& loc_;
  std::vector<std::string> known_;
  std::vector<ChoiceRead> choices_;
  std::vector<std::function<void()>> deferred_;
};

class Writer {
 public:
  explicit Writer(YAML::Emitter& e) : e_(e) {}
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
  void operator()(const char* key, std::vector<double>& v, Check = finite()) {
    e_ << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (double x : v) e_ << format_double(x);
    e_ << YAML::EndSeq;
  }
  void operator()(const char* key, std::vector<Vec3>& v, Check = finite()) {
    e_ << YAML::Key << key << YAML::Value << YAML::BeginSeq;
    for (const Vec3& p : v)
      e_ << YAML::Flow << YAML::BeginSeq << format_double(p.x()) << format_double(p.y())
         << format_double(p.z()) << YAML::EndSeq;
    e_ << YAML::EndSeq;
  }
  /// The matrix when it is given, otherwise the 3 numbers.
  void operator()(const char* key, Vec3& diagonal, std::optional<Mat3>& full, Check c) {
    if (!full) {
      (*this)(key, diagonal, c);
      return;
    }
    e_ << YAML::Key << key << YAML::Value << YAML::BeginSeq;
    for (int i = 0; i < 3; ++i) {
      e_ << YAML::Flow << YAML::BeginSeq;
      for (int j = 0; j < 3; ++j) e_ << format_double((*full)(i, j));
      e_ << YAML::EndSeq;
    }
    e_ << YAML::EndSeq;
  }
  /// A list of mappings (null when empty).
  template <class S>
  void list(const char* key, std::vector<S>& items) {
    e_ << YAML::Key << key << YAML::Value;
    if (items.empty()) {
      e_ << YAML::Null;
      return;
    }
    e_ << YAML::BeginSeq;
    for (S& item : items) {
      e_ << YAML::BeginMap;
      Writer w(e_);
      visit(w, item);
      w.flush();
      e_ << YAML::EndMap;
    }
    e_ << YAML::EndSeq;
  }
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
    auto outer = std::move(deferred_);
    deferred_.clear();
    visit(*this, s);
    flush();
    deferred_ = std::move(outer);
    e_ << YAML::EndMap;
  }
  /// The tag where it is declared; the chosen alternative's keys after the section's other keys
  /// (and only those: a dump shows the chosen alternative alone).
  template <class Tag, class Variant>
  void one_of(const char* key, Tag& tag, Variant& alt, const Choice<Tag>& choice) {
    const auto* o = choice.find(tag);
    if (!o || o->alternative != alt.index())
      throw std::logic_error(std::string("dump: the tag '") + key +
                             "' and the alternative it selects disagree (a struct edited in "
                             "code without its select())");
    e_ << YAML::Key << key << YAML::Value << o->name;
    deferred_.push_back(
        [this, &alt] { std::visit([this](auto& a) { visit_alternative(*this, a); }, alt); });
  }
  template <class Data>
  void input(const char* key, std::string& path, Data&) {
    (*this)(key, path);
  }
  /// Emits what one_of deferred (a section does it at its end).
  void flush() {
    while (!deferred_.empty()) {
      auto f = std::move(deferred_.front());
      deferred_.erase(deferred_.begin());
      f();
    }
  }

 private:
  YAML::Emitter& e_;
  std::vector<std::function<void()>> deferred_;
};

/// The cross-field checks of a scenario whose keys were read at `loc` (scenario_checks.cpp);
/// throws ConfigError naming the key and where it was read.
void check_scenario_at(const Scenario& s, const Locations& loc);

}  // namespace dobibs::schema
