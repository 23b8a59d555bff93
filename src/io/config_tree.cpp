// Config trees: nodes that remember their origin, `base:` chains and section files, merging,
// dotted-path assignment and command-line overrides, and the one rule of "one of N" sections
// on trees (drop_old_alternative). Parsing YAML within the
// limits is yaml_parse.cpp; reading input files safely is input_files.cpp.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <unordered_set>

#include "dobibs/core/interrupt.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/input_file.hpp"

namespace dobibs {

namespace fs = std::filesystem;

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

// Limits on a dotted --set path (docs/configuration.md, "Limits"); the document limits are in
// yaml_parse.cpp.
constexpr size_t kMaxPathParts = 64;  // parts of a dotted --set path

}  // namespace

std::optional<std::size_t> ChoiceSection::alternative(const std::string& name) const {
  for (const auto& [n, a] : options)
    if (n == name) return a;
  return std::nullopt;
}

void drop_old_alternative(ConfigNode& section, const ChoiceSection& c, const ConfigNode& tag) {
  if (section.kind != ConfigNode::Kind::kMap || tag.kind != ConfigNode::Kind::kScalar) return;
  const auto to = c.alternative(tag.scalar);
  if (!to) return;  // an unknown tag: the loader names it
  const ConfigNode* old = section.find(c.tag);
  const auto from =
      old ? (old->kind == ConfigNode::Kind::kScalar ? c.alternative(old->scalar) : std::nullopt)
          : c.alternative(c.default_tag);
  auto declares = [&](std::size_t a, const std::string& k) {
    const auto& keys = c.alternative_keys[a];
    return std::find(keys.begin(), keys.end(), k) != keys.end();
  };
  auto declared = [&](const std::string& k) {
    for (std::size_t a = 0; a < c.alternative_keys.size(); ++a)
      if (declares(a, k)) return true;
    return false;
  };
  std::erase_if(section.map, [&](const auto& kv) {
    const std::string& k = kv.first;
    if (std::find(c.common.begin(), c.common.end(), k) != c.common.end() || !declared(k))
      return false;
    return !declares(*to, k) || (from && *from != *to && declares(*from, k));
  });
}

namespace {

// Limits on the files one tree is built from (docs/configuration.md, "Limits on input"): a
// chain of `base:` files and section files nests at most kMaxIncludeDepth files deep (the
// recursion below is bounded by it), and one tree reads at most kMaxIncludedFiles files and
// kMaxIncludedBytes bytes in all, so that a file listing the same base twice at every level
// (2^n reads) fails fast instead of running for hours.
constexpr size_t kMaxIncludeDepth = 64;
constexpr size_t kMaxIncludedFiles = 256;
constexpr size_t kMaxIncludedBytes = size_t{16} << 20;

/// What one load_tree has read so far: the chain of files being loaded (canonical names, for
/// cycles and the depth), and the files and bytes read in all.
struct IncludeBudget {
  std::vector<std::string> stack;
  size_t files = 0, bytes = 0;
};

std::string include_chain(const std::vector<std::string>& stack, size_t keep) {
  std::string chain;
  if (stack.size() <= 2 * keep) {
    for (const auto& s : stack) chain += s + " -> ";
    return chain;
  }
  for (size_t i = 0; i < keep; ++i) chain += stack[i] + " -> ";
  chain += "... (" + std::to_string(stack.size() - 2 * keep) + " more) -> ";
  for (size_t i = stack.size() - keep; i < stack.size(); ++i) chain += stack[i] + " -> ";
  return chain;
}

// `text_in`, when set, is the document's text (path only names it; includes resolve against
// the current directory when the path has no directory part).
ConfigNode load_tree_impl(const std::string& path, IncludeBudget& budget,
                          const std::string* text_in = nullptr) {
  auto& stack = budget.stack;
  std::error_code ec;
  const fs::path canon = fs::weakly_canonical(fs::absolute(path), ec);
  const std::string key = canon.string();
  if (std::find(stack.begin(), stack.end(), key) != stack.end())
    throw ConfigError(path + ": circular include (" + include_chain(stack, 8) + key + ")");
  if (stack.size() >= kMaxIncludeDepth)
    throw ConfigError(path + ": base: and section files nested too deep: more than " +
                      std::to_string(kMaxIncludeDepth) + " files (limit; " +
                      include_chain(stack, 2) + key + ")");
  check_interrupt("loading the configuration");
  std::string text = text_in ? *text_in : read_text_file(path);
  budget.bytes += text.size();
  if (++budget.files > kMaxIncludedFiles || budget.bytes > kMaxIncludedBytes)
    throw ConfigError(
        path + ": too many included files: more than " + std::to_string(kMaxIncludedFiles) +
        " base: and section files, or " + std::to_string(kMaxIncludedBytes >> 20) +
        " MiB, read for one configuration (limit; " + (stack.empty() ? path : stack.front()) +
        " includes the same files many times?)");
  stack.push_back(key);
  ConfigNode n = parse_yaml(text, path);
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
    // Sections (not plain keys) may be given as the name of a file holding the mapping.
    const auto& sections = scenario_sections();
    if (std::find(sections.begin(), sections.end(), k) == sections.end()) continue;
    const std::string& f = v.scalar;
    // A non-empty stem before the suffix: "v.yml" and "v.yaml" are names, ".yml" is not.
    const bool yaml_name =
        (f.size() > 5 && f.ends_with(".yaml")) || (f.size() > 4 && f.ends_with(".yml"));
    if (!yaml_name)
      throw ConfigError(v.where() + ": " + k +
                        ": expected a mapping or a file name ending in "
                        ".yaml, got '" +
                        f + "'");
    v = load_tree_impl(resolve(v, k), budget);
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
    for (const auto* e : bases) merge_into(result, load_tree_impl(resolve(*e, "base"), budget));
    n.map.erase(std::remove_if(n.map.begin(), n.map.end(),
                               [](const auto& kv) { return kv.first == "base"; }),
                n.map.end());
  }
  merge_into(result, n);
  stack.pop_back();
  return result;
}

}  // namespace

ConfigNode load_tree_section(const std::string& path) { return load_tree(path); }

ConfigNode load_tree(const std::string& path) {
  IncludeBudget budget;
  return load_tree_impl(path, budget);
}

ConfigNode load_tree_text(const std::string& text, const std::string& name) {
  IncludeBudget budget;
  return load_tree_impl(name, budget, &text);
}

namespace {

std::string child_path(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

/// merge_into for the node at dotted `path` of a scenario tree.
void merge_at(ConfigNode& base, const ConfigNode& over, const std::string& path) {
  if (base.kind != ConfigNode::Kind::kMap || over.kind != ConfigNode::Kind::kMap) {
    base = over;
    return;
  }
  if (const ChoiceSection* c = find_choice_section(path))
    if (const ConfigNode* t = over.find(c->tag)) drop_old_alternative(base, *c, *t);
  for (const auto& [k, v] : over.map) {
    if (ConfigNode* b = base.find(k))
      merge_at(*b, v, child_path(path, k));
    else
      base.map.emplace_back(k, v);
  }
}

}  // namespace

void merge_into(ConfigNode& base, const ConfigNode& over) { merge_at(base, over, ""); }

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
  if (keys.size() > kMaxPathParts)
    throw ConfigError(context.substr(0, 200) + ": the key path's nesting is too deep: more than " +
                      std::to_string(kMaxPathParts) + " parts (limit)");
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
      const std::string parent = path.substr(0, path.size() - keys[i].size() - (i ? 1 : 0));
      if (const ChoiceSection* cs = find_choice_section(parent); cs && cs->tag == keys[i]) {
        drop_old_alternative(*n, *cs, v);
        c = n->find(keys[i]);  // the erase moved the entries
      }
      if (c->kind == ConfigNode::Kind::kMap && v.kind == ConfigNode::Kind::kMap)
        merge_at(*c, v, path);
      else
        *c = v;
    }
    n = c;
  }
}

namespace {
/// Whether an assignment sets the tag of a choice section: a tag's own path, or a mapping that
/// holds a tag at its place below `path`.
bool sets_a_tag(const std::string& path, const ConfigNode& value) {
  for (const auto& c : choice_sections()) {
    const std::string tag_path = child_path(c.path, c.tag);
    if (path == tag_path) return true;
    if (value.kind != ConfigNode::Kind::kMap || !tag_path.starts_with(path + ".")) continue;
    const ConfigNode* n = &value;
    std::stringstream rest(tag_path.substr(path.size() + 1));
    for (std::string k; n && std::getline(rest, k, '.');)
      n = n->kind == ConfigNode::Kind::kMap ? n->find(k) : nullptr;
    if (n) return true;
  }
  return false;
}
}  // namespace

void set_paths(ConfigNode& root, const std::vector<Assignment>& assignments) {
  for (const bool tags : {true, false})
    for (const auto& a : assignments)
      if (sets_a_tag(a.path, a.value) == tags) set_path(root, a.path, a.value, a.context);
}

/// Text with control characters shown as \n, \r, \xNN (for messages).
std::string escaped_text(const std::string& text) {
  std::string out;
  for (const unsigned char c : text) {
    if (c == '\n')
      out += "\\n";
    else if (c == '\r')
      out += "\\r";
    else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else
      out += static_cast<char>(c);
  }
  return out;
}

namespace {
Assignment parse_override(const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set '" + assignment + "': expected key.path=value");
  const std::string path = assignment.substr(0, eq);
  for (const char c : assignment)
    if (c == '\n' || c == '\r' || c == '\0')
      throw ConfigError("--set " + escaped_text(path) +
                        ": the assignment contains a newline or line "
                        "break (control character); a --set value is one line");
  if (const std::string shown = visible_text(path); shown != path)
    throw ConfigError("--set " + shown +
                      ": the key path contains an invisible or control character (shown as "
                      "\\u{...} or \\xNN); expected plain names separated by '.'");
  ConfigNode v = parse_yaml(assignment.substr(eq + 1), "--set " + path);
  v.line = 0;
  return {path, std::move(v), "--set '" + assignment + "'"};
}
}  // namespace

void apply_override(ConfigNode& root, const std::string& assignment) {
  const Assignment a = parse_override(assignment);
  set_path(root, a.path, a.value, a.context);
}

void apply_overrides(ConfigNode& root, const std::vector<std::string>& assignments) {
  std::vector<Assignment> list;
  for (const auto& s : assignments) list.push_back(parse_override(s));
  set_paths(root, list);
}

namespace {
YAML::Node to_yaml_node(const ConfigNode& c) {
  switch (c.kind) {
    case ConfigNode::Kind::kNull:
      return YAML::Node(YAML::NodeType::Null);
    case ConfigNode::Kind::kScalar:
      return YAML::Node(c.scalar);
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

}  // namespace dobibs
