// A visitor of the config structs (the same visit(V&, Struct&) functions as Reader and Writer)
// that hashes every key and value a dump would write, without building the YAML text: the
// identity of a resolved configuration at a few microseconds instead of the emitter's
// milliseconds. Private to src/io.
#pragma once

#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>

#include "schema.hpp"

namespace dobibs::schema {

/// FNV-1a 64 (core/random.hpp's hash) over a byte stream that spells out each key and value:
/// key names, value bytes (doubles by their bit pattern), lengths of strings, presence of
/// optionals and section brackets, so that two configurations whose dumps differ hash apart.
class Digest {
 public:
  void operator()(const char* key, double& v, Check = finite()) {
    name(key, 'd');
    bits(v);
  }
  void operator()(const char* key, Vec3& v, Check = finite()) {
    name(key, 'v');
    for (int i = 0; i < 3; ++i) bits(v[i]);
  }
  void operator()(const char* key, bool& v) {
    name(key, 'b');
    byte(v ? 1 : 0);
  }
  void operator()(const char* key, std::string& v) {
    name(key, 's');
    text(v);
  }
  void operator()(const char* key, long& v, Check = finite()) {
    name(key, 'l');
    integer(static_cast<std::uint64_t>(v));
  }
  void operator()(const char* key, std::uint64_t& v) {
    name(key, 'u');
    integer(v);
  }
  void operator()(const char* key, std::vector<double>& v, Check = finite()) {
    name(key, '[');
    integer(v.size());
    bytes(v.data(), v.size() * sizeof(double));
  }
  void operator()(const char* key, std::vector<Vec3>& v, Check = finite()) {
    name(key, 'p');
    integer(v.size());
    for (const Vec3& x : v) bytes(x.data(), 3 * sizeof(double));
  }
  /// 3 numbers or a 3 x 3 matrix: the 3 numbers exactly as a Vec3 key when no matrix is given.
  void operator()(const char* key, Vec3& diagonal, std::optional<Mat3>& full, Check c) {
    if (!full) {
      (*this)(key, diagonal, c);
      return;
    }
    name(key, 'm');
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) bits((*full)(i, j));
  }
  /// A list of mappings: its length, then each item's keys.
  template <class S>
  void list(const char* key, std::vector<S>& items) {
    name(key, '(');
    integer(items.size());
    for (S& item : items) {
      byte('{');
      visit(*this, item);
      byte('}');
    }
    byte(')');
  }
  template <class T>
  void operator()(const char* key, std::optional<T>& v, Check c = finite()) {
    if (!v) {
      name(key, '0');
      return;
    }
    if constexpr (std::is_same_v<T, double> || std::is_same_v<T, Vec3>)
      (*this)(key, *v, c);
    else
      (*this)(key, *v);
  }
  /// The value's config name, as Writer writes it (nothing when no name matches).
  template <class E>
  void choice(const char* key, E& v, const Names<E>& names) {
    name(key, 'c');
    for (const auto& [n, e] : names)
      if (e == v) text(n);
  }
  template <class S>
  void section(const char* key, S& s) {
    name(key, '{');
    visit(*this, s);
    byte('}');
  }
  /// A "one of N": the tag's config name, then the chosen alternative's keys (as Writer
  /// writes them; nothing but the bracket when the tag names no option).
  template <class Tag, class Variant>
  void one_of(const char* key, Tag& tag, Variant& alt, const Choice<Tag>& choice) {
    name(key, '<');
    const auto* o = choice.find(tag);
    text(o ? o->name : "");
    std::visit([this](auto& a) { visit_alternative(*this, a); }, alt);
    byte('>');
  }
  /// A data file: its content (a wind CSV's samples), not its path, so that the same series
  /// found at another path is the same configuration and an edited file is another one.
  void input(const char* key, std::string&, WindSeries& series) {
    name(key, 'x');
    integer(series.t.size());
    bytes(series.t.data(), series.t.size() * sizeof(double));
    integer(series.w.size());
    for (const Vec3& w : series.w) bytes(w.data(), 3 * sizeof(double));
  }
  /// A reference CSV: its samples (t, p, yaw, the derivative columns), not its path.
  void input(const char* key, std::string&, SampledPath& path) {
    name(key, 'y');
    integer(path.t.size());
    bytes(path.t.data(), path.t.size() * sizeof(double));
    integer(path.p.size());
    for (const Vec3& p : path.p) bytes(p.data(), 3 * sizeof(double));
    integer(path.yaw.size());
    bytes(path.yaw.data(), path.yaw.size() * sizeof(double));
    for (const auto& column : path.derivatives) {
      integer(column.size());
      for (const Vec3& d : column) bytes(d.data(), 3 * sizeof(double));
    }
  }
  std::uint64_t value() const { return h_; }

 private:
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h_ = (h_ ^ c[i]) * 0x100000001b3ULL;
  }
  void byte(unsigned char c) { bytes(&c, 1); }
  void integer(std::uint64_t v) { bytes(&v, sizeof v); }
  void bits(double v) {
    std::uint64_t u;
    std::memcpy(&u, &v, sizeof u);
    integer(u);
  }
  void text(std::string_view s) {
    integer(s.size());
    bytes(s.data(), s.size());
  }
  void name(const char* key, char kind) {
    text(key);
    byte(static_cast<unsigned char>(kind));
  }
  std::uint64_t h_ = 0xcbf29ce484222325ULL;
};

}  // namespace dobibs::schema
