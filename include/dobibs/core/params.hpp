// The vocabulary in which a config struct declares its schema beside its fields (as Drake's
// structs do with Serialize): one `template <class V> void visit(V& v, Struct& p)` listing each
// key once with its range check, enum spellings, and for a "one of N" section the tag options
// that select an alternative of a std::variant. Nothing here knows YAML: the loader and the
// dumper (src/io/schema.hpp) are visitors. Checks a single key's range cannot state are a
// struct's `check` function, which throws ParamError naming the key within its section.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace dobibs {

/// The range a number (or each element of a vec3) must lie in.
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

/// The config spellings of an enum, in the order messages list them.
template <class E>
using Names = std::vector<std::pair<const char*, E>>;

/// The index of the alternative T of a std::variant (a compile error if T is not one).
template <class Variant, class T>
struct alternative_index;
template <class T, class... P>
struct alternative_index<std::variant<P...>, T> {
  static constexpr std::size_t value = [] {
    constexpr bool same[] = {std::is_same_v<T, P>...};
    for (std::size_t i = 0; i < sizeof...(P); ++i)
      if (same[i]) return i;
    return sizeof...(P);
  }();
  static_assert(value < sizeof...(P), "not an alternative of the variant");
};
template <class Variant, class T>
inline constexpr std::size_t alternative_index_v = alternative_index<Variant, T>::value;

/// A "one of N" section: its tag key names one of `options`, and each option selects one
/// alternative of the section's std::variant (several options may select the same one: they
/// share its keys). `labels` (optional, one per alternative) name the alternatives in messages.
/// Declared in a section's visit as `v.one_of("model", p.model, p.params, kChoice)`; the
/// alternative's keys are those of `visit_alternative(v, alternative)`.
template <class Tag>
struct Choice {
  struct Option {
    const char* name;         ///< the tag's spelling in configs, e.g. "dryden"
    Tag tag;                  ///< its value in the struct
    std::size_t alternative;  ///< the index of the variant alternative it selects
  };
  std::vector<Option> options;
  std::vector<const char*> labels;

  /// The option of a tag value (the first, if several spell it); nullptr if none.
  const Option* find(const Tag& t) const {
    for (const auto& o : options)
      if (o.tag == t) return &o;
    return nullptr;
  }
  const Option* find(const std::string& name) const {
    for (const auto& o : options)
      if (name == o.name) return &o;
    return nullptr;
  }
};

/// A choice whose tag is the alternative's index (one spelling per alternative, no enum):
/// `names` in the order of the variant's alternatives.
template <class Variant, std::size_t N>
Choice<std::size_t> index_choice(const char* const (&names)[N]) {
  static_assert(N == std::variant_size_v<Variant>, "one name per alternative, in their order");
  Choice<std::size_t> c;
  for (std::size_t i = 0; i < N; ++i) c.options.push_back({names[i], i, i});
  return c;
}

/// Where an alternative's keys sit in its choice section: by default flat beside the section's
/// common keys. An alternative whose keys live in a sub-section of its own (wind.gust.*,
/// controller.se3.*) overloads this with `v.section("gust", p)`.
template <class V, class A>
void visit_alternative(V& v, A& a) {
  visit(v, a);
}

/// The variant alternative `index` with its defaults (a value-initialised alternative).
template <class Variant, std::size_t I = 0>
Variant make_alternative(std::size_t index) {
  if constexpr (I < std::variant_size_v<Variant>) {
    if (index == I) return Variant(std::in_place_index<I>);
    return make_alternative<Variant, I + 1>(index);
  } else {
    throw std::logic_error("make_alternative: no such alternative");
  }
}

/// Selects the alternative a choice's tag `t` names: the tag is set, and the alternative starts
/// from its defaults when it changes (kept when `t` names the same one).
template <class Tag, class Variant>
void select_alternative(Tag& tag, Variant& alternative, const Choice<Tag>& choice, Tag t) {
  const auto* o = choice.find(t);
  if (!o) throw std::logic_error("select_alternative: a tag value without an option");
  tag = t;
  if (alternative.index() != o->alternative)
    alternative = make_alternative<Variant>(o->alternative);
}

/// True when `alternative` is the one `tag` selects (a struct edited in code may break this:
/// the factories refuse it rather than run another model than the tag says).
template <class Tag, class Variant>
bool consistent(const Tag& tag, const Variant& alternative, const Choice<Tag>& choice) {
  const auto* o = choice.find(tag);
  return o && o->alternative == alternative.index();
}

/// A broken cross-field rule of one config struct: `key` is the offending key's path within the
/// choice section (e.g. "gust.period", "step"); what() says what was expected. The loader adds
/// the section's path and where the key was set.
class ParamError : public std::runtime_error {
 public:
  ParamError(std::string key, const std::string& expected)
      : std::runtime_error(expected), key_(std::move(key)) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

/// Shortest decimal text that reads back to exactly the same double (dumps and messages).
inline std::string format_double(double v) {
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

}  // namespace dobibs
