// The plan of a sweep: the spec file, its expansion into runs (canonical order, paired seeds),
// the resolved scenario of each run, and shards.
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
const SweepKey kSweepKeys[] = {{"name", false},         {"base", false},  {"controllers", true},
                               {"scenarios", true},     {"seeds", true},  {"base_seed", true},
                               {"grid", true},          {"traces", true}, {"output", false},
                               {"paper_rmse", true},    {"paired", true}, {"slurm", true},
                               {"per_controller", true}};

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
  const fs::path dir = fs::path(path).parent_path();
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

  // Scenario trees: a list of {name, file, set}, or one `base` file.
  constexpr std::size_t kMaxScenarioTreeBytes = std::size_t{256} << 20;
  std::size_t tree_total = 0;
  std::map<std::string, ConfigNode> loaded;
  auto scenario_from = [&](const std::string& name, const ConfigNode& file_node,
                           const ConfigNode* set) {
    SweepScenario sc;
    sc.name = name;
    // A file listed by several scenarios is read and parsed once.
    const std::string file = (dir / node_to_string(file_node, "file")).string();
    auto cached = loaded.find(file);
    if (cached == loaded.end()) cached = loaded.emplace(file, load_tree(file)).first;
    sc.tree = cached->second;
    // The trees are kept for every run: a list naming one large file many times must fail
    // before it holds them all (docs/configuration.md, "Limits on input").
    if ((tree_total += tree_bytes(sc.tree)) > kMaxScenarioTreeBytes)
      spec_error(file_node, "scenarios[].file",
                 "the scenarios' configurations take more than " +
                     std::to_string(kMaxScenarioTreeBytes >> 20) + " MiB (limit; " +
                     std::to_string(s.scenarios.size() + 1) +
                     " so far): list fewer or smaller scenario files, or vary keys in a grid");
    if (set) {
      if (set->kind != ConfigNode::Kind::kMap)
        spec_error(*set, "scenarios.set", "expected a mapping of key.path: value");
      std::vector<Assignment> batch;
      for (const auto& [k, v] : set->map) batch.push_back({k, v, v.where() + ": " + k});
      set_paths(sc.tree, batch);
    }
    apply_overrides(sc.tree, overrides);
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

  if (const auto* c = root.find("controllers")) {
    if (c->kind != ConfigNode::Kind::kSeq || c->seq.empty())
      spec_error(*c, "controllers", "expected a non-empty list of " + controller_names());
    for (const auto& e : c->seq) {
      const std::string name = node_to_string(e, "controllers[]");
      bool found = false;
      for (const auto& [n, t] : controller_type_names())
        if (name == n) {
          if (std::find(s.controllers.begin(), s.controllers.end(), t) != s.controllers.end())
            spec_error(e, "controllers", "duplicate controller '" + name + "'");
          s.controllers.push_back(t);
          found = true;
        }
      if (!found)
        spec_error(e, "controllers[]",
                   "expected one of " + controller_names() + ", got '" + name + "'");
    }
  } else {
    s.controllers = {ControllerParams::Type::kDobIBS};
  }
  if (const auto* pc = root.find("per_controller")) {
    if (pc->kind != ConfigNode::Kind::kMap)
      spec_error(*pc, "per_controller", "expected a mapping controller: {key.path: value}");
    for (const auto& [name, keys] : pc->map) {
      const ControllerEntry* e = find_controller(name);
      if (!e ||
          std::find(s.controllers.begin(), s.controllers.end(), e->type) == s.controllers.end())
        spec_error(keys, "per_controller." + name, "expected one of the sweep's controllers");
      if (keys.kind != ConfigNode::Kind::kMap)
        spec_error(keys, "per_controller." + name, "expected a mapping key.path: value");
      SweepSpec::ControllerSet cs{e->type, {}};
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
      s.grid.push_back({k, v.seq});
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
    long gref = 0;
    if (const auto* g = keys.get("grid_reference"))
      gref = node_to_integer(*g, "paired.grid_reference", 0, grid_size(s) - 1);
    keys.finish();
    s.grid_reference = static_cast<int>(gref);
    if (p->find("reference")) {
      for (size_t k = 0; k < s.controllers.size(); ++k)
        if (ref == to_string(s.controllers[k]) || ref == display_name(s.controllers[k]))
          s.paired_reference = static_cast<int>(k);
      if (s.paired_reference < 0) {
        std::string listed;
        for (auto c : s.controllers)
          listed += (listed.empty() ? "" : ", ") + std::string(to_string(c));
        spec_error(*p->find("reference"), "paired.reference",
                   "expected one of the sweep's controllers (" + listed + "), got '" + ref + "'");
      }
    }
  }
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
  // Resolve every distinct configuration once now, so a bad grid value fails before any run.
  for (int sc = 0; sc < static_cast<int>(s.scenarios.size()); ++sc)
    for (int g = 0; g < grid_size(s); ++g) {
      check_interrupt("checking the sweep's grid points");
      RunSpec r;
      r.scenario = sc;
      r.grid = g;
      for (const auto c : s.controllers) {
        r.controller = c;
        resolve_run(s, r);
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

int grid_size(const SweepSpec& spec) {
  std::uint64_t n = 1;
  for (const auto& a : spec.grid) {
    n *= a.values.size();
    if (n > kMaxGridPoints) throw ConfigError(spec.file + ": grid: too many grid points");
  }
  return static_cast<int>(n);
}

namespace {
/// Index into each grid axis for a flat grid point index (last axis fastest).
std::vector<int> grid_indices(const SweepSpec& spec, int g) {
  std::vector<int> idx(spec.grid.size());
  for (int a = static_cast<int>(spec.grid.size()) - 1; a >= 0; --a) {
    const int n = static_cast<int>(spec.grid[a].values.size());
    idx[a] = g % n;
    g /= n;
  }
  return idx;
}
}  // namespace

std::string grid_label(const SweepSpec& spec, int g) {
  const auto idx = grid_indices(spec, g);
  std::string label;
  for (size_t a = 0; a < spec.grid.size(); ++a) {
    std::string v = emit_node_flow(spec.grid[a].values[idx[a]]);
    label += (label.empty() ? "" : " ") + spec.grid[a].key + "=" + v;
  }
  return label.empty() ? "-" : label;
}

std::uint64_t run_seed(const SweepSpec& spec, int scenario, int seed_index) {
  const std::string& salt = spec.scenarios[scenario].seed_salt;
  const std::uint64_t base = salt.empty() ? spec.base_seed : derive_seed(spec.base_seed, salt);
  return derive_seed(base, static_cast<std::uint64_t>(seed_index));
}

std::vector<RunSpec> expand(const SweepSpec& spec) {
  std::vector<RunSpec> runs;
  long index = 0;
  const int G = grid_size(spec);
  for (int sc = 0; sc < static_cast<int>(spec.scenarios.size()); ++sc) {
    for (int g = 0; g < G; ++g)
      for (int k = 0; k < spec.seeds; ++k)
        for (auto c : spec.controllers) {
          check_interrupt("listing the sweep's runs");
          RunSpec r;
          r.index = index++;
          r.scenario = sc;
          r.grid = g;
          r.seed_index = k;
          r.controller = c;
          r.seed = run_seed(spec, sc, k);
          char id[256];
          std::snprintf(id, sizeof id, "%s/g%03d/%s/s%03d", spec.scenarios[sc].name.c_str(), g,
                        to_string(c), k);
          r.id = id;
          r.trace = spec.traces == SweepSpec::Traces::kAll ||
                    (spec.traces == SweepSpec::Traces::kFirst && k < spec.trace_seeds);
          runs.push_back(r);
        }
  }
  return runs;
}

Scenario resolve_run(const SweepSpec& spec, const RunSpec& run) {
  ConfigNode tree = spec.scenarios[run.scenario].tree;
  // One batch (config.hpp, set_paths): the controller's type, then its per_controller keys and
  // the grid values. Switching to another law family drops the scenario's keys of the old law
  // (the rule of choice sections); a grid key of another law than the run's is then an error
  // naming the key, not silently dropped.
  ConfigNode type;
  type.kind = ConfigNode::Kind::kScalar;
  type.scalar = to_string(run.controller);
  type.file = spec.file;
  std::vector<Assignment> batch = {{"controller.type", type, spec.file + ": controllers"}};
  for (const auto& cs : spec.per_controller)
    if (cs.controller == run.controller)
      for (const auto& [k, v] : cs.set)
        batch.push_back(
            {k, v, spec.file + ": per_controller." + to_string(run.controller) + "." + k});
  const auto idx = grid_indices(spec, run.grid);
  for (size_t a = 0; a < spec.grid.size(); ++a)
    batch.push_back(
        {spec.grid[a].key, spec.grid[a].values[idx[a]], spec.file + ": grid." + spec.grid[a].key});
  set_paths(tree, batch);
  Scenario s = scenario_from_tree(tree);
  s.seed = run.seed;
  s.name = spec.scenarios[run.scenario].name;
  return s;
}

std::optional<Shard> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  if (slash == std::string::npos) return std::nullopt;
  try {
    const auto n = parse_count(text.substr(slash + 1), "--shard N", 1, kMaxRuns);
    const auto k = parse_count(text.substr(0, slash), "--shard K", 0, n - 1);
    return Shard{static_cast<int>(k), static_cast<int>(n)};
  } catch (const ConfigError&) {
    return std::nullopt;
  }
}

std::optional<Shard> shard_from_slurm_env() {
  const char* id = std::getenv("SLURM_ARRAY_TASK_ID");
  const char* count = std::getenv("SLURM_ARRAY_TASK_COUNT");
  if (!id && !count) return std::nullopt;
  if (!id || !count)
    throw ConfigError("SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT: expected both or neither");
  const char* min = std::getenv("SLURM_ARRAY_TASK_MIN");
  const auto n = parse_count(count, "SLURM_ARRAY_TASK_COUNT", 1, kMaxRuns);
  const auto lo = min ? parse_count(min, "SLURM_ARRAY_TASK_MIN", 0, kMaxRuns) : 0;
  const auto i = parse_count(id, "SLURM_ARRAY_TASK_ID", lo, lo + n - 1);
  return Shard{static_cast<int>(i - lo), static_cast<int>(n)};
}

}  // namespace dobibs
