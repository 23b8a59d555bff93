// `dobibs-sim sweep`: parallel, sharded, resumable sweeps (the directory: sweep_dir.cpp; the SLURM
// plan: sweep_slurm.cpp; merge: merge.cpp).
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
#include "sweep_dir.hpp"

namespace dobibs {

namespace fs = std::filesystem;

namespace {

std::string shard_status_path(const std::string& dir, const Shard& s) {
  return (fs::path(dir) / "shards" /
          (std::to_string(s.k) + "-of-" + std::to_string(s.n) + ".status"))
      .string();
}

bool show_progress(bool quiet) {
  if (quiet || std::getenv("CI") || std::getenv("SLURM_JOB_ID")) return false;
  return isatty(fileno(stderr));
}

int default_jobs() {
  if (const char* c = std::getenv("SLURM_CPUS_PER_TASK"))
    return static_cast<int>(parse_count(c, "SLURM_CPUS_PER_TASK", 1, 4096));
  const unsigned n = std::thread::hardware_concurrency();
  return n > 0 ? static_cast<int>(n) : 1;
}

}  // namespace

int cmd_sweep(const SweepOptions& o, const std::atomic<bool>* cancel) {
  const SweepSpec spec = load_sweep(o.config, o.overrides);
  const std::string dir = o.output.empty() ? spec.output : o.output;
  if (o.plan) return plan_slurm(spec, o, dir);
  check_caller_laws(spec, o.laws ? *o.laws : std::map<std::string, CallerLaw>{});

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
  if (o.laws) ro.laws = *o.laws;
  ro.on_progress = [&](const SweepProgress& p) {
    if (!bar) return;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const long fresh = p.done - p.skipped;
    const double eta = fresh > 0 ? el / fresh * (p.total - p.done) : 0.0;
    const int width = 30;
    const int fill = p.total ? static_cast<int>(width * p.done / p.total) : width;
    std::fprintf(stderr, "\r[%.*s%*s] %ld/%ld runs, %ld failed, %.1f s elapsed, ETA %.1f s ", fill,
                 "##############################", width - fill, "", p.done, p.total, p.failed, el,
                 eta);
    std::fflush(stderr);
  };
  const SweepOutcome out = run_sweep(spec, ro);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (bar) std::fprintf(stderr, "\n");
  for (const auto& n : out.notes) std::fprintf(stderr, "sweep: %s\n", n.c_str());

  std::ostringstream st;
  st << "shard " << shard.k << " of " << shard.n << "\nruns " << out.total << "\nran " << out.ran
     << "\nskipped " << out.skipped << "\nrerun " << out.rerun << "\nstale_temps_removed "
     << out.stale_temps << "\nfailed " << out.failed << "\ncomplete " << (out.interrupted ? 0 : 1)
     << "\n";
  write_file_atomic(shard_status_path(dir, shard), st.str());
  if (!o.quiet)
    std::fprintf(stderr,
                 "sweep %s: %ld runs in shard %d/%d: %ld ran (%ld of them re-run: invalid record "
                 "or trace), %ld already done, %ld failed, %.2f s wall (%d threads)\n",
                 spec.name.c_str(), out.total, shard.k, shard.n, out.ran, out.rerun, out.skipped,
                 out.failed, wall, ro.jobs);
  if (out.stale_temps > 0)
    std::fprintf(stderr, "sweep: removed %ld stale temporary file(s) of interrupted writes\n",
                 out.stale_temps);
  if (out.temps_kept > 0 && !o.quiet)
    std::fprintf(stderr,
                 "sweep: kept %ld temporary file(s): another process works in %s, or they were "
                 "written less than a minute ago (a later sweep or merge removes them)\n",
                 out.temps_kept, dir.c_str());
  if (out.interrupted) {
    std::fprintf(stderr,
                 "sweep interrupted: completed runs are kept; re-run the same command to resume\n");
    return 130;
  }
  if (sharded) return 0;
  const RecordSet records = [&] {
    const ExitOnInterrupt scan("reading the sweep's records");  // read-only, workers joined
    return RecordSet({dir}, spec);
  }();
  const std::string md = write_summaries(dir, spec, records);
  if (!o.quiet) std::fputs(md.c_str(), stdout);
  return 0;
}

}  // namespace dobibs
