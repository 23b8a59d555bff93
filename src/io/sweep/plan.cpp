// The plan of a sweep: reading and checking the sweep file into a SweepSpec (load_sweep). Its
// expansion into runs (canonical order, paired seeds, groups, shards) is runs.cpp.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "../schema.hpp"
#include "dobibs/core/controller_registry.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/core/random.hpp"
#include "dobibs/io/sweep.hpp"

namespace dobibs {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void spec_error(const ConfigNode& n, const std::string& key, const std::string& what) {
  throw ConfigError(n.where() + ": " + key + ": " + what);
}

// The keys of a sweep file, in the order the "expected one of" message lists them; those a
// scenario file never has tell a sweep from a scenario (`validate`).
struct SweepKey {
  const char* name;
  bool sweep_only;
};
const SweepKey kSweepKeys[] = {{"name", false},          {"base", false},  {"controllers", true},
                               {"scenarios", true},      {"seeds", true},  {"base_seed", true},
                               {"grid", true},           {"traces", true}, {"output", false},
                               {"paper_rmse", true},     {"paired", true}, {"slurm", true},
                               {"per_controller", true}, {"laws", true}};

std::string controller_names() {
  std::string all;
  for (const auto& [n, t] : controller_type_names())
    all += (all.empty() ? "" : ", ") + std::string(n);
  return all;
}

}  // namespace

namespace {
/// Scenario and sweep names become path parts (runs/<name>/...), record lines and the SLURM job
/// name: [A-Za-z0-9._+-] only, not '.' or '..', at most 240 bytes.
void check_name(const ConfigNode& n, const std::string& key, const std::string& name) {
  constexpr size_t kMaxName = 240;
  const bool chars_ok = std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '+' ||
           c == '-';
  });
  if (name.empty() || name.size() > kMaxName || !chars_ok || name == "." || name == "..")
    spec_error(n, key,
               "expected a name of 1 to " + std::to_string(kMaxName) +
                   " characters from A-Z a-z 0-9 . _ + - (not '.' or '..'), got " +
                   (name.size() > 60 ? "a name of " + std::to_string(name.size()) + " bytes"
                                     : "'" + escaped_text(name) + "'"));
}

/// The grid and run counts in 64 bits, against their stated maxima (docs/configuration.md).
void check_counts(const SweepSpec& s) {
  std::uint64_t points = 1;
  for (const auto& a : s.grid) {
    points *= a.values.size();  // each factor <= 10 000 keys' worth of values: no overflow
    if (points > kMaxGridPoints)
      throw ConfigError(s.file + ": grid: more than " + std::to_string(kMaxGridPoints) +
                        " grid points (the product of the list lengths; limit)");
  }
  const std::uint64_t runs = s.scenarios.size() * points * static_cast<std::uint64_t>(s.seeds) *
                             s.controllers.size();  // <= 1e4 * 1e6 * 1e6 * 1e2 < 2^64
  if (runs > kMaxRuns)
    throw ConfigError(s.file + ": " + std::to_string(runs) +
                      " runs (scenarios x grid points x "
                      "seeds x controllers): more than " +
                      std::to_string(kMaxRuns) + " (limit)");
}

/// Whether two YAML values mean the same grid value: numbers by value (0.5 and 5e-1), other
/// scalars by text, lists element by element, mappings key by key.
bool same_value(const ConfigNode& a, const ConfigNode& b) {
  if (a.kind != b.kind) return false;
  switch (a.kind) {
    case ConfigNode::Kind::kNull:
      return true;
    case ConfigNode::Kind::kScalar: {
      bool ok_a = false, ok_b = false;
      const double x = schema::parse_double(a, &ok_a), y = schema::parse_double(b, &ok_b);
      return ok_a && ok_b ? x == y : a.scalar == b.scalar;
    }
    case ConfigNode::Kind::kSeq:
      if (a.seq.size() != b.seq.size()) return false;
      for (size_t i = 0; i < a.seq.size(); ++i)
        if (!same_value(a.seq[i], b.seq[i])) return false;
      return true;
    case ConfigNode::Kind::kMap:
      if (a.map.size() != b.map.size()) return false;
      for (const auto& [k, v] : a.map) {
        const ConfigNode* w = b.find(k);
        if (!w || !same_value(v, *w)) return false;
      }
      return true;
  }
  return false;
}

/// `paired.grid_reference`: a grid point index, or the grid point by value, a mapping of grid
/// keys to values ({controller.gains.k_df: 0.5}) that must match exactly one point (keys left
/// out match any value of their axis).
int grid_reference_of(const SweepSpec& s, const ConfigNode& n) {
  const int G = grid_size(s);
  if (n.kind != ConfigNode::Kind::kMap)
    return static_cast<int>(node_to_integer(n, "paired.grid_reference", 0, G - 1));
  std::vector<int> want(s.grid.size(), -1);
  for (const auto& [k, v] : n.map) {
    size_t a = 0;
    while (a < s.grid.size() && s.grid[a].key != k) ++a;
    if (a == s.grid.size()) {
      std::string keys;
      for (const auto& ax : s.grid) keys += (keys.empty() ? "" : ", ") + ax.key;
      spec_error(v, "paired.grid_reference." + k,
                 "expected a key of the sweep's grid (" + (keys.empty() ? "none" : keys) + ")");
    }
    for (size_t i = 0; i < s.grid[a].values.size() && want[a] < 0; ++i)
      if (same_value(s.grid[a].values[i], v)) want[a] = static_cast<int>(i);
    if (want[a] < 0) {
      std::string vals;
      for (const auto& t : s.grid[a].texts) vals += (vals.empty() ? "" : ", ") + t;
      spec_error(
          v, "paired.grid_reference." + k,
          "expected one of the grid's values of " + k + " (" + vals + "), got " + schema::shown(v));
    }
  }
  // The first grid point matching every given value; more than one: name the missing keys.
  int found = -1, matches = 0;
  for (int g = 0; g < G; ++g) {
    const auto idx = grid_indices(s, g);
    bool all = true;
    for (size_t a = 0; a < idx.size(); ++a) all = all && (want[a] < 0 || want[a] == idx[a]);
    if (all && matches++ == 0) found = g;
  }
  if (matches != 1) {
    std::string missing;
    for (size_t a = 0; a < s.grid.size(); ++a)
      if (want[a] < 0) missing += (missing.empty() ? "" : ", ") + s.grid[a].key;
    spec_error(n, "paired.grid_reference",
               "the values given match " + std::to_string(matches) +
                   " grid points; give a value for every grid key (missing: " + missing + ")");
  }
  return found;
}

/// A built-in law listed by its type name.
SweepController built_in(ControllerParams::Type t) {
  SweepController c;
  c.name = to_string(t);
  c.label = display_name(t);
  c.type = t;
  return c;
}

/// A law's label: what records, summaries and traces call it (Markdown and CSV cells).
void check_label(const ConfigNode& n, const std::string& key, const std::string& label) {
  constexpr size_t kMaxLabel = 80;
  const bool chars_ok = std::all_of(label.begin(), label.end(), [](char c) {
    return static_cast<unsigned char>(c) >= 0x20 && c != 0x7f && c != '|';
  });
  if (label.empty() || label.size() > kMaxLabel || !chars_ok)
    spec_error(n, key,
               "expected a label of 1 to " + std::to_string(kMaxLabel) +
                   " characters, without control characters or '|', got " +
                   (label.size() > 60 ? "a label of " + std::to_string(label.size()) + " bytes"
                                      : "'" + escaped_text(label) + "'"));
}

/// `laws: {NAME: {type: T, label: TEXT, <controller keys>}}`: each a law the sweep can list by
/// NAME. T is a built-in law's type name (or plugin) and the other keys are those of the
/// scenario's controller section for it (gains, plugin: {library, params}), or `python`: a law
/// of the Python caller (dobibs.sweep(..., laws={NAME: ...})), whose other keys (mode, rate)
/// apply to the scenario's own controller section.
std::vector<std::pair<SweepController, const ConfigNode*>> named_laws(const ConfigNode& L) {
  if (L.kind != ConfigNode::Kind::kMap)
    spec_error(L, "laws", "expected a mapping NAME: {type: ..., label: ..., <controller keys>}");
  std::vector<std::pair<SweepController, const ConfigNode*>> out;
  for (const auto& [name, e] : L.map) {
    const std::string key = "laws." + name;
    check_name(e, key, name);  // a part of run ids and trace paths
    if (find_controller(name))
      spec_error(e, key,
                 "'" + name + "' is a built-in law's name (list it in controllers as it is); " +
                     "give this law another name");
    if (e.kind != ConfigNode::Kind::kMap)
      spec_error(e, key, "expected a mapping {type: ..., label: ..., <controller keys>}");
    const ConfigNode* t = e.find("type");
    if (!t) spec_error(e, key + ".type", "expected one of " + controller_names() + ", python");
    const std::string type = node_to_string(*t, key + ".type");
    SweepController c;
    c.name = name;
    c.label = name;
    c.named = true;
    if (type == "python") {
      c.python = true;
    } else if (const ControllerEntry* ce = find_controller(type)) {
      c.type = ce->type;
    } else {
      spec_error(*t, key + ".type",
                 "expected one of " + controller_names() + ", python, got '" + type + "'");
    }
    for (const auto& [k, v] : e.map) {
      if (k == "type") continue;
      if (k == "label") {
        c.label = node_to_string(v, key + ".label");
        check_label(v, key + ".label", c.label);
        continue;
      }
      c.set.emplace_back("controller." + k, v);
    }
    out.emplace_back(std::move(c), &e);
  }
  return out;
}

/// What a Python law's run needs of its resolved scenario (as dobibs.run checks for one run).
void check_python_law(const SweepSpec& s, const RunSpec& r, const Scenario& sc) {
  const std::string where = s.file + ": laws." + s.controllers[r.controller_index].name + ": ";
  const std::string point =
      " in scenario '" + s.scenarios[r.scenario].name + "', grid point " + std::to_string(r.grid);
  if (!sc.sitl.enabled && sc.controller.mode == ControllerParams::Mode::kContinuous)
    throw ConfigError(where +
                      "a Python law runs sampled (its state advances once per step()), but "
                      "controller.mode is continuous" +
                      point + "; add 'mode: sampled' to the law");
  if (sc.sitl.enabled && sc.sitl.code.enabled)
    throw ConfigError(where +
                      "the authors' code wraps only their own law, but sitl.code.enabled is "
                      "true" +
                      point + "; set sitl.code.enabled: false");
}

}  // namespace

/// A count from the command line or the environment: parse_decimal_uint64, in [lo, hi].
std::uint64_t parse_count(const std::string& text, const std::string& what, std::uint64_t lo,
                          std::uint64_t hi) {
  const auto v = parse_decimal_uint64(text, hi);
  if (!v || *v < lo)
    throw ConfigError(what + ": expected " + decimal_expectation(lo, hi) + ", got '" +
                      escaped_text(text) + "'");
  return *v;
}

SweepSpec load_sweep(const std::string& path, const std::vector<std::string>& overrides) {
  const std::string text = read_text_file(path);
  const ConfigNode root = parse_yaml(text, path);
  if (root.kind == ConfigNode::Kind::kNull)
    throw ConfigError(path + ": file is empty, expected a sweep");
  if (root.kind != ConfigNode::Kind::kMap) throw ConfigError(root.where() + ": expected a mapping");
  SweepSpec s;
  s.file = path;
  s.overrides = overrides;
  s.text = text;
  // Scenario files relative to the sweep file, as absolute paths: the resolved scenarios (and
  // the paths they name, e.g. wind.csv.path) do not depend on the working directory, so that
  // `merge` (which reloads the sweep by its absolute path) sees the same configurations.
  const fs::path dir = fs::absolute(fs::path(path)).lexically_normal().parent_path();
  // The same strict reader as a scenario's top level: unknown keys with a "did you mean" hint.
  schema::Locations loc;
  {
    schema::Reader keys(root, "", loc);
    for (const auto& k : kSweepKeys) keys.get(k.name);
    keys.finish();
  }
  if (const auto* n = root.find("name")) {
    s.name = node_to_string(*n, "name");
    check_name(*n, "name", s.name);
  }

  // Scenario trees: a list of {name, file, set}, or one `base` file. The files are loaded (each
  // once, however many scenarios name it) and checked one by one at the end, after the keys
  // that resolving a run needs.
  std::vector<std::string> scenario_files;
  std::vector<const ConfigNode*> scenario_file_nodes;  // in root, for messages
  auto scenario_from = [&](const std::string& name, const ConfigNode& file_node,
                           const ConfigNode* set) {
    SweepScenario sc;
    sc.name = name;
    scenario_files.push_back((dir / node_to_string(file_node, "file")).string());
    scenario_file_nodes.push_back(&file_node);
    if (set) {
      if (set->kind != ConfigNode::Kind::kMap)
        spec_error(*set, "scenarios.set", "expected a mapping of key.path: value");
      sc.set = set->map;
    }
    return sc;
  };
  if (root.find("scenarios") && root.find("base"))
    spec_error(*root.find("base"), "base",
               "give either 'base' (one scenario file) or 'scenarios', not both");
  // Keys a sweep sets itself: overriding them per run would be silently ignored.
  auto reserved = [](const std::string& key) {
    return key == "controller.type" || key == "seed" || key == "name" || key == "controller";
  };
  for (const auto& o : overrides)
    if (reserved(o.substr(0, o.find('='))))
      throw ConfigError("--set '" + o +
                        "': the sweep sets this key itself (use the sweep's "
                        "controllers, seeds and scenario names)");
  if (const auto* list = root.find("scenarios")) {
    if (list->kind != ConfigNode::Kind::kSeq || list->seq.empty())
      spec_error(*list, "scenarios", "expected a non-empty list of {name, file, set}");
    for (const auto& e : list->seq) {
      if (e.kind != ConfigNode::Kind::kMap)
        spec_error(e, "scenarios[]", "expected {name, file, set}");
      bool pair_seeds = true;
      std::string seed_salt;
      {
        schema::Reader keys(e, "scenarios[]", loc);
        for (const char* k : {"name", "file", "set"}) keys.get(k);
        keys("pair_seeds", pair_seeds);
        keys("seed_salt", seed_salt);
        keys.finish();
      }
      const auto* nm = e.find("name");
      const auto* fl = e.find("file");
      if (!nm || !fl) spec_error(e, "scenarios[]", "expected both 'name' and 'file'");
      const std::string name = node_to_string(*nm, "scenarios[].name");
      check_name(*nm, "scenarios[].name", name);
      for (const auto& other : s.scenarios)
        if (other.name == name)
          spec_error(*nm, "scenarios[].name", "duplicate name '" + name + "'");
      s.scenarios.push_back(scenario_from(name, *fl, e.find("set")));
      if (e.find("pair_seeds") && e.find("seed_salt"))
        spec_error(*e.find("seed_salt"), "scenarios[].seed_salt",
                   "give either 'pair_seeds: false' or 'seed_salt', not both");
      if (e.find("seed_salt") && seed_salt.empty())
        spec_error(*e.find("seed_salt"), "scenarios[].seed_salt", "expected a non-empty text");
      s.scenarios.back().seed_salt = pair_seeds ? seed_salt : name;
    }
  } else if (const auto* b = root.find("base")) {
    s.scenarios.push_back(scenario_from("default", *b, nullptr));
  } else {
    throw ConfigError(root.where() + ": expected 'base' (a scenario file) or 'scenarios'");
  }

  // `laws:` (named laws) first: their names may be listed in `controllers`.
  std::vector<std::pair<SweepController, const ConfigNode*>> laws;
  if (const auto* L = root.find("laws")) laws = named_laws(*L);
  if (const auto* c = root.find("controllers")) {
    if (c->kind != ConfigNode::Kind::kSeq || c->seq.empty())
      spec_error(*c, "controllers",
                 "expected a non-empty list of " + controller_names() + " or names in laws");
    for (const auto& e : c->seq) {
      const std::string name = node_to_string(e, "controllers[]");
      for (const auto& listed : s.controllers)
        if (listed.name == name)
          spec_error(e, "controllers", "duplicate controller '" + name + "'");
      const auto law = std::find_if(laws.begin(), laws.end(),
                                    [&](const auto& l) { return l.first.name == name; });
      if (law != laws.end()) {
        s.controllers.push_back(law->first);
      } else if (const ControllerEntry* ce = find_controller(name)) {
        s.controllers.push_back(built_in(ce->type));
      } else {
        std::string named;
        for (const auto& l : laws) named += (named.empty() ? "" : ", ") + l.first.name;
        spec_error(e, "controllers[]",
                   "expected one of " + controller_names() +
                       (named.empty() ? " (or a name defined in laws:)"
                                      : ", or a law of laws: (" + named + ")") +
                       ", got '" + name + "'");
      }
    }
  } else {
    s.controllers = {built_in(ControllerParams::Type::kDobIBS)};
  }
  for (const auto& entry : laws) {
    const std::string& name = entry.first.name;
    if (std::none_of(s.controllers.begin(), s.controllers.end(),
                     [&](const SweepController& c) { return c.name == name; }))
      spec_error(*entry.second, "laws." + name,
                 "defined but not listed in controllers: add it there (or remove it)");
  }
  for (size_t i = 0; i < s.controllers.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (s.controllers[i].label == s.controllers[j].label)
        throw ConfigError(s.file + ": controllers: '" + s.controllers[i].name + "' and '" +
                          s.controllers[j].name + "' have the same label '" +
                          s.controllers[i].label +
                          "' (records and summaries name a law by its label): give one a label "
                          "in laws:");
  if (const auto* pc = root.find("per_controller")) {
    if (pc->kind != ConfigNode::Kind::kMap)
      spec_error(*pc, "per_controller", "expected a mapping controller: {key.path: value}");
    for (const auto& entry : pc->map) {
      const std::string& name = entry.first;
      const ConfigNode& keys = entry.second;
      const auto listed = std::find_if(s.controllers.begin(), s.controllers.end(),
                                       [&](const SweepController& c) { return c.name == name; });
      if (listed == s.controllers.end())
        spec_error(keys, "per_controller." + name, "expected one of the sweep's controllers");
      if (keys.kind != ConfigNode::Kind::kMap)
        spec_error(keys, "per_controller." + name, "expected a mapping key.path: value");
      SweepSpec::ControllerSet cs{static_cast<int>(listed - s.controllers.begin()), {}};
      for (const auto& [k, v] : keys.map) {
        if (reserved(k))
          spec_error(v, "per_controller." + name + "." + k,
                     "the sweep sets this key itself (use 'controllers' or 'seeds')");
        cs.set.emplace_back(k, v);
      }
      s.per_controller.push_back(std::move(cs));
    }
  }
  if (const auto* n = root.find("seeds"))
    s.seeds = static_cast<int>(node_to_integer(*n, "seeds", 1, 1000000));
  if (const auto* n = root.find("base_seed")) s.base_seed = node_to_uint64(*n, "base_seed");
  if (const auto* g = root.find("grid")) {
    if (g->kind != ConfigNode::Kind::kMap)
      spec_error(*g, "grid", "expected a mapping key.path: [values]");
    for (const auto& [k, v] : g->map) {
      if (reserved(k))
        spec_error(v, "grid." + k, "the sweep sets this key itself (use 'controllers' or 'seeds')");
      if (v.kind != ConfigNode::Kind::kSeq || v.seq.empty())
        spec_error(v, "grid." + k, "expected a non-empty list of values");
      GridAxis axis{k, v.seq, {}};
      for (const auto& x : v.seq) axis.texts.push_back(emit_node_flow(x));
      s.grid.push_back(std::move(axis));
    }
  }
  if (const auto* t = root.find("traces")) {
    if (t->kind == ConfigNode::Kind::kScalar && t->scalar == "none") {
      s.traces = SweepSpec::Traces::kNone;
    } else if (t->kind == ConfigNode::Kind::kScalar && t->scalar == "all") {
      s.traces = SweepSpec::Traces::kAll;
    } else if (t->kind == ConfigNode::Kind::kMap && t->find("first") && t->map.size() == 1) {
      s.traces = SweepSpec::Traces::kFirst;
      s.trace_seeds =
          static_cast<int>(node_to_integer(*t->find("first"), "traces.first", 1, 1000000));
    } else {
      spec_error(*t, "traces", "expected none, all or {first: K}");
    }
  }
  if (const auto* o = root.find("output")) s.output = node_to_string(*o, "output");
  if (const auto* p = root.find("paper_rmse")) {
    if (p->kind != ConfigNode::Kind::kMap)
      spec_error(*p, "paper_rmse", "expected a mapping controller: value");
    for (const auto& [k, v] : p->map) s.paper_rmse[k] = node_to_double(v, "paper_rmse." + k);
  }
  check_counts(s);
  if (const auto* p = root.find("paired")) {
    schema::Reader keys(*p, "paired", loc);
    std::string ref;
    keys("reference", ref);
    if (const auto* g = keys.get("grid_reference")) s.grid_reference = grid_reference_of(s, *g);
    keys.finish();
    if (p->find("reference")) {
      for (size_t k = 0; k < s.controllers.size() && s.paired_reference < 0; ++k)
        if (ref == s.controllers[k].name || ref == s.controllers[k].label)
          s.paired_reference = static_cast<int>(k);
      if (s.paired_reference < 0) {
        std::string listed;
        for (const auto& c : s.controllers) listed += (listed.empty() ? "" : ", ") + c.name;
        spec_error(*p->find("reference"), "paired.reference",
                   "expected one of the sweep's controllers (" + listed + "), got '" + ref + "'");
      }
    }
  }
  if (s.paired_reference < 0) s.paired_reference = default_reference(s);
  if (const auto* sl = root.find("slurm")) {
    schema::Reader keys(*sl, "slurm", loc);
    keys("partition", s.slurm.partition);
    keys("account", s.slurm.account);
    keys("mem", s.slurm.mem);
    keys("time", s.slurm.time);
    keys("preamble", s.slurm.preamble);
    if (const auto* x = keys.get("sbatch")) {
      if (x->kind != ConfigNode::Kind::kSeq)
        spec_error(*x, "slurm.sbatch", "expected a list of sbatch options, e.g. [--qos=short]");
      for (const auto& e : x->seq) s.slurm.sbatch.push_back(node_to_string(e, "slurm.sbatch[]"));
    }
    keys.finish();
  }
  // Load each scenario file (once per file) and resolve every distinct configuration of that
  // scenario before the next one is loaded, so a bad grid value or scenario fails before any
  // run, and a sweep that lists one large file many times holds it once. The digests identify
  // each group's configuration for the records (run_config_hash).
  std::map<std::string, std::shared_ptr<const ConfigNode>> trees;
  // The trees are kept for every run: scenario files whose configurations together are too
  // large fail before they are all held (docs/configuration.md, "Limits on input").
  constexpr std::size_t kMaxScenarioTreeBytes = std::size_t{256} << 20;
  std::size_t tree_total = 0;
  const int G = grid_size(s);
  const int C = static_cast<int>(s.controllers.size());
  s.group_digests.assign(s.scenarios.size() * static_cast<std::size_t>(G) * C, 0);
  for (int sc = 0; sc < static_cast<int>(s.scenarios.size()); ++sc) {
    std::error_code ec;
    const std::string key = fs::weakly_canonical(scenario_files[sc], ec).string();
    auto& tree = trees[ec ? scenario_files[sc] : key];
    if (!tree) {
      tree = std::make_shared<const ConfigNode>(load_tree(scenario_files[sc]));
      if ((tree_total += tree_bytes(*tree)) > kMaxScenarioTreeBytes)
        spec_error(*scenario_file_nodes[sc], "scenarios[].file",
                   "the scenarios' configurations take more than " +
                       std::to_string(kMaxScenarioTreeBytes >> 20) + " MiB (limit; " +
                       std::to_string(trees.size()) +
                       " files so far): list fewer or smaller scenario files, or vary keys in a "
                       "grid");
    }
    s.scenarios[sc].tree = tree;
    for (int g = 0; g < G; ++g) {
      check_interrupt("checking the sweep's grid points");
      RunSpec r;
      r.scenario = sc;
      r.grid = g;
      for (int c = 0; c < C; ++c) {
        r.controller_index = c;
        Scenario resolved = [&] {
          try {
            return resolve_run(s, r);
          } catch (const ConfigError& e) {
            // A message about the scenario's own keys (a plug-in law without its library):
            // name the sweep's law that made the scenario need them.
            const std::string what = e.what();
            if (what.find(s.file) != std::string::npos) throw;
            const SweepController& law = s.controllers[c];
            throw ConfigError(s.file + ": " +
                              (law.named ? "laws." + law.name : "controllers: " + law.name) +
                              ", in scenario '" + s.scenarios[sc].name + "': " + what);
          }
        }();
        resolved.seed = 0;
        std::uint64_t digest = scenario_digest(resolved);
        if (s.controllers[c].python) {
          check_python_law(s, r, resolved);
          // Its law is not in the scenario: the records name it.
          digest = derive_seed(digest, "python law " + s.controllers[c].name);
        }
        s.group_digests[group_index(s, r)] = digest;
      }
    }
  }
  return s;
}

const std::vector<std::string>& sweep_only_keys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> out;
    for (const auto& k : kSweepKeys)
      if (k.sweep_only) out.emplace_back(k.name);
    return out;
  }();
  return keys;
}

}  // namespace dobibs
