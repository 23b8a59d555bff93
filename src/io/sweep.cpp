#include "dobibs/io/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <tuple>

#include "dobibs/core/controller_registry.hpp"
#include "dobibs/core/random.hpp"
#include "dobibs/core/version.hpp"
#include "dobibs/io/h5_trace.hpp"

namespace dobibs {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void spec_error(const ConfigNode& n, const std::string& key, const std::string& what) {
  throw ConfigError(n.where() + ": " + key + ": " + what);
}

/// "bs, dob_bs, ..." from the registry, for messages.
std::string controller_names() {
  std::string out;
  for (const auto& e : controller_registry()) out += (out.empty() ? "" : ", ") + std::string(e.name);
  return out;
}

long parse_int(const ConfigNode& n, const std::string& key, long lo, long hi) {
  const double v = node_to_double(n, key);
  if (v != std::floor(v) || v < lo || v > hi)
    spec_error(n, key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                           "], got '" + n.scalar + "'");
  return static_cast<long>(v);
}

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

std::string fmt17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string hex(std::uint64_t v) {
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

/// Where one run's record lives inside an output directory.
std::string record_path(const std::string& dir, const RunSpec& r) {
  return (fs::path(dir) / "runs" / (r.id + ".run")).string();
}

std::string serialise(const RunRecord& r, std::uint64_t config_hash) {
  std::ostringstream o;
  const auto& m = r.metrics;
  o << "id " << r.spec.id << "\n"
    << "index " << r.spec.index << "\n"
    << "seed " << r.spec.seed << "\n"
    << "config_hash " << hex(config_hash) << "\n"
    << "status " << r.status << "\n"
    << "reason " << r.reason << "\n"
    << "t_end " << fmt17(r.t_end) << "\n"
    << "rmse " << fmt17(m.rmse) << "\n"
    << "rmse_x " << fmt17(m.rmse_axis.x()) << "\n"
    << "rmse_y " << fmt17(m.rmse_axis.y()) << "\n"
    << "rmse_z " << fmt17(m.rmse_axis.z()) << "\n"
    << "max_error " << fmt17(m.max_error) << "\n"
    << "thrust_rms " << fmt17(m.thrust_rms) << "\n"
    << "torque_rms " << fmt17(m.torque_rms) << "\n"
    << "saturation_fraction " << fmt17(m.saturation_fraction) << "\n"
    << "samples " << m.samples << "\n"
    << "steps " << r.stats.steps << "\n"
    << "rhs_evals " << r.stats.rhs_evals << "\n"
    << "error_test_failures " << r.stats.error_test_failures << "\n"
    << "nonlinear_convergence_failures " << r.stats.nonlinear_convergence_failures << "\n"
    << "restarts " << r.stats.restarts << "\n"
    << "ticks " << r.ticks << "\n"
    << "end\n";
  return o.str();
}

/// Parse a record; nullopt when the file is incomplete or belongs to another configuration.
std::optional<RunRecord> deserialise(const std::string& text, const RunSpec& spec,
                                     std::uint64_t config_hash) {
  std::map<std::string, std::string> kv;
  std::istringstream in(text);
  bool ended = false;
  for (std::string line; std::getline(in, line);) {
    if (line == "end") {
      ended = true;
      break;
    }
    const auto sp = line.find(' ');
    kv[line.substr(0, sp)] = sp == std::string::npos ? "" : line.substr(sp + 1);
  }
  if (!ended || kv["id"] != spec.id || kv["config_hash"] != hex(config_hash)) return std::nullopt;
  RunRecord r;
  r.spec = spec;
  auto d = [&](const char* k) { return std::strtod(kv[k].c_str(), nullptr); };
  auto l = [&](const char* k) { return std::strtol(kv[k].c_str(), nullptr, 10); };
  r.status = kv["status"];
  r.reason = kv["reason"];
  r.t_end = d("t_end");
  r.metrics.rmse = d("rmse");
  r.metrics.rmse_axis = Vec3(d("rmse_x"), d("rmse_y"), d("rmse_z"));
  r.metrics.max_error = d("max_error");
  r.metrics.thrust_rms = d("thrust_rms");
  r.metrics.torque_rms = d("torque_rms");
  r.metrics.saturation_fraction = d("saturation_fraction");
  r.metrics.samples = l("samples");
  r.stats.steps = l("steps");
  r.stats.rhs_evals = l("rhs_evals");
  r.stats.error_test_failures = l("error_test_failures");
  r.stats.nonlinear_convergence_failures = l("nonlinear_convergence_failures");
  r.stats.restarts = l("restarts");
  r.ticks = l("ticks");
  return r;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

// ---------------------------------------------------------------------------------------------

SweepSpec load_sweep(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream probe(path);
  if (!probe) throw ConfigError(path + ": no such file");
  std::stringstream ss;
  ss << probe.rdbuf();
  const ConfigNode root = parse_yaml(ss.str(), path);
  if (root.kind == ConfigNode::Kind::kNull) throw ConfigError(path + ": file is empty, expected a sweep");
  if (root.kind != ConfigNode::Kind::kMap) throw ConfigError(root.where() + ": expected a mapping");
  SweepSpec s;
  s.file = path;
  s.overrides = overrides;
  s.text = ss.str();
  const fs::path dir = fs::path(path).parent_path();
  const std::vector<std::string> known = {"name",  "base",   "controllers", "scenarios",
                                          "seeds", "base_seed", "grid", "traces",
                                          "output", "paper_rmse"};
  for (const auto& [k, v] : root.map)
    if (std::find(known.begin(), known.end(), k) == known.end()) {
      std::string all;
      for (const auto& x : known) all += (all.empty() ? "" : ", ") + x;
      throw ConfigError(v.where() + ": unknown key '" + k + "'; expected one of: " + all);
    }
  if (const auto* n = root.find("name")) s.name = node_to_string(*n, "name");

  // Scenario trees: a list of {name, file, set}, or one `base` file.
  auto scenario_from = [&](const std::string& name, const ConfigNode& file_node,
                           const ConfigNode* set) {
    SweepScenario sc;
    sc.name = name;
    sc.tree = load_tree((dir / node_to_string(file_node, "file")).string());
    if (set) {
      if (set->kind != ConfigNode::Kind::kMap)
        spec_error(*set, "scenarios.set", "expected a mapping of key.path: value");
      for (const auto& [k, v] : set->map) set_path(sc.tree, k, v, v.where() + ": " + k);
    }
    for (const auto& o : overrides) apply_override(sc.tree, o);
    return sc;
  };
  if (root.find("scenarios") && root.find("base"))
    spec_error(*root.find("base"), "base", "give either 'base' (one scenario file) or 'scenarios', not both");
  // Keys a sweep sets itself: overriding them per run would be silently ignored.
  auto reserved = [](const std::string& key) {
    return key == "controller.type" || key == "seed" || key == "name" || key == "controller";
  };
  for (const auto& o : overrides)
    if (reserved(o.substr(0, o.find('='))))
      throw ConfigError("--set '" + o + "': the sweep sets this key itself (use the sweep's "
                        "controllers, seeds and scenario names)");
  if (const auto* list = root.find("scenarios")) {
    if (list->kind != ConfigNode::Kind::kSeq || list->seq.empty())
      spec_error(*list, "scenarios", "expected a non-empty list of {name, file, set}");
    for (const auto& e : list->seq) {
      if (e.kind != ConfigNode::Kind::kMap) spec_error(e, "scenarios[]", "expected {name, file, set}");
      for (const auto& [k, v] : e.map)
        if (k != "name" && k != "file" && k != "set")
          throw ConfigError(v.where() + ": unknown key 'scenarios[]." + k + "'; expected name, file, set");
      const auto* nm = e.find("name");
      const auto* fl = e.find("file");
      if (!nm || !fl) spec_error(e, "scenarios[]", "expected both 'name' and 'file'");
      const std::string name = node_to_string(*nm, "scenarios[].name");
      if (name.empty() || name.find_first_of("/ \t") != std::string::npos)
        spec_error(*nm, "scenarios[].name", "expected a name without '/' or spaces");
      for (const auto& other : s.scenarios)
        if (other.name == name) spec_error(*nm, "scenarios[].name", "duplicate name '" + name + "'");
      s.scenarios.push_back(scenario_from(name, *fl, e.find("set")));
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
      const ControllerEntry* entry = find_controller(name);
      if (!entry) spec_error(e, "controllers[]", "expected one of " + controller_names() + ", got '" + name + "'");
      if (std::find(s.controllers.begin(), s.controllers.end(), entry->type) != s.controllers.end())
        spec_error(e, "controllers", "duplicate controller '" + name + "'");
      s.controllers.push_back(entry->type);
    }
  } else {
    s.controllers = {ControllerParams::Type::kDobIBS};
  }
  if (const auto* n = root.find("seeds")) s.seeds = static_cast<int>(parse_int(*n, "seeds", 1, 1000000));
  if (const auto* n = root.find("base_seed")) {
    // Parsed as an integer (not through a double) so that every uint64 seed is exact.
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(n->scalar.c_str(), &end, 10);
    if (n->kind != ConfigNode::Kind::kScalar || n->scalar.empty() || *end != '\0' ||
        errno == ERANGE || !std::isdigit(static_cast<unsigned char>(n->scalar[0])))
      spec_error(*n, "base_seed", "expected a non-negative integer below 2^64, got '" + n->scalar + "'");
    s.base_seed = v;
  }
  if (const auto* g = root.find("grid")) {
    if (g->kind != ConfigNode::Kind::kMap) spec_error(*g, "grid", "expected a mapping key.path: [values]");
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
      s.trace_seeds = static_cast<int>(parse_int(*t->find("first"), "traces.first", 1, 1000000));
    } else {
      spec_error(*t, "traces", "expected none, all or {first: K}");
    }
  }
  if (const auto* o = root.find("output")) s.output = node_to_string(*o, "output");
  if (const auto* p = root.find("paper_rmse")) {
    if (p->kind != ConfigNode::Kind::kMap) spec_error(*p, "paper_rmse", "expected a mapping controller: value");
    for (const auto& [k, v] : p->map) s.paper_rmse[k] = node_to_double(v, "paper_rmse." + k);
  }
  // Resolve every distinct configuration once now, so a bad grid value fails before any run.
  for (int sc = 0; sc < static_cast<int>(s.scenarios.size()); ++sc)
    for (int g = 0; g < grid_size(s); ++g) {
      RunSpec r;
      r.scenario = sc;
      r.grid = g;
      r.controller = s.controllers.front();
      resolve_run(s, r);
    }
  return s;
}

int grid_size(const SweepSpec& spec) {
  int n = 1;
  for (const auto& a : spec.grid) n *= static_cast<int>(a.values.size());
  return n;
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

std::vector<RunSpec> expand(const SweepSpec& spec) {
  std::vector<RunSpec> runs;
  long index = 0;
  const int G = grid_size(spec);
  for (int sc = 0; sc < static_cast<int>(spec.scenarios.size()); ++sc) {
    // Paired seeds: derived from the scenario's name and the seed index, never the controller
    // or the grid point.
    const std::uint64_t scenario_seed = derive_seed(spec.base_seed, spec.scenarios[sc].name);
    for (int g = 0; g < G; ++g)
      for (int k = 0; k < spec.seeds; ++k)
        for (auto c : spec.controllers) {
          RunSpec r;
          r.index = index++;
          r.scenario = sc;
          r.grid = g;
          r.seed_index = k;
          r.controller = c;
          r.seed = derive_seed(scenario_seed, static_cast<std::uint64_t>(k));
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
  const auto idx = grid_indices(spec, run.grid);
  for (size_t a = 0; a < spec.grid.size(); ++a)
    set_path(tree, spec.grid[a].key, spec.grid[a].values[idx[a]],
             spec.file + ": grid." + spec.grid[a].key);
  ConfigNode type;
  type.kind = ConfigNode::Kind::kScalar;
  type.scalar = to_string(run.controller);
  type.file = spec.file;
  set_path(tree, "controller.type", type, spec.file + ": controllers");
  Scenario s = scenario_from_tree(tree);
  s.seed = run.seed;
  s.name = spec.scenarios[run.scenario].name;
  return s;
}

std::optional<Shard> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  if (slash == std::string::npos) return std::nullopt;
  char* e1 = nullptr;
  char* e2 = nullptr;
  const long k = std::strtol(text.c_str(), &e1, 10);
  const long n = std::strtol(text.c_str() + slash + 1, &e2, 10);
  if (e1 != text.c_str() + slash || *e2 != '\0' || n < 1 || k < 0 || k >= n) return std::nullopt;
  return Shard{static_cast<int>(k), static_cast<int>(n)};
}

std::optional<Shard> shard_from_slurm_env() {
  const char* id = std::getenv("SLURM_ARRAY_TASK_ID");
  const char* count = std::getenv("SLURM_ARRAY_TASK_COUNT");
  if (!id || !count) return std::nullopt;
  const char* min = std::getenv("SLURM_ARRAY_TASK_MIN");
  const long k = std::strtol(id, nullptr, 10) - (min ? std::strtol(min, nullptr, 10) : 0);
  const long n = std::strtol(count, nullptr, 10);
  if (n < 1 || k < 0 || k >= n) return std::nullopt;
  return Shard{static_cast<int>(k), static_cast<int>(n)};
}

// ---------------------------------------------------------------------------------------------

namespace {

/// Identity of a run's resolved configuration: the dump without the seed, mixed with the seed.
std::uint64_t config_hash(const Scenario& s) {
  Scenario t = s;
  t.seed = 0;
  return derive_seed(fnv1a(dump_scenario(t)), s.seed);
}

RunRecord execute(const SweepSpec& spec, const RunSpec& run, const std::string& dir,
                  const std::atomic<bool>* cancel) {
  const Scenario s = resolve_run(spec, run);
  RunRecord rec;
  rec.spec = run;
  TraceRecorder recorder;
  const RunResult r = simulate(s, run.trace ? &recorder : nullptr, cancel);
  rec.status = to_string(r.status);
  rec.reason = r.reason;
  rec.t_end = r.t_end;
  rec.metrics = r.metrics;
  rec.stats = r.stats;
  rec.ticks = r.controller_ticks;
  if (r.status == RunStatus::kInterrupted) return rec;
  if (run.trace) {
    TraceFileInfo info;
    info.config_yaml = dump_scenario(s);
    info.seed = s.seed;
    info.controller = display_name(s.controller.type);
    info.controller_state_names = make_controller(s.controller, s.vehicle)->state_names();
    write_trace_h5((fs::path(dir) / "traces" / (run.id + ".h5")).string(), info, r,
                   recorder.samples, s.output.reference_derivatives);
  }
  // The record comes last: its presence means the run (and its trace) is complete.
  write_file_atomic(record_path(dir, run), serialise(rec, config_hash(s)));
  return rec;
}

}  // namespace

std::map<long, RunRecord> read_run_records(const std::vector<std::string>& dirs,
                                           const SweepSpec& spec) {
  std::map<long, RunRecord> out;
  // Resolving is the slow part (a YAML round trip): once per (scenario, grid point, controller).
  std::map<std::tuple<int, int, int>, Scenario> resolved;
  for (const auto& run : expand(spec)) {
    for (const auto& d : dirs) {
      const std::string text = read_text(record_path(d, run));
      if (text.empty()) continue;
      const auto key = std::make_tuple(run.scenario, run.grid, static_cast<int>(run.controller));
      auto it = resolved.find(key);
      if (it == resolved.end()) it = resolved.emplace(key, resolve_run(spec, run)).first;
      Scenario s = it->second;
      s.seed = run.seed;
      const auto h = config_hash(s);
      if (auto rec = deserialise(text, run, h)) {
        out[run.index] = *rec;
        break;
      }
    }
  }
  return out;
}

SweepOutcome run_sweep(const SweepSpec& spec, const SweepRunOptions& o) {
  const auto all = expand(spec);
  std::vector<RunSpec> mine;
  for (const auto& r : all)
    if (r.index % o.shard.n == o.shard.k) mine.push_back(r);
  SweepOutcome out;
  out.total = static_cast<long>(mine.size());

  // Resume: a run whose complete record (for the same resolved configuration) exists is done.
  std::vector<RunSpec> todo;
  {
    const auto done = read_run_records({o.output_dir}, spec);
    for (const auto& r : mine)
      if (!done.count(r.index)) todo.push_back(r);
    out.skipped = out.total - static_cast<long>(todo.size());
  }
  std::atomic<size_t> next{0};
  std::atomic<long> ran{0}, failed{0};
  std::mutex progress_mutex;
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    while (true) {
      if (o.cancel && o.cancel->load()) return;
      {
        std::lock_guard<std::mutex> lk(error_mutex);
        if (error) return;
      }
      const size_t i = next.fetch_add(1);
      if (i >= todo.size()) return;
      try {
        const RunRecord rec = execute(spec, todo[i], o.output_dir, o.cancel);
        if (rec.status == "interrupted") return;
        ran.fetch_add(1);
        if (rec.status != "ok") failed.fetch_add(1);
        if (o.on_progress) {
          std::lock_guard<std::mutex> lk(progress_mutex);
          o.on_progress({out.skipped + ran.load(), out.total, failed.load(), out.skipped});
        }
      } catch (...) {
        std::lock_guard<std::mutex> lk(error_mutex);
        if (!error) error = std::current_exception();
        return;
      }
    }
  };
  const int jobs = std::max(1, std::min<int>(o.jobs, static_cast<int>(std::max<size_t>(todo.size(), 1))));
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  out.ran = ran.load();
  out.failed = failed.load();
  out.interrupted = o.cancel && o.cancel->load();
  return out;
}

// ---------------------------------------------------------------------------------------------

double t_quantile_975(long dof) {
  static const double table[] = {0,      12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365,
                                 2.306,  2.262,  2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
                                 2.120,  2.110,  2.101, 2.093, 2.086, 2.080, 2.074, 2.069,
                                 2.064,  2.060,  2.056, 2.052, 2.048, 2.045, 2.042};
  if (dof < 1) return NAN;
  if (dof <= 30) return table[dof];
  // Cornish-Fisher expansion around the normal quantile 1.959964.
  const double z = 1.959963985, n = static_cast<double>(dof);
  return z + (z * z * z + z) / (4 * n) + (5 * std::pow(z, 5) + 16 * z * z * z + 3 * z) / (96 * n * n);
}

std::vector<Aggregate> aggregate(const SweepSpec& spec, const std::map<long, RunRecord>& runs) {
  std::vector<Aggregate> out;
  const int G = grid_size(spec);
  for (int sc = 0; sc < static_cast<int>(spec.scenarios.size()); ++sc)
    for (int g = 0; g < G; ++g)
      for (auto c : spec.controllers) {
        Aggregate a;
        a.scenario = spec.scenarios[sc].name;
        a.grid_index = g;
        a.grid = grid_label(spec, g);
        a.controller = display_name(c);
        std::vector<const RunRecord*> ok;
        for (const auto& [i, r] : runs) {
          if (r.spec.scenario != sc || r.spec.grid != g || r.spec.controller != c) continue;
          if (r.status == "ok" && std::isfinite(r.metrics.rmse))
            ok.push_back(&r);
          else
            ++a.failed;
        }
        // Sum in seed order so the result does not depend on which shard ran what.
        std::sort(ok.begin(), ok.end(), [](auto* x, auto* y) { return x->spec.index < y->spec.index; });
        a.n = static_cast<long>(ok.size());
        if (a.n > 0) {
          double s = 0, smax = 0, ssat = 0, su = 0, st = 0;
          for (auto* r : ok) {
            s += r->metrics.rmse;
            smax += r->metrics.max_error;
            ssat += r->metrics.saturation_fraction;
            su += r->metrics.thrust_rms;
            st += r->metrics.torque_rms;
          }
          const double n = static_cast<double>(a.n);
          a.mean = s / n;
          a.max_error_mean = smax / n;
          a.saturation_mean = ssat / n;
          a.thrust_rms_mean = su / n;
          a.torque_rms_mean = st / n;
          if (a.n > 1) {
            double ss = 0;
            for (auto* r : ok) ss += (r->metrics.rmse - a.mean) * (r->metrics.rmse - a.mean);
            a.stddev = std::sqrt(ss / (n - 1));
            a.ci95 = t_quantile_975(a.n - 1) * a.stddev / std::sqrt(n);
          }
        }
        out.push_back(a);
      }
  return out;
}

std::string write_summaries(const std::string& dir, const SweepSpec& spec,
                            const std::map<long, RunRecord>& runs) {
  const auto aggs = aggregate(spec, runs);
  // runs.csv
  std::ostringstream rc;
  rc << "index,id,scenario,grid,grid_label,controller,seed_index,seed,status,reason,t_end,rmse,"
        "rmse_x,rmse_y,rmse_z,max_error,thrust_rms,torque_rms,saturation_fraction,samples,steps,"
        "rhs_evals,error_test_failures,nonlinear_convergence_failures,restarts,ticks\n";
  auto csv_str = [](std::string s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    return q + "\"";
  };
  std::vector<H5Column> cols(26);
  const char* names[] = {"index", "id", "scenario", "grid", "grid_label", "controller",
                         "seed_index", "seed", "status", "reason", "t_end", "rmse", "rmse_x",
                         "rmse_y", "rmse_z", "max_error", "thrust_rms", "torque_rms",
                         "saturation_fraction", "samples", "steps", "rhs_evals",
                         "error_test_failures", "nonlinear_convergence_failures", "restarts",
                         "ticks"};
  const char* units[] = {"", "", "", "", "", "", "", "", "", "", "s", "m", "m", "m", "m", "m",
                         "N", "N m", "", "", "", "", "", "", "", ""};
  for (int i = 0; i < 26; ++i) {
    cols[i].name = names[i];
    cols[i].units = units[i];
  }
  for (int i : {1, 2, 4, 5, 7, 8, 9}) cols[i].is_string = true;
  for (const auto& [i, r] : runs) {
    const auto& m = r.metrics;
    const std::string gl = grid_label(spec, r.spec.grid);
    const std::vector<std::string> str = {
        std::to_string(r.spec.index), r.spec.id, spec.scenarios[r.spec.scenario].name,
        std::to_string(r.spec.grid), gl, display_name(r.spec.controller),
        std::to_string(r.spec.seed_index), std::to_string(r.spec.seed), r.status, r.reason};
    const std::vector<double> num = {
        r.t_end, m.rmse, m.rmse_axis.x(), m.rmse_axis.y(), m.rmse_axis.z(), m.max_error,
        m.thrust_rms, m.torque_rms, m.saturation_fraction, static_cast<double>(m.samples),
        static_cast<double>(r.stats.steps), static_cast<double>(r.stats.rhs_evals),
        static_cast<double>(r.stats.error_test_failures),
        static_cast<double>(r.stats.nonlinear_convergence_failures),
        static_cast<double>(r.stats.restarts), static_cast<double>(r.ticks)};
    for (size_t k = 0; k < str.size(); ++k) rc << (k ? "," : "") << csv_str(str[k]);
    for (double v : num) rc << "," << fmt17(v);
    rc << "\n";
    cols[0].numbers.push_back(static_cast<double>(r.spec.index));
    cols[1].strings.push_back(r.spec.id);
    cols[2].strings.push_back(str[2]);
    cols[3].numbers.push_back(r.spec.grid);
    cols[4].strings.push_back(gl);
    cols[5].strings.push_back(str[5]);
    cols[6].numbers.push_back(r.spec.seed_index);
    cols[7].strings.push_back(str[7]);
    cols[8].strings.push_back(r.status);
    cols[9].strings.push_back(r.reason);
    for (size_t k = 0; k < num.size(); ++k) cols[10 + k].numbers.push_back(num[k]);
  }
  write_file_atomic((fs::path(dir) / "runs.csv").string(), rc.str());

  // summary.csv and the aggregate columns
  std::ostringstream sc;
  sc << "scenario,grid,grid_label,controller,n,failed,rmse_mean,rmse_std,rmse_ci95,"
        "max_error_mean,saturation_mean,thrust_rms_mean,torque_rms_mean\n";
  std::vector<H5Column> ac(13);
  const char* an[] = {"scenario", "grid", "grid_label", "controller", "n", "failed", "rmse_mean",
                      "rmse_std", "rmse_ci95", "max_error_mean", "saturation_mean",
                      "thrust_rms_mean", "torque_rms_mean"};
  const char* au[] = {"", "", "", "", "", "", "m", "m", "m", "m", "", "N", "N m"};
  for (int i = 0; i < 13; ++i) {
    ac[i].name = an[i];
    ac[i].units = au[i];
  }
  for (int i : {0, 2, 3}) ac[i].is_string = true;
  for (const auto& a : aggs) {
    sc << csv_str(a.scenario) << "," << a.grid_index << "," << csv_str(a.grid) << ","
       << a.controller << "," << a.n << "," << a.failed << "," << fmt17(a.mean) << ","
       << fmt17(a.stddev) << "," << fmt17(a.ci95) << "," << fmt17(a.max_error_mean) << ","
       << fmt17(a.saturation_mean) << "," << fmt17(a.thrust_rms_mean) << ","
       << fmt17(a.torque_rms_mean) << "\n";
    ac[0].strings.push_back(a.scenario);
    ac[1].numbers.push_back(a.grid_index);
    ac[2].strings.push_back(a.grid);
    ac[3].strings.push_back(a.controller);
    const double v[] = {static_cast<double>(a.n), static_cast<double>(a.failed), a.mean, a.stddev,
                        a.ci95, a.max_error_mean, a.saturation_mean, a.thrust_rms_mean,
                        a.torque_rms_mean};
    for (int k = 0; k < 9; ++k) ac[4 + k].numbers.push_back(v[k]);
  }
  write_file_atomic((fs::path(dir) / "summary.csv").string(), sc.str());

  // summary.md
  std::ostringstream md;
  char buf[512];
  md << "# Sweep `" << spec.name << "`\n\n";
  const long expected = static_cast<long>(expand(spec).size());
  md << runs.size() << " of " << expected << " runs complete; RMSE of ||p - p_d|| over each "
     << "run's steady-state window, mean ± 95% confidence half-width (Student t) over seeds.\n\n";
  const bool paper = !spec.paper_rmse.empty();
  md << "| scenario | grid point | controller | n | failed | RMSE mean [m] | ± 95% CI [m] | std [m] "
     << "| rotor saturation | " << (paper ? "paper Table 1 [m] |" : "") << "\n";
  md << "|---|---|---|---|---|---|---|---|---|" << (paper ? "---|" : "") << "\n";
  for (const auto& a : aggs) {
    std::snprintf(buf, sizeof buf, "| %s | %s | %s | %ld | %ld | %.5f | %.5f | %.5f | %.3f |",
                  a.scenario.c_str(), a.grid.c_str(), a.controller.c_str(), a.n, a.failed, a.mean,
                  a.ci95, a.stddev, a.saturation_mean);
    md << buf;
    if (paper) {
      auto it = spec.paper_rmse.find(a.controller);
      if (it != spec.paper_rmse.end()) {
        std::snprintf(buf, sizeof buf, " %.6g |", it->second);
        md << buf;
      } else {
        md << " |";
      }
    }
    md << "\n";
  }
  std::vector<const RunRecord*> fails;
  for (const auto& [i, r] : runs)
    if (r.status != "ok") fails.push_back(&r);
  if (!fails.empty()) {
    md << "\n## Failed runs (" << fails.size() << ")\n\n| run | status | reason | t_end [s] |\n|---|---|---|---|\n";
    for (auto* r : fails) {
      std::snprintf(buf, sizeof buf, "| %s | %s | %s | %.3f |\n", r->spec.id.c_str(),
                    r->status.c_str(), r->reason.c_str(), r->t_end);
      md << buf;
    }
  }
  if (static_cast<long>(runs.size()) < expected) {
    md << "\n" << expected - static_cast<long>(runs.size()) << " runs are missing.\n";
  }
  write_file_atomic((fs::path(dir) / "summary.md").string(), md.str());

  write_table_h5((fs::path(dir) / "summary.h5").string(),
                 {H5Group{"runs", cols}, H5Group{"aggregates", ac}},
                 {{"sweep", spec.name}, {"sweep_yaml", spec.text}, {"code_version", version_string()}});
  return md.str();
}

}  // namespace dobibs
