// Strict YAML configuration: scenarios that build on one another (`base:`), sections loaded from
// shared files (a section given as a file name, e.g. `vehicle: ../vehicles/anclq2.yaml`),
// command-line overrides (`--set key.path=value`), and errors that name the file, line, key, the
// value found and what was expected.
#pragma once

#include <sys/stat.h>
#include <sys/types.h>

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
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

/// The one integer parser for seeds and counts (config keys, --seed, --shard, environment):
/// decimal digits only, at most `hi`. No sign, space, base prefix ('0x1'), exponent, '_' or
/// fraction; leading zeros are decimal ('010' is 10). nullopt otherwise (also when above hi).
std::optional<std::uint64_t> parse_decimal_uint64(const std::string& text,
                                                  std::uint64_t hi = UINT64_MAX);
/// The wording of its errors: "a non-negative integer below 2^64" (or "a decimal integer in [lo,
/// hi]").
std::string decimal_expectation(std::uint64_t lo, std::uint64_t hi);

/// Parse YAML text (file is only used in messages). Throws ConfigError on syntax errors.
ConfigNode parse_yaml(const std::string& text, const std::string& file);
/// Read and parse a file, resolving `base:` chains and section files relative to it.
ConfigNode load_tree(const std::string& path);
/// A file's text; ConfigError naming the file when it is missing or unreadable.
/// Only regular files are read (a FIFO or device fails without blocking), at most 1 MiB.
std::string read_text_file(const std::string& path);
/// ConfigError unless path is a readable regular file (opened without blocking); it is noted as
/// an input like the files read_text_file reads.
void require_regular_file(const std::string& path);
/// Text with control characters shown as \n, \r, \xNN (for messages).
std::string escaped_text(const std::string& text);
/// Whether the file `st` describes was read as an input by this process (never clobber it): the
/// same device and inode, and the same inode change time as when it was read, so that an inode
/// the system reused for a new file after an input was deleted is not taken for the input.
bool is_input_file(const struct stat& st);
/// A section file (e.g. configs/vehicles/anclq2.yaml) as a tree, with its own includes resolved.
ConfigNode load_tree_section(const std::string& path);
/// Apply one "a.b.c=value" override (value in YAML syntax) to a tree.
void apply_override(ConfigNode& root, const std::string& assignment);
/// Set the node at a dotted key path (creating sections), merging mappings.
void set_path(ConfigNode& root, const std::string& dotted, const ConfigNode& value,
              const std::string& context);
/// A section whose `type` selects one of several alternatives with different keys (a
/// std::variant in Scenario). The table is in config_tree.cpp (trajectory today); making
/// another section a variant is one row there plus read_variant/write_variant in scenario_io.cpp.
struct VariantSection {
  const char* key;           ///< top-level section, e.g. "trajectory"
  const char* default_type;  ///< the alternative a section without `type` means
};
/// The variant section called `key`, or nullptr.
const VariantSection* find_variant_section(const std::string& key);
/// True for sections whose `type` selects alternatives with different keys (trajectory).
bool is_variant_section(const std::string& key);
/// The controller section's `type` is a tagged choice of law (scenario.hpp, ControllerLaw):
/// when a merge (`base:`, a section file: the base's section) or an override (`--set
/// controller.type=...`, the sweep's `controllers:`) sets it, the keys of every other law family
/// are dropped from `controller` (the control loop's keys and the new family's stay). `type` is
/// the new type's node; nothing is dropped when it names no registered law.
void drop_other_law_keys(ConfigNode& controller, const ConfigNode& type);
/// Deep-merge `over` into `base`; a variant section whose `type` changes is replaced whole.
void merge_into(ConfigNode& base, const ConfigNode& over);

/// Build a Scenario from a tree: unknown keys, wrong types, wrong lengths and out-of-range
/// values are ConfigErrors; optional defaults that derive from other keys are resolved.
Scenario scenario_from_tree(const ConfigNode& root);
/// The cross-field checks of scenario_from_tree (metrics window within the run, sampled sensor
/// channels, start above the ground, tick and sample budgets, ...) for a Scenario however it
/// was built (in code, e.g. verify's or a bench's). Throws ConfigError naming the key.
void check_scenario(const Scenario& s);

/// One term of a run's work estimate: `count` events of one kind (from the keys `key` and
/// `duration`), each costing `weight` work units (one unit ~ a wind step).
struct WorkTerm {
  std::string key;     ///< the config key that sets the count, e.g. "wind.step"
  std::string events;  ///< "wind steps", "controller ticks", ...
  double count;
  double weight;
  double work() const { return count * weight; }
};
/// The work the run of `s` will do, term by term (docs/configuration.md, "Limits on input"):
/// wind steps, sensor samples, controller ticks, output samples, solver steps forced by
/// integrator.max_step, the SITL replica's events. check_scenario refuses a sum above
/// limits.max_work, naming the term that dominates.
std::vector<WorkTerm> work_estimate(const Scenario& s);
/// The top-level keys of a scenario file in file order, and those of them that are sections
/// (which may also be given as a file name). Derived from the schema, not listed by hand.
const std::vector<std::string>& scenario_keys();
const std::vector<std::string>& scenario_sections();
/// The names of controller.type in configs ("bs", "dob_bs", ...), in declaration order.
const std::vector<std::pair<const char*, ControllerParams::Type>>& controller_type_names();
/// load_tree + overrides + scenario_from_tree.
Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides = {});
/// The bundled paper scenario (configs/paper/scenario.yaml, compiled in).
Scenario default_scenario(const std::vector<std::string>& overrides = {});
const char* default_scenario_yaml();

/// A scenario as a config tree (its dump). Optional keys left unset in `s` (derived defaults of a
/// scenario built in code) stay unset, so overrides applied to the tree carry over to them.
ConfigNode scenario_tree(const Scenario& s);
/// scenario_tree + overrides + scenario_from_tree: the overrides go through the tree, so they
/// are checked the same way as in a file. A scenario that came out of scenario_from_tree has its
/// derived defaults resolved: they are then frozen (apply overrides to its tree instead).
Scenario with_overrides(const Scenario& s, const std::vector<std::string>& overrides);

/// The fully resolved scenario as YAML (every key, defaults included); loads back to the same.
std::string dump_scenario(const Scenario& s);
/// Identity of a resolved scenario, computed from the same schema as the dump (every key and
/// value the dump writes, doubles by their bits) in microseconds rather than the emitter's
/// milliseconds: two scenarios whose dumps differ get different digests (up to 64-bit FNV-1a
/// collisions). A wind CSV counts by its content (the series), not by its path.
std::uint64_t scenario_digest(const Scenario& s);

/// Helpers shared with the sweep loader.
double node_to_double(const ConfigNode& n, const std::string& key);
/// The one integer parser of config input: a decimal integer below 2^64, exactly (seeds).
std::uint64_t node_to_uint64(const ConfigNode& n, const std::string& key);
/// A number that is an integer in [lo, hi] (counts: seeds, traces.first).
long node_to_integer(const ConfigNode& n, const std::string& key, long lo, long hi);
std::string node_to_string(const ConfigNode& n, const std::string& key);
std::string emit_node(const ConfigNode& n);
/// One-line YAML (flow style), e.g. "[3, 4, 0]" — used in grid labels.
std::string emit_node_flow(const ConfigNode& n);

}  // namespace dobibs
