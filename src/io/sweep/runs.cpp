// The runs of a sweep: the grid, the canonical order and its paired seeds, the
// (scenario, grid point, controller) groups, the resolved scenario of each run, and shards.
// Reading the sweep file is plan.cpp.
#include <cstdlib>
#include <string>
#include <vector>

#include "../schema.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/core/random.hpp"
#include "dobibs/io/sweep.hpp"

namespace dobibs {

int grid_size(const SweepSpec& spec) {
  std::uint64_t n = 1;
  for (const auto& a : spec.grid) {
    n *= a.values.size();
    if (n > kMaxGridPoints) throw ConfigError(spec.file + ": grid: too many grid points");
  }
  return static_cast<int>(n);
}

std::vector<int> grid_indices(const SweepSpec& spec, int g) {
  std::vector<int> idx(spec.grid.size());
  for (int a = static_cast<int>(spec.grid.size()) - 1; a >= 0; --a) {
    const int n = static_cast<int>(spec.grid[a].values.size());
    idx[a] = g % n;
    g /= n;
  }
  return idx;
}

std::string grid_label(const SweepSpec& spec, int g) {
  const auto idx = grid_indices(spec, g);
  std::string label;
  for (size_t a = 0; a < spec.grid.size(); ++a) {
    const GridAxis& axis = spec.grid[a];
    label += (label.empty() ? "" : " ") + axis.key + "=" +
             (axis.texts.size() == axis.values.size() ? axis.texts[idx[a]]
                                                      : emit_node_flow(axis.values[idx[a]]));
  }
  return label.empty() ? "-" : label;
}

std::uint64_t run_seed(const SweepSpec& spec, int scenario, int seed_index) {
  const std::string& salt = spec.scenarios[scenario].seed_salt;
  const std::uint64_t base = salt.empty() ? spec.base_seed : derive_seed(spec.base_seed, salt);
  return derive_seed(base, static_cast<std::uint64_t>(seed_index));
}

long run_count(const SweepSpec& spec) {
  return static_cast<long>(spec.scenarios.size()) * grid_size(spec) * spec.seeds *
         static_cast<long>(spec.controllers.size());
}

RunSpec run_at(const SweepSpec& spec, long index) {
  const long C = static_cast<long>(spec.controllers.size());
  const long S = spec.seeds;
  const long G = grid_size(spec);
  RunSpec r;
  r.index = index;
  r.controller_index = static_cast<int>(index % C);
  r.seed_index = static_cast<int>(index / C % S);
  r.grid = static_cast<int>(index / (C * S) % G);
  r.scenario = static_cast<int>(index / (C * S * G));
  r.seed = run_seed(spec, r.scenario, r.seed_index);
  char id[560];
  std::snprintf(id, sizeof id, "%s/g%03d/%s/s%03d", spec.scenarios[r.scenario].name.c_str(), r.grid,
                spec.controllers[r.controller_index].name.c_str(), r.seed_index);
  r.id = id;
  r.trace = spec.traces == SweepSpec::Traces::kAll ||
            (spec.traces == SweepSpec::Traces::kFirst && r.seed_index < spec.trace_seeds);
  return r;
}

long group_index(const SweepSpec& spec, const RunSpec& run) {
  return (static_cast<long>(run.scenario) * grid_size(spec) + run.grid) *
             static_cast<long>(spec.controllers.size()) +
         run.controller_index;
}

std::uint64_t run_config_hash(const SweepSpec& spec, const RunSpec& run) {
  return derive_seed(spec.group_digests.at(static_cast<std::size_t>(group_index(spec, run))),
                     run.seed);
}

std::vector<RunSpec> expand(const SweepSpec& spec) {
  std::vector<RunSpec> runs;
  const long n = run_count(spec);
  runs.reserve(static_cast<std::size_t>(n));
  for (long i = 0; i < n; ++i) {
    if (i % 4096 == 0) check_interrupt("listing the sweep's runs");
    runs.push_back(run_at(spec, i));
  }
  return runs;
}

int default_reference(const SweepSpec& spec) {
  for (size_t k = 0; k < spec.controllers.size(); ++k)
    if (!spec.controllers[k].python && spec.controllers[k].type == ControllerParams::Type::kDobIBS)
      return static_cast<int>(k);
  return 0;
}

int reference_controller(const SweepSpec& spec) {
  return spec.paired_reference < 0 ? default_reference(spec) : spec.paired_reference;
}

Scenario resolve_run(const SweepSpec& spec, const RunSpec& run) {
  const SweepScenario& sc = spec.scenarios[run.scenario];
  ConfigNode tree = *sc.tree;
  // The scenario's `set:` is one batch and the sweep's --set list another (config.hpp,
  // set_paths: a batch's tags first), as for a scenario file and a command's --set.
  if (!sc.set.empty()) {
    std::vector<Assignment> set;
    set.reserve(sc.set.size());
    for (const auto& [k, v] : sc.set) set.push_back({k, v, v.where() + ": " + k});
    set_paths(tree, set);
  }
  apply_overrides(tree, spec.overrides);
  // One batch (config.hpp, set_paths): the controller's type, its law's keys (laws:), its
  // per_controller keys and the grid values. Switching to another law family drops the
  // scenario's keys of the old law (the rule of choice sections); a grid key of another law than
  // the run's is then an error naming the key, not silently dropped. A Python law keeps the
  // scenario's controller section (its keys set mode and rate).
  const SweepController& law = spec.controllers[run.controller_index];
  std::vector<Assignment> batch;
  if (!law.python) {
    ConfigNode type;
    type.kind = ConfigNode::Kind::kScalar;
    type.scalar = to_string(law.type);
    type.file = spec.file;
    batch.push_back({"controller.type", type, spec.file + ": controllers"});
  }
  for (const auto& [k, v] : law.set)
    batch.push_back({k, v, spec.file + ": laws." + law.name + "." + k.substr(k.find('.') + 1)});
  for (const auto& cs : spec.per_controller)
    if (cs.controller == run.controller_index)
      for (const auto& [k, v] : cs.set)
        batch.push_back({k, v, spec.file + ": per_controller." + law.name + "." + k});
  const auto idx = grid_indices(spec, run.grid);
  for (size_t a = 0; a < spec.grid.size(); ++a)
    batch.push_back(
        {spec.grid[a].key, spec.grid[a].values[idx[a]], spec.file + ": grid." + spec.grid[a].key});
  set_paths(tree, batch);
  Scenario s = scenario_from_tree(tree);
  s.seed = run.seed;
  s.name = sc.name;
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
