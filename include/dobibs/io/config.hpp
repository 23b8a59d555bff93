// Strict YAML configuration: scenarios that build on one another (`base:`), sections loaded from
// shared files (a section given as a file name, e.g. `vehicle: ../vehicles/anclq2.yaml`),
// command-line overrides (`--set key.path=value`), and errors that name the file, line, key, the
// value found and what was expected.
#pragma once

#include <sys/stat.h>
#include <sys/types.h>

#include <cstddef>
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
/// The memory a tree holds [bytes, approximate: nodes, keys and scalars], for limits on how many
/// trees a command keeps (a sweep's scenarios).
std::size_t tree_bytes(const ConfigNode& n);
/// A document given as text (e.g. from Python), parsed as load_tree parses a file; `name`
/// (e.g. "<string>") is used in messages, and `base:` and section files resolve against the
/// current directory.
ConfigNode load_tree_text(const std::string& text, const std::string& name);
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
/// Apply a list of overrides (`--set` …) as one batch: set_paths.
void apply_overrides(ConfigNode& root, const std::vector<std::string>& assignments);
/// Set the node at a dotted key path (creating sections), merging mappings; a tag of a "one of
/// N" section follows the rule of choice sections (ChoiceSection).
void set_path(ConfigNode& root, const std::string& dotted, const ConfigNode& value,
              const std::string& context);
/// One dotted-path assignment (`--set`, a sweep's `set:`, `per_controller:` or grid value).
struct Assignment {
  std::string path;
  ConfigNode value;
  std::string context;  ///< where it came from, for messages
};
/// Apply assignments that come as one batch (the `--set` list of a command, one scenario's
/// `set:`, one sweep run's controller, per_controller keys and grid values): those that set the
/// tag of a choice section first, then the others, each group in order. So a key of the new
/// alternative is never dropped by a tag given after it in the same batch, whatever the order.
void set_paths(ConfigNode& root, const std::vector<Assignment>& assignments);

/// A "one of N" section of the scenario (core/params.hpp: Choice): its tag selects one
/// alternative of a std::variant, and the section's other keys are its common keys or the
/// alternatives' own. Derived from the schema (scenario_io.cpp), one entry per such section.
/// The rule, the same for every such section, wherever a tree gets a tag on top of what came
/// before (a file over its `base:` or a section file, `--set`, a sweep's `set:`, grid,
/// `controllers:` or `per_controller:`): setting the tag drops the keys that the alternative it
/// selects does not declare (another alternative's), and, when it selects another alternative
/// than the section's tag did (or, without one, its default), also the old alternative's keys.
/// The common keys stay, and so do keys of the new alternative set before the tag (a sweep's
/// scenario may set keys of several alternatives: each run reads its own) and keys no
/// alternative declares (the loader names them). An unknown tag drops nothing (the loader
/// reports it).
struct ChoiceSection {
  std::string path;                 ///< dotted path of the section, e.g. "wind"
  std::string tag;                  ///< its tag key, e.g. "model"
  std::string default_tag;          ///< the tag a section without one means
  std::vector<std::string> common;  ///< keys outside the alternatives (with the tag)
  std::vector<std::pair<std::string, std::size_t>> options;  ///< tag -> alternative index
  std::vector<std::vector<std::string>> alternative_keys;    ///< per alternative
  /// The alternative a tag selects; nullopt for an unknown tag.
  std::optional<std::size_t> alternative(const std::string& tag) const;
};
/// Every choice section (controller, disturbance, wind, trajectory, ...), in schema order.
const std::vector<ChoiceSection>& choice_sections();
/// The choice section at a dotted path, or nullptr.
const ChoiceSection* find_choice_section(const std::string& path);
/// The rule of choice sections on a tree (ChoiceSection), the one function every route goes
/// through: applied to `section` (the mapping at c.path) before it gets the tag node `tag`.
void drop_old_alternative(ConfigNode& section, const ChoiceSection& c, const ConfigNode& tag);
/// Deep-merge `over` into `base` (mappings key by key, anything else replaced); a choice
/// section's tag in `over` follows the rule of ChoiceSection first.
void merge_into(ConfigNode& base, const ConfigNode& over);

/// Build a Scenario from a tree: unknown keys, wrong types, wrong lengths and out-of-range
/// values are ConfigErrors; optional defaults that derive from other keys are resolved.
Scenario scenario_from_tree(const ConfigNode& root);
/// The cross-field checks of scenario_from_tree (metrics window within the run, sampled sensor
/// channels, start above the ground, tick and sample budgets, ...) for a Scenario however it
/// was built (in code, e.g. verify's or a bench's). Throws ConfigError naming the key.
void check_scenario(const Scenario& s);

/// One term of a run's work estimate: `count` events of one kind (from the keys `key` and
/// `duration`, and the take-off hover before t = 0), each costing `weight` work units. One unit
/// is 1/100 of a solver restart (about 30 ns of CPU on the reference machine; the weights are
/// measured costs: bench/work_estimate.cpp, docs/configuration.md).
struct WorkTerm {
  std::string key;     ///< the config key that sets the count, e.g. "wind.step"
  std::string events;  ///< "wind steps", "controller ticks", ...
  double count;
  double weight;
  /// Solver restarts per event: 1 for a stop time no denser stream already stops at (the
  /// simulator re-initialises the solver there), else 0. Their sum estimates the run's
  /// SolverStats::restarts.
  double restarts = 0.0;
  double work() const { return count * weight; }
};
/// The work the run of `s` will do, term by term (docs/configuration.md, "Limits on input"):
/// wind steps, sensor samples, controller ticks, output samples, solver steps forced by
/// integrator.max_step, the SITL replica's events, counted from the run's start (t = -hover with
/// the take-off procedure); each stop time that forces a solver restart is charged for it once
/// (streams on a common grid share their restarts). check_scenario refuses a sum above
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
