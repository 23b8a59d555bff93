// Strict YAML configuration: scenarios that build on one another (`base:`), sections loaded from
// shared files (a section given as a file name, e.g. `vehicle: ../vehicles/anclq2.yaml`),
// command-line overrides (`--set key.path=value`), and errors that name the file, line, key, the
// value found and what was expected.
#pragma once

#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "dobibs/core/scenario.hpp"

namespace dobibs {

/// Bad user input: the CLI prints what() and exits with code 2.
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& what) : std::runtime_error(what) {}
};

/// A YAML node that remembers where it came from (file and 1-based line, column).
struct ConfigNode {
  enum class Kind { kNull, kScalar, kMap, kSeq };
  // User-provided: `map` holds pairs of this still-incomplete type, which libstdc++ rejects
  // under clang for an aggregate.
  ConfigNode() {}
  Kind kind = Kind::kNull;
  std::string scalar;
  std::vector<std::pair<std::string, ConfigNode>> map;  // in file order
  std::vector<ConfigNode> seq;
  std::string file;
  int line = 0, column = 0;

  const ConfigNode* find(const std::string& key) const;
  ConfigNode* find(const std::string& key);
  /// "file:line:col" (or "file" when the position is unknown).
  std::string where() const;
};

/// Parse YAML text (file is only used in messages). Throws ConfigError on syntax errors.
ConfigNode parse_yaml(const std::string& text, const std::string& file);
/// Read and parse a file, resolving `base:` chains and section files relative to it.
ConfigNode load_tree(const std::string& path);
/// A file's text; ConfigError naming the file when it is missing or unreadable.
std::string read_text_file(const std::string& path);
/// A section file (e.g. configs/vehicles/anclq2.yaml) as a tree, with its own includes resolved.
ConfigNode load_tree_section(const std::string& path);
/// Apply one "a.b.c=value" override (value in YAML syntax) to a tree.
void apply_override(ConfigNode& root, const std::string& assignment);
/// Set the node at a dotted key path (creating sections), merging mappings.
void set_path(ConfigNode& root, const std::string& dotted, const ConfigNode& value,
              const std::string& context);
/// True for sections whose `type` selects alternatives with different keys (trajectory).
bool is_variant_section(const std::string& key);
/// Deep-merge `over` into `base`; a variant section whose `type` changes is replaced whole.
void merge_into(ConfigNode& base, const ConfigNode& over);

/// Build a Scenario from a tree: unknown keys, wrong types, wrong lengths and out-of-range
/// values are ConfigErrors; optional defaults that derive from other keys are resolved.
Scenario scenario_from_tree(const ConfigNode& root);
/// load_tree + overrides + scenario_from_tree.
Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides = {});
/// The bundled paper scenario (configs/paper/scenario.yaml, compiled in).
Scenario default_scenario(const std::vector<std::string>& overrides = {});
const char* default_scenario_yaml();

/// A scenario with overrides applied (through its YAML form, so they are checked the same way).
Scenario with_overrides(const Scenario& s, const std::vector<std::string>& overrides);

/// The fully resolved scenario as YAML (every key, defaults included); loads back to the same.
std::string dump_scenario(const Scenario& s);

/// Helpers shared with the sweep loader.
double node_to_double(const ConfigNode& n, const std::string& key);
std::string node_to_string(const ConfigNode& n, const std::string& key);
std::string emit_node(const ConfigNode& n);
/// One-line YAML (flow style), e.g. "[3, 4, 0]" — used in grid labels.
std::string emit_node_flow(const ConfigNode& n);

}  // namespace dobibs
