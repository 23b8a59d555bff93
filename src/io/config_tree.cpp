// Config trees: nodes that remember their origin, `base:` chains and section files, variant
// sections, merging, dotted-path assignment and command-line overrides. Parsing YAML within the
// limits is yaml_parse.cpp; reading input files safely is input_files.cpp.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <unordered_set>

#include "dobibs/io/config.hpp"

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

namespace {
// Sections whose `type` selects among alternatives with different keys (a std::variant in
// Scenario), with the alternative a section without `type` means. To make a section a variant:
// one row here, and read_variant/write_variant for it in scenario_io.cpp.
const VariantSection kVariantSections[] = {{"trajectory", "figure8"}};
}  // namespace

const VariantSection* find_variant_section(const std::string& key) {
  for (const auto& v : kVariantSections)
    if (key == v.key) return &v;
  return nullptr;
}

bool is_variant_section(const std::string& key) { return find_variant_section(key) != nullptr; }

namespace {
/// The alternative a variant section `key` names; a section without `type` is the default one.
std::string variant_type(const std::string& key, const ConfigNode& section) {
  const ConfigNode* t = section.find("type");
  return t && t->kind == ConfigNode::Kind::kScalar ? t->scalar
                                                   : find_variant_section(key)->default_type;
}
}  // namespace

namespace {

// `text`, when set, is the document's text (path only names it; includes resolve against the
// current directory when the path has no directory part).
ConfigNode load_tree_impl(const std::string& path, std::vector<std::string>& stack,
                          const std::string* text = nullptr) {
  std::error_code ec;
  const fs::path canon = fs::weakly_canonical(fs::absolute(path), ec);
  const std::string key = canon.string();
  if (std::find(stack.begin(), stack.end(), key) != stack.end()) {
    std::string chain;
    for (const auto& s : stack) chain += s + " -> ";
    throw ConfigError(path + ": circular include (" + chain + key + ")");
  }
  stack.push_back(key);
  ConfigNode n = parse_yaml(text ? *text : read_text_file(path), path);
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

ConfigNode load_tree_section(const std::string& path) { return load_tree(path); }

ConfigNode load_tree(const std::string& path) {
  std::vector<std::string> stack;
  return load_tree_impl(path, stack);
}

ConfigNode load_tree_text(const std::string& text, const std::string& name) {
  std::vector<std::string> stack;
  return load_tree_impl(name, stack, &text);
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
    } else if (k == "controller" && b->kind == ConfigNode::Kind::kMap &&
               v.kind == ConfigNode::Kind::kMap && v.find("type")) {
      drop_other_law_keys(*b, *v.find("type"));  // another law: the old law's keys do not apply
      merge_into(*b, v);
    } else if (is_variant_section(k) && b->kind == ConfigNode::Kind::kMap &&
               v.kind == ConfigNode::Kind::kMap && v.find("type") &&
               variant_type(k, *b) != variant_type(k, v)) {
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
      if (i == 1 && keys[0] == "controller" && keys[1] == "type") {
        drop_other_law_keys(*n, v);
        c = n->find(keys[i]);  // the erase moved the entries
      }
      if (i == 0 && keys[0] == "controller" && c->kind == ConfigNode::Kind::kMap &&
          v.kind == ConfigNode::Kind::kMap && v.find("type"))
        drop_other_law_keys(*c, *v.find("type"));
      if (keys[i] == "type" && i > 0 && is_variant_section(keys[i - 1]) &&
          v.kind == ConfigNode::Kind::kScalar && variant_type(keys[i - 1], *n) != v.scalar) {
        // Another alternative of a variant section: the old alternative's keys do not apply.
        n->map.erase(std::remove_if(n->map.begin(), n->map.end(),
                                    [](const auto& kv) { return kv.first != "type"; }),
                     n->map.end());
        c = n->find("type");
      }
      const bool other_alternative = is_variant_section(keys[i]) &&
                                     c->kind == ConfigNode::Kind::kMap &&
                                     v.kind == ConfigNode::Kind::kMap && v.find("type") &&
                                     variant_type(keys[i], *c) != variant_type(keys[i], v);
      if (c->kind == ConfigNode::Kind::kMap && v.kind == ConfigNode::Kind::kMap &&
          !other_alternative)
        merge_into(*c, v);
      else
        *c = v;
    }
    n = c;
  }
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

void apply_override(ConfigNode& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set '" + assignment + "': expected key.path=value");
  const std::string path = assignment.substr(0, eq);
  for (const char c : assignment)
    if (c == '\n' || c == '\r' || c == '\0')
      throw ConfigError("--set " + escaped_text(path) +
                        ": the assignment contains a newline or line "
                        "break (control character); a --set value is one line");
  ConfigNode v = parse_yaml(assignment.substr(eq + 1), "--set " + path);
  v.line = 0;
  set_path(root, path, v, "--set '" + assignment + "'");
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
