// `dobibs-sim sweep` and `dobibs-sim merge`: parallel, sharded, resumable sweeps.
#include "dobibs/io/sweep.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "dobibs/cli/commands.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/io/atomic_file.hpp"

namespace dobibs {

namespace fs = std::filesystem;

namespace {

/// The sweep a directory belongs to: the spec file (absolute) and the --set overrides.
struct SweepOrigin {
  std::string file;
  std::vector<std::string> overrides;
};

void write_origin(const std::string& dir, const SweepOrigin& o) {
  std::ostringstream s;
  s << "sweep_file " << o.file << "\n";
  for (const auto& x : o.overrides) s << "set " << x << "\n";
  write_file_atomic((fs::path(dir) / "sweep.origin").string(), s.str());
}

std::optional<SweepOrigin> read_origin(const std::string& dir) {
  const std::string path = (fs::path(dir) / "sweep.origin").string();
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(path, ec))) return std::nullopt;
  std::istringstream in(read_text_file(path));
  SweepOrigin o;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("sweep_file ", 0) == 0) o.file = line.substr(11);
    if (line.rfind("set ", 0) == 0) o.overrides.push_back(line.substr(4));
  }
  return o;
}

/// Before anything is written to a sweep's directory: each file the sweep writes there must be
/// new or replaceable (a regular file that no input is: atomic_file.hpp); anything under runs/,
/// traces/ and shards/ that is not a directory must be too (a symlink, FIFO or device there is
/// refused, whichever run it belongs to). Creates nothing.
void check_sweep_outputs(const std::string& dir) {
  for (const char* f : {"sweep.sbatch", "runs.csv", "summary.csv", "summary.md", "summary.h5"})
    check_replaceable_output((fs::path(dir) / f).string());
  for (const char* sub : {"runs", "traces", "shards", "slurm"}) {
    const fs::path root = fs::path(dir) / sub;
    std::error_code ec;
    const auto st = fs::symlink_status(root, ec);
    if (!fs::exists(st)) continue;
    if (!fs::is_directory(st)) {
      check_replaceable_output(root.string());  // names a symlink, FIFO or device as such
      throw ConfigError("cannot write " + root.string() + ": expected a directory, found a file");
    }
    for (auto it = fs::recursive_directory_iterator(root, ec); !ec && it != fs::recursive_directory_iterator();
         it.increment(ec)) {
      check_interrupt("checking the sweep's output directory");
      if (!fs::is_directory(it->symlink_status(ec))) check_replaceable_output(it->path().string());
    }
  }
}

/// Make `dir` this sweep's: a new path, an empty directory or a directory whose sweep.origin
/// names the same sweep file and overrides; never a directory holding anything else (its files
/// would be replaced). Checks every output first, then creates the directory and writes
/// sweep.origin.
void claim_directory(const std::string& dir, const SweepOrigin& origin) {
  check_sweep_outputs(dir);
  std::error_code ec;
  std::optional<SweepOrigin> prev;
  if (fs::is_directory(fs::status(dir, ec))) {
    prev = read_origin(dir);
    if (!prev) {
      // Entries other than another shard's sweep.origin being written (it renames its
      // temporary file into place before it writes anything else, hence the second look).
      bool foreign = false;
      for (const auto& e : fs::directory_iterator(dir, ec))
        foreign = foreign || e.path().filename().string().rfind(".sweep.origin.tmp.", 0) != 0;
      if (foreign) prev = read_origin(dir);
      if (foreign && !prev)
        throw ConfigError(dir + ": not empty and not a sweep output directory (no sweep.origin); "
                          "refusing to write into it: choose a new or empty -o directory");
    }
    if (prev && (prev->file != origin.file || prev->overrides != origin.overrides))
      throw ConfigError(dir + ": holds results of another sweep (" + prev->file +
                        "); choose another -o directory");
  }
  try {
    // Creates the directory and probes it with a temporary file (sweep.origin, once read, is an
    // input and never replaced).
    check_output_path((fs::path(dir) / "runs.csv").string());
  } catch (const OutputError& e) {
    throw ConfigError(std::string("output directory: ") + e.what());
  }
  if (!prev) write_origin(dir, origin);
}

std::string shard_status_path(const std::string& dir, const Shard& s) {
  return (fs::path(dir) / "shards" / (std::to_string(s.k) + "-of-" + std::to_string(s.n) + ".status")).string();
}

bool show_progress(bool quiet) {
  if (quiet || std::getenv("CI") || std::getenv("SLURM_JOB_ID")) return false;
  return isatty(fileno(stderr));
}

/// One word for a POSIX shell: single-quoted, each ' written as '\''.
std::string shell_quote(const std::string& word) {
  std::string q = "'";
  for (const char c : word) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

int default_jobs() {
  if (const char* c = std::getenv("SLURM_CPUS_PER_TASK"))
    return static_cast<int>(parse_count(c, "SLURM_CPUS_PER_TASK", 1, 4096));
  const unsigned n = std::thread::hardware_concurrency();
  return n > 0 ? static_cast<int>(n) : 1;
}

std::string find_template() {
  std::vector<fs::path> candidates;
  if (const char* d = std::getenv("DOBIBS_TEMPLATE_DIR")) candidates.emplace_back(d);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    candidates.push_back(exe.parent_path() / ".." / "share" / "dobibs-sim" / "slurm");
    candidates.push_back(exe.parent_path() / ".." / "scripts" / "slurm");
  }
#ifdef DOBIBS_SOURCE_DIR
  candidates.push_back(fs::path(DOBIBS_SOURCE_DIR) / "scripts" / "slurm");
#endif
  for (const auto& c : candidates) {
    const fs::path f = c / "sweep.sbatch.in";
    if (fs::exists(f, ec)) return f.string();
  }
  throw ConfigError("cannot find scripts/slurm/sweep.sbatch.in (set DOBIBS_TEMPLATE_DIR)");
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size()))
    s.replace(p, from.size(), to);
  return s;
}

SweepOrigin sweep_origin(const SweepOptions& o) {
  return {fs::absolute(o.config).lexically_normal().string(), o.overrides};
}

int plan(const SweepSpec& spec, const SweepOptions& o, const std::string& dir) {
  const auto runs = expand(spec);
  // Calibrate on the first run, shortened to at most 5 simulated seconds.
  Scenario s = resolve_run(spec, runs.front());
  const double full = s.duration;
  s.duration = std::min(full, 5.0);
  s.metrics.window_start = 0.0;
  s.metrics.window_end.reset();
  check_scenario(s);
  const auto t0 = std::chrono::steady_clock::now();
  simulate(s);
  check_interrupt("calibrating the plan");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double per_run = wall * full / s.duration;
  const double core_hours = per_run * static_cast<double>(runs.size()) / 3600.0;
  const int tasks = o.plan_tasks > 0 ? o.plan_tasks
                                     : static_cast<int>(std::clamp<long>(static_cast<long>(runs.size()) / 50, 1, 1000));
  const int cpus = o.jobs > 0 ? o.jobs : 2;
  // Time limit: the task's share of the work on its cores, times 3 for safety, at least 5 min.
  const double task_seconds = per_run * std::ceil(static_cast<double>(runs.size()) / tasks) / cpus;
  const long limit_min = std::max<long>(5, static_cast<long>(std::ceil(3.0 * task_seconds / 60.0)));
  std::printf("sweep        %s (%s)\n", spec.name.c_str(), spec.file.c_str());
  std::printf("runs         %zu = %zu scenarios x %d grid points x %d seeds x %zu controllers\n",
              runs.size(), spec.scenarios.size(), grid_size(spec), spec.seeds, spec.controllers.size());
  std::printf("calibration  %.3f s wall for %.1f simulated s -> %.3f s per run\n", wall, s.duration, per_run);
  std::printf("estimate     %.4f core-hours in all\n", core_hours);

  std::ifstream in(find_template());
  std::stringstream ts;
  ts << in.rdbuf();
  std::string script = ts.str();
  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  std::string sets;
  for (const auto& x : o.overrides) sets += " --set " + shell_quote(x);
  script = replace_all(script, "@JOB_NAME@", spec.name);
  script = replace_all(script, "@ARRAY@", "0-" + std::to_string(tasks - 1));
  script = replace_all(script, "@TASKS@", std::to_string(tasks));
  // The sbatch options: flags over the sweep's `slurm:` section; lists are appended.
  const auto pick = [](const std::string& flag, const std::string& key) { return flag.empty() ? key : flag; };
  std::vector<std::string> options;
  const auto option = [&](const char* name, const std::string& value) {
    if (!value.empty()) options.push_back(std::string("--") + name + "=" + value);
  };
  option("partition", pick(o.partition, spec.slurm.partition));
  option("account", pick(o.account, spec.slurm.account));
  option("mem", pick(o.mem, spec.slurm.mem));
  for (const auto* list : {&spec.slurm.sbatch, &o.sbatch})
    for (const auto& x : *list) {
      if (x.rfind("--", 0) != 0 && x.rfind("-", 0) != 0)
        throw ConfigError("--sbatch / slurm.sbatch: expected an sbatch option such as --qos=short, got '" + x + "'");
      if (x.find('\n') != std::string::npos) throw ConfigError("--sbatch: '" + x + "' spans lines");
      options.push_back(x);
    }
  std::string extra;
  for (const auto& x : options) extra += "#SBATCH " + x + "\n";
  std::string preamble = spec.slurm.preamble;
  if (!preamble.empty() && preamble.back() != '\n') preamble += "\n";
  for (const auto& x : o.preamble) preamble += x + "\n";
  const std::string time = pick(o.time, spec.slurm.time);
  // Absolute paths baked into the script: on a cluster they must name the same files there.
  const std::string output_abs = fs::absolute(dir).string();
  const std::string sweep_abs = fs::absolute(spec.file).string();
  const std::string paths = exe + ", " + sweep_abs + " (and the scenario files it names), " + output_abs;
  script = replace_all(script, "@TIME@", time.empty() ? std::to_string(limit_min) : time);
  script = replace_all(script, "@SBATCH_EXTRA@", extra);
  script = replace_all(script, "@PREAMBLE@", preamble);
  script = replace_all(script, "@PATHS@", paths);
  script = replace_all(script, "@CPUS@", std::to_string(cpus));
  // The exec line takes shell-quoted words (a path may hold spaces, quotes or '$').
  script = replace_all(script, "@OUTPUT_Q@", shell_quote(output_abs));
  script = replace_all(script, "@SWEEP_Q@", shell_quote(sweep_abs));
  script = replace_all(script, "@DOBIBS_Q@", shell_quote(exe));
  script = replace_all(script, "@OUTPUT@", output_abs);
  script = replace_all(script, "@SWEEP@", sweep_abs);
  script = replace_all(script, "@DOBIBS@", exe);
  script = replace_all(script, "@SETS@", sets);
  // The array tasks run `sweep` into this directory: it is this sweep's from now on.
  claim_directory(dir, sweep_origin(o));
  // slurmd opens the --output/--error files before the script runs: their directory must exist.
  fs::create_directories(fs::path(dir) / "slurm");
  const std::string path = (fs::path(dir) / "sweep.sbatch").string();
  write_file_atomic(path, script);
  std::printf("sbatch       %s (array 0-%d, %d cpus per task, time limit %s)\n", path.c_str(),
              tasks - 1, cpus, time.empty() ? (std::to_string(limit_min) + " min").c_str() : time.c_str());
  for (const auto& x : options) std::printf("             #SBATCH %s\n", x.c_str());
  std::fprintf(stderr,
               "warning: %s names absolute paths that must exist on the cluster's compute nodes "
               "(shared file system, same layout): the executable %s, the sweep file %s and the "
               "scenario files it names, and the output directory %s; plan on the cluster itself "
               "if they differ there\n",
               path.c_str(), exe.c_str(), sweep_abs.c_str(), output_abs.c_str());
  std::printf("\nOn the cluster:\n  sbatch --wait %s\n  %s merge %s\n", path.c_str(), exe.c_str(),
              fs::absolute(dir).string().c_str());
  return 0;
}

/// Report shard completeness against the expected runs. Returns the number of missing runs.
long report_missing(const SweepSpec& spec, const std::map<long, RunRecord>& runs,
                    const std::vector<std::string>& dirs) {
  const auto all = expand(spec);
  // Which sharding was used: from the status files (first one found), else 1.
  int n_shards = 0;
  for (const auto& d : dirs) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(fs::path(d) / "shards", ec)) {
      const std::string name = e.path().filename().string();
      const auto of = name.find("-of-");
      if (of != std::string::npos) n_shards = std::max(n_shards, std::atoi(name.c_str() + of + 4));
    }
  }
  if (n_shards < 1) n_shards = 1;
  std::map<int, long> missing_by_shard;
  long missing = 0;
  for (const auto& r : all)
    if (!runs.count(r.index)) {
      ++missing;
      ++missing_by_shard[static_cast<int>(r.index % n_shards)];
    }
  for (const auto& [k, m] : missing_by_shard)
    std::fprintf(stderr, "merge: shard %d of %d is incomplete: %ld of its runs are missing "
                 "(resubmit it: --shard %d/%d, or sbatch --array=%d)\n",
                 k, n_shards, m, k, n_shards, k);
  return missing;
}

}  // namespace

int cmd_sweep(const SweepOptions& o, const std::atomic<bool>* cancel) {
  const SweepSpec spec = load_sweep(o.config, o.overrides);
  const std::string dir = o.output.empty() ? spec.output : o.output;
  if (o.plan) return plan(spec, o, dir);

  Shard shard;
  bool sharded = false;
  if (!o.shard.empty()) {
    const auto s = parse_shard(o.shard);
    if (!s) throw ConfigError("--shard: expected K/N with 0 <= K < N, got '" + o.shard + "'");
    shard = *s;
    sharded = shard.n > 1;
  } else if (const auto s = shard_from_slurm_env()) {
    shard = *s;
    sharded = shard.n > 1;
  }
  const int jobs = o.jobs > 0 ? o.jobs : default_jobs();  // a bad SLURM_CPUS_PER_TASK: exit 2 now
  // A directory holds one sweep: refuse to mix in results of another, or to adopt other files.
  claim_directory(dir, sweep_origin(o));

  const bool bar = show_progress(o.quiet);
  const auto t0 = std::chrono::steady_clock::now();
  SweepRunOptions ro;
  ro.output_dir = dir;
  ro.jobs = jobs;
  ro.shard = shard;
  ro.cancel = cancel;
  ro.on_progress = [&](const SweepProgress& p) {
    if (!bar) return;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const long fresh = p.done - p.skipped;
    const double eta = fresh > 0 ? el / fresh * (p.total - p.done) : 0.0;
    const int width = 30;
    const int fill = p.total ? static_cast<int>(width * p.done / p.total) : width;
    std::fprintf(stderr, "\r[%.*s%*s] %ld/%ld runs, %ld failed, %.1f s elapsed, ETA %.1f s ",
                 fill, "##############################", width - fill, "", p.done, p.total,
                 p.failed, el, eta);
    std::fflush(stderr);
  };
  const SweepOutcome out = run_sweep(spec, ro);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (bar) std::fprintf(stderr, "\n");

  std::ostringstream st;
  st << "shard " << shard.k << " of " << shard.n << "\nruns " << out.total << "\nran " << out.ran
     << "\nskipped " << out.skipped << "\nrerun " << out.rerun << "\nstale_temps_removed "
     << out.stale_temps << "\nfailed " << out.failed << "\ncomplete "
     << (out.interrupted ? 0 : 1) << "\n";
  write_file_atomic(shard_status_path(dir, shard), st.str());
  if (!o.quiet)
    std::fprintf(stderr, "sweep %s: %ld runs in shard %d/%d: %ld ran (%ld of them re-run: invalid record or trace), %ld already done, %ld failed, %.2f s wall (%d threads)\n",
                 spec.name.c_str(), out.total, shard.k, shard.n, out.ran, out.rerun, out.skipped, out.failed,
                 wall, ro.jobs);
  if (out.stale_temps > 0)
    std::fprintf(stderr, "sweep: removed %ld stale temporary file(s) of interrupted writes\n",
                 out.stale_temps);
  if (out.interrupted) {
    std::fprintf(stderr, "sweep interrupted: completed runs are kept; re-run the same command to resume\n");
    return 130;
  }
  if (sharded) return 0;
  const auto runs = [&] {
    const ExitOnInterrupt scan("reading the sweep's records");  // read-only, workers joined
    return read_run_records({dir}, spec);
  }();
  const std::string md = write_summaries(dir, spec, runs);
  if (!o.quiet) std::fputs(md.c_str(), stdout);
  return 0;
}

namespace {
/// merge -o: a new path, an empty directory, or a directory of the same sweep; every summary
/// file it would write must be writable (checked before reading any record).
void check_merge_output(const std::string& out, const SweepOrigin& origin) {
  std::error_code ec;
  const auto st = fs::symlink_status(out, ec);
  if (fs::exists(st)) {
    if (!fs::is_directory(st))
      throw ConfigError("merge -o " + out + ": not a directory (a new path, an empty directory "
                        "or a directory of the same sweep)");
    const auto other = read_origin(out);
    if (other && (other->file != origin.file || other->overrides != origin.overrides))
      throw ConfigError("merge -o " + out + ": belongs to another sweep (" + other->file + ")");
    if (!other && !fs::is_empty(out, ec))
      throw ConfigError("merge -o " + out + ": not empty and not a sweep output directory "
                        "(no sweep.origin); refusing to write into it");
  }
  for (const char* f : {"runs.csv", "summary.csv", "summary.md", "summary.h5"}) {
    const fs::path p = fs::path(out) / f;
    check_output_path(p.string());
  }
}
}  // namespace

int cmd_merge(const MergeOptions& o) {
  const auto origin = read_origin(o.dirs.front());
  if (!origin) throw ConfigError(o.dirs.front() + ": not a sweep output directory (no sweep.origin)");
  for (const auto& d : o.dirs) {
    const auto other = read_origin(d);
    if (!other) throw ConfigError(d + ": not a sweep output directory (no sweep.origin)");
    if (other->file != origin->file || other->overrides != origin->overrides)
      throw ConfigError(d + ": belongs to another sweep (" + other->file + ")");
  }
  const SweepSpec spec = load_sweep(origin->file, origin->overrides);
  const std::string out = o.output.empty() ? o.dirs.front() : o.output;
  check_merge_output(out, *origin);
  std::vector<RejectedRun> rejected;
  const auto runs = [&] {
    const ExitOnInterrupt scan("reading the shards' records");  // nothing written yet
    return read_run_records(o.dirs, spec, &rejected);
  }();
  for (const auto& x : rejected)
    std::fprintf(stderr, "merge: %s: invalid record, counted as missing: %s\n", x.id.c_str(),
                 x.problem.c_str());
  if (out != o.dirs.front()) {
    fs::create_directories(out);
    write_origin(out, *origin);
  }
  const long missing = report_missing(spec, runs, o.dirs);
  const std::string md = write_summaries(out, spec, runs);
  std::fputs(md.c_str(), stdout);
  long failed = 0;
  for (const auto& [i, r] : runs) failed += r.status != "ok";
  std::fprintf(stderr, "merge: %zu runs found, %ld missing, %ld failed\n", runs.size(), missing, failed);
  return missing > 0 ? 3 : 0;
}

}  // namespace dobibs
