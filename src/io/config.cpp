#include "dobibs/io/config.hpp"

#include "dobibs/core/turbulence.hpp"
#include "dobibs/io/wind_csv.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

namespace dobibs {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Trees with origins
// ---------------------------------------------------------------------------------------------

const ConfigNode* ConfigNode::find(const std::string& key) const {
  for (const auto& [k, v] : map)
    if (k == key) return &v;
  return nullptr;
}
ConfigNode* ConfigNode::find(const std::string& key) {
  for (auto& [k, v] : map)
    if (k == key) return &v;
  return nullptr;
}
std::string ConfigNode::where() const {
  if (line <= 0) return file;
  return file + ":" + std::to_string(line) + ":" + std::to_string(column);
}

namespace {

ConfigNode convert(const YAML::Node& y, const std::string& file) {
  ConfigNode n;
  n.file = file;
  const auto mark = y.Mark();
  if (mark.line >= 0) {
    n.line = mark.line + 1;
    n.column = mark.column + 1;
  }
  switch (y.Type()) {
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined: n.kind = ConfigNode::Kind::kNull; break;
    case YAML::NodeType::Scalar:
      n.kind = ConfigNode::Kind::kScalar;
      n.scalar = y.Scalar();
      // An explicit "null"/"~" is a null; a quoted "null" stays a string.
      break;
    case YAML::NodeType::Sequence:
      n.kind = ConfigNode::Kind::kSeq;
      for (const auto& e : y) n.seq.push_back(convert(e, file));
      break;
    case YAML::NodeType::Map:
      n.kind = ConfigNode::Kind::kMap;
      for (const auto& kv : y) {
        const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
        if (!kv.first.IsScalar()) {
          const auto m = kv.first.Mark();
          throw ConfigError(file + ":" + std::to_string(m.line + 1) +
                            ": a mapping key must be a plain name");
        }
        for (const auto& [k, v] : n.map)
          if (k == key) {
            const auto m = kv.first.Mark();
            throw ConfigError(file + ":" + std::to_string(m.line + 1) + ":" +
                              std::to_string(m.column + 1) + ": duplicate key '" + key + "'");
          }
        ConfigNode value = convert(kv.second, file);
        if (value.kind == ConfigNode::Kind::kNull) {
          // yaml-cpp places an empty value at the next token; the key's line is the one to show.
          const auto km = kv.first.Mark();
          value.line = km.line + 1;
          value.column = km.column + 1;
        }
        n.map.emplace_back(key, std::move(value));
      }
      break;
  }
  return n;
}

std::string read_file_impl(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw ConfigError(path + ": no such file");
  if (fs::is_directory(path, ec)) throw ConfigError(path + ": is a directory, expected a YAML file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot be read");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

/// Sections whose `type` selects among alternatives with different keys (a std::variant).
bool is_variant_section(const std::string& key) { return key == "trajectory"; }

namespace {
/// The alternative a variant section names; a section without `type` is the default one.
std::string variant_type(const ConfigNode& section) {
  const ConfigNode* t = section.find("type");
  return t && t->kind == ConfigNode::Kind::kScalar ? t->scalar : "figure8";
}
}  // namespace

namespace {

// Sections that may be given as the name of a file holding the mapping.
const char* const kFileSections[] = {"vehicle",    "actuator", "disturbance", "wind",
                                     "sensors",    "controller", "trajectory", "initial",
                                     "integrator", "output",   "limits",      "metrics"};

ConfigNode load_tree_impl(const std::string& path, std::vector<std::string>& stack) {
  std::error_code ec;
  const fs::path canon = fs::weakly_canonical(fs::absolute(path), ec);
  const std::string key = canon.string();
  if (std::find(stack.begin(), stack.end(), key) != stack.end()) {
    std::string chain;
    for (const auto& s : stack) chain += s + " -> ";
    throw ConfigError(path + ": circular include (" + chain + key + ")");
  }
  stack.push_back(key);
  ConfigNode n = parse_yaml(read_file_impl(path), path);
  if (n.kind == ConfigNode::Kind::kNull)
    throw ConfigError(path + ": file is empty, expected a YAML mapping");
  if (n.kind != ConfigNode::Kind::kMap)
    throw ConfigError(n.where() + ": expected a YAML mapping at the top of the file");
  const fs::path dir = fs::path(path).parent_path();
  auto resolve = [&](const ConfigNode& ref, const std::string& key) {
    if (ref.kind != ConfigNode::Kind::kScalar || ref.scalar.empty())
      throw ConfigError(ref.where() + ": " + key + ": expected a file name, got " +
                        (ref.kind == ConfigNode::Kind::kMap ? "a mapping" : "a list or nothing"));
    const std::string p = (dir / ref.scalar).string();
    std::error_code ec2;
    if (!fs::exists(p, ec2))
      throw ConfigError(ref.where() + ": " + key + ": no such file '" + p + "'");
    return p;
  };
  // Sections given as file names.
  for (auto& [k, v] : n.map) {
    if (v.kind != ConfigNode::Kind::kScalar) continue;
    if (std::find(std::begin(kFileSections), std::end(kFileSections), k) == std::end(kFileSections))
      continue;
    const std::string& f = v.scalar;
    const bool yaml_name = f.size() > 5 && (f.ends_with(".yaml") || f.ends_with(".yml"));
    if (!yaml_name)
      throw ConfigError(v.where() + ": " + k + ": expected a mapping or a file name ending in "
                        ".yaml, got '" + f + "'");
    v = load_tree_impl(resolve(v, k), stack);
  }
  // base: one file or a list, merged in order, then this file on top.
  ConfigNode result;
  result.kind = ConfigNode::Kind::kMap;
  result.file = path;
  result.line = n.line;
  result.column = n.column;
  if (const ConfigNode* b = n.find("base")) {
    std::vector<const ConfigNode*> bases;
    if (b->kind == ConfigNode::Kind::kSeq)
      for (const auto& e : b->seq) bases.push_back(&e);
    else
      bases.push_back(b);
    for (const auto* e : bases) merge_into(result, load_tree_impl(resolve(*e, "base"), stack));
    n.map.erase(std::remove_if(n.map.begin(), n.map.end(),
                               [](const auto& kv) { return kv.first == "base"; }),
                n.map.end());
  }
  merge_into(result, n);
  stack.pop_back();
  return result;
}

}  // namespace

ConfigNode parse_yaml(const std::string& text, const std::string& file) {
  try {
    return convert(YAML::Load(text), file);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(file + ":" + std::to_string(e.mark.line + 1) + ":" +
                      std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ConfigError(file + ": YAML error: " + e.msg);
  }
}

std::string read_text_file(const std::string& path) { return read_file_impl(path); }

ConfigNode load_tree_section(const std::string& path) { return load_tree(path); }

ConfigNode load_tree(const std::string& path) {
  std::vector<std::string> stack;
  return load_tree_impl(path, stack);
}

void merge_into(ConfigNode& base, const ConfigNode& over) {
  if (base.kind != ConfigNode::Kind::kMap || over.kind != ConfigNode::Kind::kMap) {
    base = over;
    return;
  }
  for (const auto& [k, v] : over.map) {
    ConfigNode* b = base.find(k);
    if (!b) {
      base.map.emplace_back(k, v);
    } else if (is_variant_section(k) && b->kind == ConfigNode::Kind::kMap &&
               v.kind == ConfigNode::Kind::kMap && v.find("type") &&
               variant_type(*b) != variant_type(v)) {
      *b = v;  // another alternative of a variant: the old alternative's keys do not apply
    } else {
      merge_into(*b, v);
    }
  }
}

void set_path(ConfigNode& root, const std::string& path, const ConfigNode& v,
              const std::string& context) {
  std::vector<std::string> keys;
  std::stringstream ss(path);
  for (std::string k; std::getline(ss, k, '.');) {
    if (k.empty()) throw ConfigError(context + ": empty key in the path '" + path + "'");
    keys.push_back(k);
  }
  if (keys.empty() || path.back() == '.')
    throw ConfigError(context + ": empty key in the path '" + path + "'");
  ConfigNode* n = &root;
  for (size_t i = 0; i < keys.size(); ++i) {
    if (n->kind != ConfigNode::Kind::kMap) {
      if (n->kind != ConfigNode::Kind::kNull)
        throw ConfigError(context + ": '" + keys[i - 1] + "' is not a section");
      n->kind = ConfigNode::Kind::kMap;
    }
    ConfigNode* c = n->find(keys[i]);
    if (!c) {
      ConfigNode fresh;
      fresh.file = v.file;
      n->map.emplace_back(keys[i], fresh);
      c = &n->map.back().second;
    }
    if (i + 1 == keys.size()) {
      if (keys[i] == "type" && i > 0 && is_variant_section(keys[i - 1]) &&
          v.kind == ConfigNode::Kind::kScalar && variant_type(*n) != v.scalar) {
        // Another alternative of a variant section: the old alternative's keys do not apply.
        n->map.erase(std::remove_if(n->map.begin(), n->map.end(),
                                    [](const auto& kv) { return kv.first != "type"; }),
                     n->map.end());
        c = n->find("type");
      }
      const bool other_alternative =
          is_variant_section(keys[i]) && c->kind == ConfigNode::Kind::kMap &&
          v.kind == ConfigNode::Kind::kMap && v.find("type") && variant_type(*c) != variant_type(v);
      if (c->kind == ConfigNode::Kind::kMap && v.kind == ConfigNode::Kind::kMap && !other_alternative)
        merge_into(*c, v);
      else
        *c = v;
    }
    n = c;
  }
}

void apply_override(ConfigNode& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set '" + assignment + "': expected key.path=value");
  const std::string path = assignment.substr(0, eq);
  ConfigNode v = parse_yaml(assignment.substr(eq + 1), "--set " + path);
  v.line = 0;
  set_path(root, path, v, "--set '" + assignment + "'");
}

namespace {
YAML::Node to_yaml_node(const ConfigNode& c) {
  switch (c.kind) {
    case ConfigNode::Kind::kNull: return YAML::Node(YAML::NodeType::Null);
    case ConfigNode::Kind::kScalar: return YAML::Node(c.scalar);
    case ConfigNode::Kind::kSeq: {
      YAML::Node s(YAML::NodeType::Sequence);
      for (const auto& e : c.seq) s.push_back(to_yaml_node(e));
      return s;
    }
    case ConfigNode::Kind::kMap: {
      YAML::Node m(YAML::NodeType::Map);
      for (const auto& [k, v] : c.map) m[k] = to_yaml_node(v);
      return m;
    }
  }
  return {};
}
}  // namespace

std::string emit_node_flow(const ConfigNode& n) {
  YAML::Emitter e;
  e.SetSeqFormat(YAML::Flow);
  e.SetMapFormat(YAML::Flow);
  e << to_yaml_node(n);
  return e.c_str();
}

std::string emit_node(const ConfigNode& n) {
  YAML::Emitter e;
  e << to_yaml_node(n);
  return e.c_str();
}

// ---------------------------------------------------------------------------------------------
// Scalars
// ---------------------------------------------------------------------------------------------

namespace {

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

double parse_double(const ConfigNode& n, const std::string& key, bool* ok) {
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
  (void)key;
  *ok = true;
  return v;
}

}  // namespace

double node_to_double(const ConfigNode& n, const std::string& key) {
  bool ok = false;
  const double v = parse_double(n, key, &ok);
  if (!ok) bad(n, key, "a number");
  if (!std::isfinite(v)) bad(n, key, "a finite number");
  return v;
}

std::string node_to_string(const ConfigNode& n, const std::string& key) {
  if (n.kind != ConfigNode::Kind::kScalar) bad(n, key, "a string");
  return n.scalar;
}

// ---------------------------------------------------------------------------------------------
// One description of every struct, read by Reader and written by Writer.
// ---------------------------------------------------------------------------------------------

namespace {

struct Check {
  enum class Kind { kFinite, kPositive, kNonNegative, kRange } kind = Kind::kFinite;
  double lo = 0.0, hi = 0.0;
  bool ok(double x) const {
    switch (kind) {
      case Kind::kFinite: return std::isfinite(x);
      case Kind::kPositive: return x > 0.0;
      case Kind::kNonNegative: return x >= 0.0;
      case Kind::kRange: return x >= lo && x <= hi;
    }
    return false;
  }
  std::string describe() const {
    std::ostringstream o;
    switch (kind) {
      case Kind::kFinite: return "a finite number";
      case Kind::kPositive: return "a positive number";
      case Kind::kNonNegative: return "a non-negative number";
      case Kind::kRange: o << "a number in [" << lo << ", " << hi << "]"; return o.str();
    }
    return "?";
  }
};
constexpr Check finite() { return {}; }
constexpr Check positive() { return {Check::Kind::kPositive}; }
constexpr Check nonneg() { return {Check::Kind::kNonNegative}; }
constexpr Check range(double lo, double hi) { return {Check::Kind::kRange, lo, hi}; }

template <class E>
using Names = std::vector<std::pair<const char*, E>>;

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

/// Where each key was read, for cross-field checks.
using Locations = std::map<std::string, std::string>;

class Reader {
 public:
  Reader(const ConfigNode& n, std::string path, Locations& loc)
      : n_(n), path_(std::move(path)), loc_(loc) {
    if (n_.kind != ConfigNode::Kind::kMap) bad(n_, path_.empty() ? "top level" : path_, "a mapping");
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
    if (const ConfigNode* c = get(key)) out = static_cast<long>(read_integer(*c, key_path(key), chk));
  }
  void operator()(const char* key, std::uint64_t& out) {
    const ConfigNode* c = get(key);
    if (!c) return;
    const std::string& s = c->scalar;
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(s.c_str(), &end, 10);
    if (c->kind != ConfigNode::Kind::kScalar || s.empty() || *end != '\0' || errno == ERANGE ||
        !std::isdigit(static_cast<unsigned char>(s[0])))
      bad(*c, key_path(key), "a non-negative integer below 2^64");
    out = v;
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
    const double v = parse_double(c, key, &ok);
    if (!ok) bad(c, key, chk.describe());
    if (!std::isfinite(v))
      bad(c, key, chk.kind == Check::Kind::kFinite ? chk.describe()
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
  void operator()(const char* key, long& v, Check = finite()) { e_ << YAML::Key << key << YAML::Value << v; }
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

// Enum names used in configs.
const Names<ActuatorParams::Model> kActuatorModels = {{"ideal", ActuatorParams::Model::kIdeal},
                                                      {"rotors", ActuatorParams::Model::kRotors}};
const Names<DisturbanceParams::Model> kDisturbanceModels = {
    {"none", DisturbanceParams::Model::kNone},
    {"constant", DisturbanceParams::Model::kConstant},
    {"linear_drag", DisturbanceParams::Model::kLinearDrag},
    {"quadratic_drag", DisturbanceParams::Model::kQuadraticDrag}};
const Names<WindParams::Model> kWindModels = {{"none", WindParams::Model::kNone},
                                              {"constant", WindParams::Model::kConstant},
                                              {"ou", WindParams::Model::kOrnsteinUhlenbeck},
                                              {"jmavsim", WindParams::Model::kJmavsim},
                                              {"dryden", WindParams::Model::kDryden},
                                              {"von_karman", WindParams::Model::kVonKarman},
                                              {"gust", WindParams::Model::kGust},
                                              {"sinusoid", WindParams::Model::kSinusoid},
                                              {"csv", WindParams::Model::kCsv}};
const Names<TurbulenceParams::Severity> kSeverities = {
    {"light", TurbulenceParams::Severity::kLight},
    {"moderate", TurbulenceParams::Severity::kModerate},
    {"severe", TurbulenceParams::Severity::kSevere}};
const Names<GustParams::Shape> kGustShapes = {{"one_minus_cosine", GustParams::Shape::kOneMinusCosine},
                                              {"step", GustParams::Shape::kStep},
                                              {"ramp", GustParams::Shape::kRamp}};
const Names<ControllerParams::Type> kControllerTypes = {{"bs", ControllerParams::Type::kBS},
                                                        {"dob_bs", ControllerParams::Type::kDobBS},
                                                        {"ibs", ControllerParams::Type::kIBS},
                                                        {"dob_ibs", ControllerParams::Type::kDobIBS}};
const Names<ControllerParams::Mode> kModes = {{"continuous", ControllerParams::Mode::kContinuous},
                                              {"sampled", ControllerParams::Mode::kSampled}};
const Names<ControllerParams::Discretisation> kDiscretisations = {
    {"forward_euler", ControllerParams::Discretisation::kForwardEuler},
    {"adams_bashforth2", ControllerParams::Discretisation::kAdamsBashforth2}};
const Names<YawParams::Law> kYawLaws = {{"none", YawParams::Law::kNone},
                                        {"regulate", YawParams::Law::kRegulate}};
const Names<IntegratorParams::Method> kMethods = {{"adams", IntegratorParams::Method::kAdams},
                                                  {"bdf", IntegratorParams::Method::kBdf}};

template <class V> void visit(V& v, VehicleParams& p) {
  v("mass", p.mass, range(1e-3, 1e4));
  v("inertia", p.inertia, range(1e-7, 1e4));
  v("gravity", p.gravity, range(0.0, 100.0));
  v("arm_length", p.arm_length, range(1e-3, 100.0));
}
template <class V> void visit(V& v, ActuatorParams& p) {
  v.choice("model", p.model, kActuatorModels);
  v("time_constant", p.time_constant, range(1e-5, 10.0));
  v("max_rotor_thrust", p.max_rotor_thrust, positive());
  v("max_reaction_torque", p.max_reaction_torque, positive());
  v("thrust_scale", p.thrust_scale, range(1e-3, 100.0));
  v("thrust_bias", p.thrust_bias, finite());
}
template <class V> void visit(V& v, AeroParams& p) {
  v("parasitic_linear", p.parasitic_linear, range(0.0, 100.0));
  v("parasitic_quadratic", p.parasitic_quadratic, range(0.0, 100.0));
  v("rotor_drag", p.rotor_drag, range(0.0, 10.0));
  v("translational_lift", p.translational_lift, range(0.0, 100.0));
  v("axial_inflow", p.axial_inflow, range(0.0, 10.0));
}
template <class V> void visit(V& v, DisturbanceParams& p) {
  v.choice("model", p.model, kDisturbanceModels);
  v("force", p.force, finite());
  v("linear_coefficient", p.linear_coefficient, nonneg());
  v("quadratic_coefficient", p.quadratic_coefficient, nonneg());
  v.section("aero", p.aero);
}
template <class V> void visit(V& v, TurbulenceParams& p) {
  v.choice("severity", p.severity, kSeverities);
  v("altitude", p.altitude, range(0.0, 304.8));
  v("sigma", p.sigma, range(0.0, 100.0));
  v("scale_length", p.scale_length, range(1e-3, 1e5));
  v("airspeed", p.airspeed, range(0.1, 1000.0));
  v("airspeed_floor", p.airspeed_floor, range(0.1, 1000.0));
}
template <class V> void visit(V& v, GustParams& p) {
  v.choice("shape", p.shape, kGustShapes);
  v("amplitude", p.amplitude, range(-200.0, 200.0));
  v("onset", p.onset, range(0.0, 1e5));
  v("duration", p.duration, range(1e-3, 1e5));
  v("length", p.length, range(1e-3, 1e6));
  v("period", p.period, range(0.0, 1e5));
}
template <class V> void visit(V& v, SinusoidParams& p) {
  v("amplitude", p.amplitude, range(-200.0, 200.0));
  v("frequency", p.frequency, range(0.0, 1e4));
  v("phase", p.phase, finite());
}
template <class V> void visit(V& v, WindCsvParams& p) {
  v("path", p.path);
  if constexpr (std::is_same_v<V, Reader>) {
    // A relative path is relative to the config file that names it.
    const ConfigNode* c = v.node().find("path");
    if (c && !p.path.empty() && !c->file.empty() && c->file[0] != '<' && fs::path(p.path).is_relative())
      p.path = (fs::path(c->file).parent_path() / p.path).lexically_normal().string();
  }
}
template <class V> void visit(V& v, WindParams& p) {
  v.choice("model", p.model, kWindModels);
  v("mean", p.mean, finite());
  v("time_constant", p.time_constant, positive());
  v("sigma", p.sigma, nonneg());
  v("step", p.step, range(1e-6, 100.0));
  v("initial", p.initial, finite());
  v("stationary_start", p.stationary_start);
  v.section("turbulence", p.turbulence);
  v.section("gust", p.gust);
  v.section("sinusoid", p.sinusoid);
  v.section("csv", p.csv);
  if constexpr (std::is_same_v<V, Reader>)
    if (p.model == WindParams::Model::kCsv && !p.csv.path.empty()) p.csv.series = load_wind_csv(p.csv.path);
}
template <class V> void visit(V& v, SensorChannel& p) {
  v("noise_std", p.noise_std, nonneg());
  v("rate", p.rate, range(0.0, 1e5));
  v("delay", p.delay, range(0.0, 10.0));
  v("lowpass_cutoff", p.lowpass_cutoff, range(0.0, 1e5));
}
template <class V> void visit(V& v, SensorParams& p) {
  v.section("position", p.position);
  v.section("velocity", p.velocity);
  v.section("attitude", p.attitude);
  v.section("body_rate", p.body_rate);
}
template <class V> void visit(V& v, BacksteppingGains& p) {
  v("k1", p.k1, positive());
  v("k2", p.k2, positive());
  v("k3", p.k3, positive());
  v("k4", p.k4, positive());
  v("k5", p.k5, positive());
  v("k_df", p.k_df, positive());
}
template <class V> void visit(V& v, ControllerClamps& p) {
  v("enabled", p.enabled);
  v("delta1", p.delta1, positive());
  v("thrust", p.thrust, positive());
  v("z", p.z, positive());
}
template <class V> void visit(V& v, YawParams& p) {
  v.choice("law", p.law, kYawLaws);
  v("k_psi", p.k_psi, positive());
  v("k_r", p.k_r, positive());
  v("psi_d", p.psi_d, range(-M_PI, M_PI));
}
template <class V> void visit(V& v, ControllerModel& p) {
  v("mass", p.mass, range(1e-3, 1e4));
  v("inertia", p.inertia, range(1e-7, 1e4));
  v("gravity", p.gravity, range(0.0, 100.0));
}
template <class V> void visit(V& v, ControllerParams& p) {
  v.choice("type", p.type, kControllerTypes);
  v.choice("mode", p.mode, kModes);
  v("rate", p.rate, range(1e-3, 1e5));
  v.choice("discretisation", p.discretisation, kDiscretisations);
  v.section("gains", p.gains);
  v.section("clamps", p.clamps);
  v.section("yaw", p.yaw);
  v.section("model", p.model);
  v("initial_thrust", p.initial_thrust, positive());
  v("min_thrust", p.min_thrust, positive());
}
template <class V> void visit(V& v, Figure8Params& p) {
  v("A", p.A, finite());
  v("B", p.B, finite());
  v("center", p.center, finite());
  v("period_start", p.period_start, range(1e-2, 1e6));
  v("period_end", p.period_end, range(1e-2, 1e6));
  v("ramp_duration", p.ramp_duration, nonneg());
}
template <class V> void visit(V& v, HoverParams& p) { v("position", p.position, finite()); }
template <class V> void visit(V& v, CircleParams& p) {
  v("radius", p.radius, nonneg());
  v("center", p.center, finite());
  v("period", p.period, range(1e-2, 1e6));
}
template <class V> void visit(V& v, InitialState& p) {
  v("position", p.position, finite());
  v("velocity", p.velocity, finite());
  v("euler", p.euler, range(-M_PI, M_PI));
  v("body_rate", p.body_rate, finite());
}
template <class V> void visit(V& v, IntegratorParams& p) {
  v.choice("method", p.method, kMethods);
  v("rtol", p.rtol, range(1e-14, 1e-1));
  v("atol", p.atol, range(1e-16, 1.0));
  v("atol_rotor", p.atol_rotor, range(1e-16, 10.0));
  v("max_step", p.max_step, nonneg());
  v("max_steps", p.max_steps, range(1, 1e9));
}
template <class V> void visit(V& v, OutputParams& p) {
  v("rate", p.rate, range(1e-3, 1e6));
  v("path", p.path);
  v("reference_derivatives", p.reference_derivatives);
}
template <class V> void visit(V& v, LimitsParams& p) {
  v("max_tilt", p.max_tilt, range(1e-3, M_PI));
  v("ground_z", p.ground_z, finite());
  v("max_position_error", p.max_position_error, positive());
}
template <class V> void visit(V& v, MetricsParams& p) {
  v("window_start", p.window_start, nonneg());
  v("window_end", p.window_end, positive());
}

void read_trajectory(Reader& r, TrajectoryParams& t) {
  const ConfigNode* c = r.get("trajectory");
  if (!c) return;
  Reader sub(*c, "trajectory", r.locations());
  std::string type = "figure8";
  if (std::holds_alternative<HoverParams>(t)) type = "hover";
  if (std::holds_alternative<CircleParams>(t)) type = "circle";
  const std::string before = type;
  sub("type", type);
  if (type == "figure8") {
    Figure8Params p = before == type ? std::get<Figure8Params>(t) : Figure8Params{};
    visit(sub, p);
    t = p;
  } else if (type == "hover") {
    HoverParams p = before == type ? std::get<HoverParams>(t) : HoverParams{};
    visit(sub, p);
    t = p;
  } else if (type == "circle") {
    CircleParams p = before == type ? std::get<CircleParams>(t) : CircleParams{};
    visit(sub, p);
    t = p;
  } else {
    bad(*c->find("type"), "trajectory.type", "one of figure8, hover, circle");
  }
  sub.finish();
}

void write_trajectory(Writer& w, YAML::Emitter& e, TrajectoryParams& t) {
  e << YAML::Key << "trajectory" << YAML::Value << YAML::BeginMap;
  std::visit(
      [&](auto& p) {
        using P = std::decay_t<decltype(p)>;
        const char* name = std::is_same_v<P, Figure8Params> ? "figure8"
                           : std::is_same_v<P, HoverParams> ? "hover"
                                                            : "circle";
        e << YAML::Key << "type" << YAML::Value << name;
        visit(w, p);
      },
      t);
  e << YAML::EndMap;
}

template <class V> void visit_top(V& v, Scenario& s) {
  v("name", s.name);
  v("seed", s.seed);
  v("duration", s.duration, range(1e-3, 1e5));
  v.section("vehicle", s.vehicle);
  v.section("actuator", s.actuator);
  v.section("disturbance", s.disturbance);
  v.section("wind", s.wind);
  v.section("sensors", s.sensors);
  v.section("controller", s.controller);
}
template <class V> void visit_rest(V& v, Scenario& s) {
  v.section("initial", s.initial);
  v.section("integrator", s.integrator);
  v.section("output", s.output);
  v.section("limits", s.limits);
  v.section("metrics", s.metrics);
}

[[noreturn]] void cross_error(const Locations& loc, const std::string& key, const std::string& msg) {
  auto it = loc.find(key);
  const bool known = it != loc.end() && !it->second.empty();
  throw ConfigError((known ? it->second + ": " : std::string()) + key + ": " + msg);
}

void check_wind_models(const WindParams& w, const Locations& loc) {
  using M = WindParams::Model;
  if (w.model == M::kCsv && w.csv.path.empty())
    cross_error(loc, "wind.csv.path", "expected a CSV file name (t,wn,we,wd) for wind.model csv");
  if (w.initial && w.model != M::kOrnsteinUhlenbeck && w.model != M::kJmavsim)
    cross_error(loc, "wind.initial", "expected null: an initial wind applies to wind.model ou and jmavsim only");
  if (w.model == M::kGust && w.gust.period > 0.0 && w.gust.shape != GustParams::Shape::kOneMinusCosine)
    cross_error(loc, "wind.gust.period", "expected 0: only the one_minus_cosine gust repeats");
  const double d = w.gust.length ? *w.gust.length / turbulence_airspeed(w.turbulence, w.mean) : w.gust.duration;
  if (w.model == M::kGust && w.gust.period > 0.0 && w.gust.period < d)
    cross_error(loc, "wind.gust.period", "expected a period of at least the gust duration (" + format_double(d) + " s)");
  if (w.model == M::kDryden || w.model == M::kVonKarman) {
    // The filters' fastest time constant is ~0.1 L / V; the exact discretisation holds for any
    // step, but a step far beyond L / V samples the gust too coarsely to mean anything.
    const TurbulenceScales sc = resolve_scales(w.turbulence);
    const double T = sc.length.minCoeff() / turbulence_airspeed(w.turbulence, w.mean);
    if (w.step > T)
      cross_error(loc, "wind.step", "expected a step below the shortest turbulence time scale L/V = " +
                                        format_double(T) + " s");
  }
}

void check_scenario(const Scenario& s, const Locations& loc) {
  const double T = s.duration;
  if (s.metrics.window_start >= T)
    cross_error(loc, "metrics.window_start",
                "expected a time before the end of the run (duration " + format_double(T) +
                    " s), got " + format_double(s.metrics.window_start) +
                    (loc.count("metrics.window_start") ? "" : " (the default; set metrics.window_start)"));
  if (s.metrics.window_end) {
    if (*s.metrics.window_end > T + 1e-9)
      cross_error(loc, "metrics.window_end",
                  "expected a time within the run (<= duration " + format_double(T) + " s), got " +
                      format_double(*s.metrics.window_end));
    if (*s.metrics.window_end <= s.metrics.window_start)
      cross_error(loc, "metrics.window_end", "expected a time after metrics.window_start");
  }
  const SensorChannel* ch[4] = {&s.sensors.position, &s.sensors.velocity, &s.sensors.attitude,
                                &s.sensors.body_rate};
  const char* names[4] = {"position", "velocity", "attitude", "body_rate"};
  for (int i = 0; i < 4; ++i) {
    const std::string base = std::string("sensors.") + names[i];
    if (ch[i]->rate == 0.0 && (ch[i]->noise_std.maxCoeff() > 0.0 || ch[i]->delay > 0.0 ||
                               ch[i]->lowpass_cutoff > 0.0))
      cross_error(loc, base + ".rate",
                  "expected a positive sample rate when noise, delay or low-pass is set (white "
                  "noise and delay need a sampled channel), got 0");
    if (ch[i]->rate > 0.0 && ch[i]->lowpass_cutoff >= ch[i]->rate / 2.0)
      cross_error(loc, base + ".lowpass_cutoff", "expected a cutoff below half the sample rate");
  }
  if (s.limits.ground_z && s.initial.position.z() >= *s.limits.ground_z)
    cross_error(loc, "initial.position",
                "expected a start above the ground (z < limits.ground_z = " +
                    format_double(*s.limits.ground_z) + " in NED)");
  if (s.controller.mode == ControllerParams::Mode::kSampled && s.controller.rate * T > 1e8)
    cross_error(loc, "controller.rate", "rate x duration exceeds 1e8 controller ticks");
  if (s.output.rate * T > 1e7)
    cross_error(loc, "output.rate", "rate x duration exceeds 1e7 output samples");
  if (s.output.path.empty()) cross_error(loc, "output.path", "expected a file name, got ''");
  if (s.wind.model == WindParams::Model::kJmavsim && s.wind.step >= s.wind.time_constant)
    cross_error(loc, "wind.step", "expected a step below wind.time_constant for the jmavsim recurrence");
  check_wind_models(s.wind, loc);
  if (s.controller.initial_thrust && s.controller.initial_thrust <= s.controller.min_thrust)
    cross_error(loc, "controller.initial_thrust",
                "expected a thrust above controller.min_thrust (default: the controller model's "
                "m g), got " + format_double(*s.controller.initial_thrust));
}

}  // namespace

Scenario scenario_from_tree(const ConfigNode& root) {
  Scenario s;
  Locations loc;
  Reader r(root, "", loc);
  visit_top(r, s);
  read_trajectory(r, s.trajectory);
  visit_rest(r, s);
  r.finish();
  // Derived defaults, resolved before the checks (so that they are checked too) and so that
  // dump-config shows what runs.
  if (!s.controller.model.mass) s.controller.model.mass = s.vehicle.mass;
  if (!s.controller.model.inertia) s.controller.model.inertia = s.vehicle.inertia;
  if (!s.controller.model.gravity) s.controller.model.gravity = s.vehicle.gravity;
  if (!s.controller.initial_thrust) {
    s.controller.initial_thrust = *s.controller.model.mass * *s.controller.model.gravity;
    if (!loc.count("controller.initial_thrust"))
      loc["controller.initial_thrust"] = loc.count("vehicle.gravity") ? loc["vehicle.gravity"] : "";
  }
  check_scenario(s, loc);
  if (!s.metrics.window_end) s.metrics.window_end = s.duration;
  return s;
}

Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides) {
  ConfigNode tree = load_tree(path);
  for (const auto& o : overrides) apply_override(tree, o);
  return scenario_from_tree(tree);
}

const char* default_scenario_yaml() {
  static const std::string text = [] {
    Scenario s;
    return dump_scenario(s);
  }();
  return text.c_str();
}

Scenario default_scenario(const std::vector<std::string>& overrides) {
  ConfigNode tree = parse_yaml(default_scenario_yaml(), "<bundled paper scenario>");
  // The bundled scenario leaves derived defaults unset so that overrides of the vehicle carry
  // over to the controller's model, as they do for a file.
  for (const auto& o : overrides) apply_override(tree, o);
  return scenario_from_tree(tree);
}

Scenario with_overrides(const Scenario& in, const std::vector<std::string>& overrides) {
  // Derived defaults that still equal what they derive from are unset again, so that an
  // override of the vehicle or the duration carries over to them as it does in a file.
  Scenario s = in;
  auto& cm = s.controller.model;
  if (cm.mass == s.vehicle.mass) cm.mass.reset();
  if (cm.inertia == s.vehicle.inertia) cm.inertia.reset();
  if (cm.gravity == s.vehicle.gravity) cm.gravity.reset();
  if (s.controller.initial_thrust == cm.mass.value_or(s.vehicle.mass) * cm.gravity.value_or(s.vehicle.gravity))
    s.controller.initial_thrust.reset();
  if (s.metrics.window_end == s.duration) s.metrics.window_end.reset();
  ConfigNode tree = parse_yaml(dump_scenario(s), "<built-in scenario '" + s.name + "'>");
  for (const auto& o : overrides) apply_override(tree, o);
  return scenario_from_tree(tree);
}

std::string dump_scenario(const Scenario& in) {
  Scenario s = in;
  YAML::Emitter e;
  e << YAML::BeginMap;
  Writer w(e);
  visit_top(w, s);
  write_trajectory(w, e, s.trajectory);
  visit_rest(w, s);
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace dobibs
