#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <optional>
#include <set>
#include <tuple>

#include "dobibs/cli/commands.hpp"
#include "dobibs/core/controller.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/h5_trace.hpp"
#include "dobibs/io/sweep.hpp"
#include "dobibs/sim/simulator.hpp"

namespace dobibs {

Scenario load_from_options(const ConfigOptions& o) {
  return o.config.empty() ? default_scenario(o.overrides) : load_scenario(o.config, o.overrides);
}

namespace {

enum class FileKind { kScenario, kSweep, kSection };

/// What a YAML file in configs/ is: a scenario, a sweep (top-level `controllers` or
/// `scenarios`), or a section shared by scenarios (e.g. configs/vehicles/*.yaml), named by the
/// section it loads as.
FileKind classify(const std::string& path, std::string* section) {
  const ConfigNode root = parse_yaml(read_text_file(path), path);
  if (root.kind != ConfigNode::Kind::kMap) return FileKind::kScenario;  // the loader reports it
  for (const auto& k : sweep_only_keys())
    if (root.find(k)) return FileKind::kSweep;
  // A sweep's `output` is a directory name; a scenario's is a mapping {path, rate, ...} (an
  // HDF5 file name there is a scenario's mistake, which the loader reports).
  if (const ConfigNode* out = root.find("output");
      out && out->kind == ConfigNode::Kind::kScalar && !out->scalar.ends_with(".h5") &&
      !out->scalar.ends_with(".yaml") && !out->scalar.ends_with(".yml"))
    return FileKind::kSweep;
  const auto& top = scenario_keys();
  for (const auto& [k, v] : root.map)
    if (k == "base" || std::find(top.begin(), top.end(), k) != top.end())
      return FileKind::kScenario;
  // No scenario key at all: find the section whose keys these are.
  for (const auto& s : scenario_sections()) {
    ConfigNode tree = parse_yaml(default_scenario_yaml(), "<bundled>");
    set_path(tree, s, load_tree_section(path), path);
    try {
      scenario_from_tree(tree);
      *section = s;
      return FileKind::kSection;
    } catch (const ConfigError&) {
    }
  }
  return FileKind::kScenario;  // load it as one, for the loader's message
}

}  // namespace

int cmd_validate(const ConfigOptions& o) {
  std::string section;
  const FileKind kind = o.config.empty() ? FileKind::kScenario : classify(o.config, &section);
  if (kind == FileKind::kSweep) {
    const SweepSpec spec = load_sweep(o.config, o.overrides);  // resolves every configuration
    std::printf(
        "%s: ok (sweep %s: %zu runs = %zu scenarios x %d grid points x %d seeds x %zu "
        "controllers)\n",
        o.config.c_str(), spec.name.c_str(), expand(spec).size(), spec.scenarios.size(),
        grid_size(spec), spec.seeds, spec.controllers.size());
    return 0;
  }
  if (kind == FileKind::kSection) {
    std::printf("%s: ok (a '%s' section for scenarios: `%s: %s`)\n", o.config.c_str(),
                section.c_str(), section.c_str(), o.config.c_str());
    return 0;
  }
  const Scenario s = load_from_options(o);
  std::printf("%s: ok (%s, %s, %.6g s)\n", o.config.empty() ? "<bundled>" : o.config.c_str(),
              s.name.c_str(), display_name(s.controller.type), s.duration);
  return 0;
}

int cmd_dump_config(const ConfigOptions& o) {
  std::string section;
  const FileKind kind = o.config.empty() ? FileKind::kScenario : classify(o.config, &section);
  if (kind == FileKind::kSweep) {
    // Every distinct resolved configuration of the sweep, one YAML document each.
    const SweepSpec spec = load_sweep(o.config, o.overrides);
    std::set<std::tuple<int, int, int>> seen;
    for (const auto& r : expand(spec)) {
      if (!seen.insert({r.scenario, r.grid, r.controller_index}).second) continue;
      Scenario s = resolve_run(spec, r);
      std::printf("--- # scenario %s, grid point %d (%s), %s; seed shown for seed index 0\n",
                  spec.scenarios[r.scenario].name.c_str(), r.grid, grid_label(spec, r.grid).c_str(),
                  spec.controllers[r.controller_index].label.c_str());
      std::fputs(dump_scenario(s).c_str(), stdout);
    }
    return 0;
  }
  if (kind == FileKind::kSection) {
    ConfigNode tree = parse_yaml(default_scenario_yaml(), "<bundled>");
    set_path(tree, section, load_tree_section(o.config), o.config);
    apply_overrides(tree, o.overrides);
    std::printf("# %s as the '%s' section of the bundled scenario\n", o.config.c_str(),
                section.c_str());
    std::fputs(dump_scenario(scenario_from_tree(tree)).c_str(), stdout);
    return 0;
  }
  std::fputs(dump_scenario(load_from_options(o)).c_str(), stdout);
  return 0;
}

int cmd_run(const RunOptions& o, const std::atomic<bool>* cancel) {
  Scenario s = load_from_options(o);
  if (o.seed) s.seed = *o.seed;
  if (!o.output.empty()) s.output.path = o.output;
  const bool trace = !o.no_trace;
  if (trace) {
    try {
      check_output_path(s.output.path);
    } catch (const ConfigError& e) {
      throw ConfigError(std::string("output.path: ") + e.what());
    }
  }
  std::optional<TraceBuffer> recorder;
  if (trace) recorder.emplace(s);
  const auto t0 = std::chrono::steady_clock::now();
  const RunResult r = simulate(s, recorder ? &*recorder : nullptr, cancel);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // An interrupted run writes no trace: an earlier complete file of that name is kept
  // (README, "Interrupts").
  const bool interrupted = r.status == RunStatus::kInterrupted;
  if (trace && !interrupted) {
    TraceFileInfo info;
    info.config_yaml = dump_scenario(s);
    info.seed = s.seed;
    info.controller = display_name(s.controller.type);
    info.controller_state_names = make_controller(s.controller, s.vehicle)->state_names();
    write_trace_h5(s.output.path, info, r, *recorder);
  }
  if (!o.quiet) {
    std::printf("scenario     %s (%s, %s)\n", s.name.c_str(), display_name(s.controller.type),
                s.controller.mode == ControllerParams::Mode::kSampled ? "sampled" : "continuous");
    std::printf("status       %s%s%s\n", to_string(r.status), r.reason.empty() ? "" : ": ",
                r.reason.c_str());
    std::printf("simulated    %.3f s in %.4f s wall (%.0fx real time)\n", r.t_end, wall,
                wall > 0 ? r.t_end / wall : 0.0);
    std::printf("RMSE |p~|    %.6f m over [%.3g, %.3g] s (%ld samples), max %.4f m\n",
                r.metrics.rmse, s.metrics.window_start, s.metrics.window_end.value_or(s.duration),
                r.metrics.samples, r.metrics.max_error);
    std::printf(
        "solver       %ld steps, %ld RHS evaluations, %ld error-test failures, "
        "%ld restarts\n",
        r.stats.steps, r.stats.rhs_evals, r.stats.error_test_failures, r.stats.restarts);
    if (trace && !interrupted) std::printf("trace        %s\n", s.output.path.c_str());
  }
  if (interrupted) {
    std::fprintf(
        stderr, "interrupted at t = %.6g s; %s\n", r.t_end,
        trace ? ("no trace written (" + s.output.path + " is unchanged)").c_str() : "stopped");
    return 130;
  }
  return r.ok() ? 0 : 3;
}

}  // namespace dobibs
