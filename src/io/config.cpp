#include "dobibs/io/config.hpp"
#include "dobibs/sitl/replica.hpp"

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
                                              {"jmavsim", WindParams::Model::kJmavsim}};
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
const Names<Figure8Params::Phase> kFigure8Phases = {{"integrated", Figure8Params::Phase::kIntegrated},
                                                    {"authors", Figure8Params::Phase::kAuthors}};
const Names<IntegratorParams::Method> kMethods = {{"adams", IntegratorParams::Method::kAdams},
                                                  {"bdf", IntegratorParams::Method::kBdf}};

// The SITL replica (`sitl:`, issue 15): a preset, the ablation switches, then every parameter.
using sitl::AuthorsCodeParams;
using sitl::SitlPipelineParams;
using sitl::SitlReplicaParams;
const Names<SitlReplicaParams::Delays> kSitlDelays = {{"authors", SitlReplicaParams::Delays::kAuthors},
                                                      {"matched", SitlReplicaParams::Delays::kMatched}};
const Names<SitlReplicaParams::Rates> kSitlRates = {{"authors", SitlReplicaParams::Rates::kAuthors},
                                                    {"250hz", SitlReplicaParams::Rates::k250Hz}};
const Names<bool> kSitlEstimators = {{"lpe", false}, {"truth", true}};
const Names<SitlPipelineParams::Allocation> kSitlMixers = {
    {"px4_quad_wide", SitlPipelineParams::Allocation::kPx4QuadWide},
    {"ideal", SitlPipelineParams::Allocation::kIdeal}};
const Names<SitlPipelineParams::OutputStage> kSitlOutputs = {
    {"authors", SitlPipelineParams::OutputStage::kAuthors},
    {"ideal", SitlPipelineParams::OutputStage::kIdeal}};
const Names<AuthorsCodeParams::Reset> kSitlResets = {
    {"none", AuthorsCodeParams::Reset::kNone},
    {"every_loop_after_use", AuthorsCodeParams::Reset::kEveryLoopAfterUse},
    {"before_switch_on", AuthorsCodeParams::Reset::kBeforeSwitchOn}};
const Names<AuthorsCodeParams::ULaw> kSitlULaws = {{"stored", AuthorsCodeParams::ULaw::kStored},
                                                   {"updated", AuthorsCodeParams::ULaw::kUpdated}};
const Names<AuthorsCodeParams::ThrustOutput> kSitlThrustOutputs = {
    {"law", AuthorsCodeParams::ThrustOutput::kLaw},
    {"pid2019", AuthorsCodeParams::ThrustOutput::kPid2019}};

template <class V> void visit(V& v, sitl::JitterParams& p) {
  v("mean", p.mean, range(1e-4, 10.0));
  v("spread", p.spread, nonneg());
  v("quantum", p.quantum, nonneg());
  v("min_period", p.min_period, nonneg());
}
template <class V> void visit(V& v, sitl::JmavsimSensorParams& p) {
  v("noise_acc", p.noise_acc, nonneg());
  v("noise_gyo", p.noise_gyo, nonneg());
  v("noise_mag", p.noise_mag, nonneg());
  v("noise_prs", p.noise_prs, nonneg());
  v("gps_interval", p.gps_interval, range(1e-3, 10.0));
  v("gps_delay", p.gps_delay, range(0.0, 10.0));
  v("gps_noise_std_dev", p.gps_noise_std_dev, nonneg());
  v("gps_correlation_time", p.gps_correlation_time, range(1.0, 1e9));
}
template <class V> void visit(V& v, sitl::LpeParams& p) {
  v("gps_delay", p.gps_delay, range(0.0, 0.5));
  v("x_lp", p.x_lp, positive());
  v("acc_xy", p.acc_xy, positive());
  v("acc_z", p.acc_z, positive());
  v("bar_z", p.bar_z, positive());
  v("gps_xy", p.gps_xy, positive());
  v("gps_z", p.gps_z, positive());
  v("gps_vxy", p.gps_vxy, positive());
  v("gps_vz", p.gps_vz, positive());
  v("pn_p", p.pn_p, nonneg());
  v("pn_v", p.pn_v, nonneg());
  v("pn_b", p.pn_b, nonneg());
  v("gravity", p.gravity, range(0.0, 100.0));
}
template <class V> void visit(V& v, sitl::AttitudeQParams& p) {
  v("w_acc", p.w_acc, nonneg());
  v("w_mag", p.w_mag, nonneg());
  v("w_gyro_bias", p.w_gyro_bias, nonneg());
  v("bias_max", p.bias_max, nonneg());
  v("lp_cutoff", p.lp_cutoff, positive());
}
template <class V> void visit(V& v, sitl::OutputPathParams& p) {
  v("hover_thrust", p.hover_thrust, finite());
  v("thrust_gain", p.thrust_gain, positive());
  v("hover_normalised", p.hover_normalised, range(0.0, 1.0));
  v("thrust_min", p.thrust_min, range(0.0, 1.0));
  v("thrust_max", p.thrust_max, range(0.0, 1.0));
  v("inertia", p.inertia, positive());
  v("torque_max", p.torque_max, range(0.0, 1.0));
}
template <class V> void visit(V& v, AuthorsCodeParams& p) {
  v("enabled", p.enabled);
  v.choice("integrator_reset", p.integrator_reset, kSitlResets);
  v("integrate_then_use", p.integrate_then_use);
  v.choice("u_in_law", p.u_in_law, kSitlULaws);
  v("clamp_delta1", p.clamp_delta1, nonneg());
  v("clamp_u", p.clamp_u, nonneg());
  v("clamp_z", p.clamp_z, nonneg());
  v("dhat_clamp", p.dhat_clamp, nonneg());
  v("z_stop", p.z_stop, nonneg());
  v.choice("thrust_output", p.thrust_output, kSitlThrustOutputs);
  v("torque_extras", p.torque_extras);
  v("authors_yaw", p.authors_yaw);
  v("k_psi1", p.k_psi1, nonneg());
  v("k_psi2", p.k_psi2, nonneg());
}
template <class V> void visit(V& v, SitlReplicaParams& p) {
  v("enabled", p.enabled);
  v("preset", p.preset);
  v.choice("estimator", p.pipeline.estimator_truth, kSitlEstimators);
  v.choice("delays", p.delays, kSitlDelays);
  v.choice("rates", p.rates, kSitlRates);
  v.choice("mixer", p.pipeline.allocation, kSitlMixers);
  v.choice("output_path", p.pipeline.output_stage, kSitlOutputs);
  v("one_step_latency", p.one_step_latency);
  v("sim_step", p.pipeline.sim_step, range(1e-4, 1.0));
  v("lpe_interval", p.pipeline.lpe_interval, range(0.0, 1.0));
  v("controller_interval", p.pipeline.controller_interval, range(0.0, 1.0));
  v("gps_driver_sleep", p.pipeline.gps_driver.sleep, range(1e-3, 10.0));
  v("hover_thrust", p.pipeline.hover_thrust, positive());
  v.section("output_clock", p.pipeline.output_clock);
  v.section("sensors", p.pipeline.sensors);
  v.section("lpe", p.pipeline.lpe);
  v.section("attitude", p.pipeline.attitude);
  v.section("output", p.pipeline.output);
  v.section("code", p.code);
}

/// `sitl:` — the preset (2019 | 2020) fills every key first; the other keys override it.
void read_sitl(Reader& r, SitlReplicaParams& p) {
  const ConfigNode* c = r.get("sitl");
  if (!c) return;
  if (c->kind == ConfigNode::Kind::kMap) {
    if (const ConfigNode* pr = c->find("preset")) {
      const std::string name = node_to_string(*pr, "sitl.preset");
      if (name == "2019") p = sitl::sitl_preset_2019();
      else if (name == "2020") p = sitl::sitl_preset_2020();
      else if (!name.empty()) bad(*pr, "sitl.preset", "one of 2019, 2020");
    }
  }
  Reader sub(*c, "sitl", r.locations());
  visit(sub, p);
  sub.finish();
}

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
  v("reaction_from_command", p.reaction_from_command);
}
template <class V> void visit(V& v, DisturbanceParams& p) {
  v.choice("model", p.model, kDisturbanceModels);
  v("force", p.force, finite());
  v("linear_coefficient", p.linear_coefficient, nonneg());
  v("quadratic_coefficient", p.quadratic_coefficient, nonneg());
}
template <class V> void visit(V& v, WindParams& p) {
  v.choice("model", p.model, kWindModels);
  v("mean", p.mean, finite());
  v("time_constant", p.time_constant, positive());
  v("sigma", p.sigma, nonneg());
  v("step", p.step, range(1e-6, 100.0));
  v("initial", p.initial, finite());
  v("stationary_start", p.stationary_start);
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
  v.choice("phase", p.phase, kFigure8Phases);
  v("authors_pi", p.authors_pi, range(3.0, 3.3));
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
/// The `sitl:` section is written only when on, so that dumps of other scenarios are unchanged.
void write_sitl(Writer& w, Scenario& s) {
  if (s.sitl.enabled) w.section("sitl", s.sitl);
}

[[noreturn]] void cross_error(const Locations& loc, const std::string& key, const std::string& msg) {
  auto it = loc.find(key);
  const bool known = it != loc.end() && !it->second.empty();
  throw ConfigError((known ? it->second + ": " : std::string()) + key + ": " + msg);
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
  if (s.sitl.enabled && s.controller.mode != ControllerParams::Mode::kSampled)
    cross_error(loc, "sitl.enabled", "the SITL replica runs the controller in its pipeline: "
                                     "expected controller.mode: sampled");
  if (s.sitl.enabled && s.actuator.model != ActuatorParams::Model::kRotors)
    cross_error(loc, "sitl.enabled", "the SITL replica drives rotors: expected actuator.model: rotors");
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
  read_sitl(r, s.sitl);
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
  write_sitl(w, s);
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace dobibs
