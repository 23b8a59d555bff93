// Running a sweep: the runs of one shard on a pool of worker threads, each run appending its
// record to the shard's journal (after its trace, if it keeps one); a run whose valid record
// exists is skipped (resume).
#include <pthread.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <system_error>
#include <thread>

#include "directory.hpp"
#include "dobibs/core/controller.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/core/version.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/h5_trace.hpp"
#include "dobibs/io/trace_reader.hpp"
#include "journal.hpp"
#include "lock.hpp"
#include "records.hpp"

namespace dobibs {

namespace fs = std::filesystem;

namespace {

/// The most worker threads the process's address-space limit (RLIMIT_AS, `ulimit -v`) leaves
/// room for, at most `jobs`; `jobs` when there is no limit. Each thread maps its stack, and
/// glibc gives each of the first 8 x cores threads a malloc arena that reserves 64 MiB of
/// address space; 64 MiB more stay for the runs themselves. Under a tight limit, more threads
/// than that make allocations fail inside the integrators, where the libraries do not all
/// recover (a run must fail cleanly or not start). The thread count changes no result.
int address_space_cap(int jobs, std::string& note) {
  rlimit as{};
  if (getrlimit(RLIMIT_AS, &as) != 0 || as.rlim_cur == RLIM_INFINITY) return jobs;
  long pages = 0;
  std::ifstream statm("/proc/self/statm");
  if (!(statm >> pages) || pages <= 0) return jobs;
  const double mib = 1024.0 * 1024.0;
  const double used = static_cast<double>(pages) * static_cast<double>(sysconf(_SC_PAGESIZE)) / mib;
  const double limit = static_cast<double>(as.rlim_cur) / mib;
  std::size_t stack_bytes = 8u << 20;
  pthread_attr_t attr;
  if (pthread_getattr_default_np(&attr) == 0) {
    pthread_attr_getstacksize(&attr, &stack_bytes);
    pthread_attr_destroy(&attr);
  }
  const double stack = static_cast<double>(stack_bytes) / mib;
  const long cores = std::max(1L, sysconf(_SC_NPROCESSORS_ONLN));
  const auto need = [&](int n) {
    return 64.0 + n * stack + 64.0 * static_cast<double>(std::min<long>(n, 8 * cores));
  };
  int n = jobs;
  while (n > 1 && used + need(n) > limit) --n;
  if (n < jobs) {
    char b[320];
    std::snprintf(b, sizeof b,
                  "sweep: -j %d lowered to %d worker thread(s): the address-space limit (ulimit "
                  "-v, %.0f MiB, %.0f MiB in use) leaves room for %d (each maps a %.0f MiB stack "
                  "and up to a 64 MiB malloc arena); results do not depend on the thread count\n",
                  jobs, n, limit, used, n, stack);
    note = b;
  }
  return n;
}

/// The resolved scenarios of the groups the workers are on (a run is its group's scenario with
/// the run's seed), so that a group is resolved once, not once per run. Runs go in index order,
/// so the oldest groups are dropped first.
class GroupCache {
 public:
  GroupCache(const SweepSpec& spec, std::size_t capacity) : spec_(spec), capacity_(capacity) {}
  std::shared_ptr<const Scenario> get(const RunSpec& run) {
    const long g = group_index(spec_, run);
    {
      std::lock_guard<std::mutex> lk(m_);
      if (auto it = cache_.find(g); it != cache_.end()) return it->second;
    }
    RunSpec r = run;
    r.seed = 0;
    auto s = std::make_shared<const Scenario>(resolve_run(spec_, r));
    std::lock_guard<std::mutex> lk(m_);
    auto [it, fresh] = cache_.emplace(g, s);
    while (cache_.size() > capacity_) cache_.erase(cache_.begin());
    return fresh ? s : it->second;
  }

 private:
  const SweepSpec& spec_;
  std::size_t capacity_;
  std::mutex m_;
  std::map<long, std::shared_ptr<const Scenario>> cache_;
};

RunRecord execute(const SweepSpec& spec, const RunSpec& run, const SweepRunOptions& o,
                  GroupCache& groups, journal::Writer& journal) {
  Scenario s = *groups.get(run);
  s.seed = run.seed;
  RunRecord rec;
  rec.spec = run;
  const SweepController& law = spec.controllers[run.controller_index];
  const CallerLaw* caller = law.python ? &o.laws.at(law.name) : nullptr;
  std::optional<TraceBuffer> trace;
  if (run.trace) {
    if (caller)
      trace.emplace(s, caller->log_channels);
    else
      trace.emplace(s);
  }
  const RunResult r =
      simulate(s, trace ? &*trace : nullptr, o.cancel, caller ? caller->make(s) : nullptr);
  rec.status = to_string(r.status);
  rec.reason = r.reason;
  rec.t_end = r.t_end;
  rec.metrics = r.metrics;
  rec.stats = r.stats;
  rec.ticks = r.controller_ticks;
  if (r.status == RunStatus::kInterrupted) return rec;
  if (rec.status == "ok" && rec.metrics.samples == 0) {
    // Validation rejects a window between two output samples (scenario_checks.cpp); should a
    // run still end with none, its NaN RMSE is a failure in every table, not an "ok" run.
    rec.status = "no_metric_samples";
    rec.reason = "no output sample fell in the metrics window";
  }
  if (run.trace) {
    TraceFileInfo info;
    info.config_yaml = dump_scenario(s);
    info.seed = s.seed;
    info.controller = law.label;
    info.controller_state_names =
        caller ? caller->state_names : make_controller(s.controller, s.vehicle)->state_names();
    write_trace_h5(trace_path(o.output_dir, run), info, r, *trace);
  }
  // The record comes last: its presence means the run (and its trace) is complete.
  journal.append(records::encode(rec, run_config_hash(spec, run)));
  return rec;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string host_name() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

}  // namespace

void check_caller_laws(const SweepSpec& spec, const std::map<std::string, CallerLaw>& laws) {
  for (const auto& c : spec.controllers)
    if (c.python && !laws.count(c.name))
      throw ConfigError(spec.file + ": laws." + c.name +
                        ": a Python law (type: python) is flown from Python: dobibs.sweep(spec, "
                        "laws={'" +
                        c.name +
                        "': YourController}); dobibs-sim merges and summarises such a sweep's "
                        "directory but cannot fly it");
}

SweepOutcome run_sweep(const SweepSpec& spec, const SweepRunOptions& o) {
  check_caller_laws(spec, o.laws);
  check_layout(o.output_dir);
  const long n_runs = run_count(spec);
  SweepOutcome out;
  for (long i = o.shard.k; i < n_runs; i += o.shard.n) ++out.total;

  std::error_code ec;
  fs::create_directories(o.output_dir, ec);
  // Membership of the directory: taken exclusively first, so that when no other process
  // works in it the stale temporaries of killed ones are removed; then held shared until the
  // end (merge and other shards hold it shared too).
  sweeplock::LockFile dir_lock((fs::path(o.output_dir) / "sweep.lock").string());
  using R = sweeplock::LockFile::Result;
  {
    const ExitOnInterrupt scan("checking the sweep's directory");
    const R alone = dir_lock.lock(sweeplock::Range::kMember, true, false);
    if (alone == R::kBusy) dir_lock.lock(sweeplock::Range::kMember, false, true);
    const auto [removed, kept] = sweepdir::stale_temps(o.output_dir, alone == R::kLocked);
    out.stale_temps = removed;
    out.temps_kept = kept;
    if (alone == R::kLocked) dir_lock.lock(sweeplock::Range::kMember, false, true);
    if (alone == R::kUnsupported)
      out.notes.push_back(
          "warning: " + dir_lock.path() + ": the file system does not support locks (" +
          dir_lock.unsupported_reason() +
          "): other processes in this directory (another shard, a second run of this shard) are "
          "not detected and temporary files of killed processes are kept; two different sweeps "
          "starting here at once are still told apart (sweep.origin is created atomically)");
  }

  journal::Session session;
  session.code_version = version_string();
  session.sweep = spec.name;
  session.shard = std::to_string(o.shard.k) + "/" + std::to_string(o.shard.n);
  session.pid = static_cast<long>(::getpid());
  session.host = host_name();
  session.started = utc_now();
  session.fields = records::field_names();
  std::string lock_note;
  journal::Writer writer(o.output_dir, o.shard, session, &lock_note);
  if (!lock_note.empty() && out.notes.empty()) out.notes.push_back(lock_note);

  // Resume: a run whose valid record (same run, configuration and code version, checksum,
  // trace) exists is done; an invalid one is reported and run again.
  std::vector<long> todo;
  {
    // The scan only reads and nothing is being written yet: an interrupt ends the process.
    const ExitOnInterrupt scan("scanning the sweep's records (resume)");
    long reported = 0, more = 0;
    const RecordSet done({o.output_dir}, spec, [&](const RejectedRun& x) {
      if (x.index >= 0 && x.index % o.shard.n != o.shard.k) return;
      if (x.index >= 0) ++out.rerun;
      if (reported++ < 20)
        std::fprintf(stderr, "sweep: re-run %s: invalid record or trace: %s\n",
                     x.id.empty() ? "(unknown run)" : x.id.c_str(), x.problem.c_str());
      else
        ++more;
    });
    if (more > 0)
      std::fprintf(stderr, "sweep: ... and %ld more invalid records or traces (run again)\n", more);
    for (long i = o.shard.k; i < n_runs; i += o.shard.n)
      if (!done.has(i)) todo.push_back(i);
    out.skipped = out.total - static_cast<long>(todo.size());
  }
  // The caller's flag, or the process's (a trace write polls the latter).
  const auto stopped = [&] { return (o.cancel && o.cancel->load()) || interrupt_requested(); };
  std::string cap_note;
  const int jobs = address_space_cap(
      std::max(1, std::min<int>(o.jobs, static_cast<int>(std::max<size_t>(todo.size(), 1)))),
      cap_note);
  GroupCache groups(spec, std::max<std::size_t>(
                              64, 4 * static_cast<std::size_t>(jobs) * spec.controllers.size()));
  std::atomic<size_t> next{0};
  std::atomic<long> ran{0}, failed{0};
  std::mutex progress_mutex;
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    while (true) {
      if (stopped()) return;
      {
        std::lock_guard<std::mutex> lk(error_mutex);
        if (error) return;
      }
      const size_t i = next.fetch_add(1);
      if (i >= todo.size()) return;
      try {
        const RunRecord rec = execute(spec, run_at(spec, todo[i]), o, groups, writer);
        if (rec.status == "interrupted") return;
        ran.fetch_add(1);
        if (rec.status != "ok") failed.fetch_add(1);
        if (o.on_progress) {
          std::lock_guard<std::mutex> lk(progress_mutex);
          o.on_progress({out.skipped + ran.load(), out.total, failed.load(), out.skipped});
        }
      } catch (const Interrupted&) {
        return;  // during the run's trace write (its temporary file is removed): no record
      } catch (...) {
        std::lock_guard<std::mutex> lk(error_mutex);
        if (!error) error = std::current_exception();
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  std::string thread_note;
  // A thread that cannot be created (RLIMIT_NPROC, address space) must not end in
  // std::terminate: carry on with the threads started, or on this thread if none.
  for (int j = 0; j < jobs; ++j) {
    try {
      pool.emplace_back(worker);
    } catch (const std::system_error& e) {
      thread_note = "warning: started " + std::to_string(pool.size()) + " of " +
                    std::to_string(jobs) + " worker threads (" + e.what() + "); continued with " +
                    std::to_string(std::max<size_t>(pool.size(), 1)) + "\n";
      break;
    }
  }
  if (pool.empty()) worker();
  for (auto& t : pool) t.join();
  // After the work, so that an error (reported by the caller) stays the first line on stderr.
  if (!error && !cap_note.empty()) std::fputs(cap_note.c_str(), stderr);
  if (!error && !thread_note.empty()) std::fputs(thread_note.c_str(), stderr);
  if (error) std::rethrow_exception(error);
  out.ran = ran.load();
  out.failed = failed.load();
  out.interrupted = stopped();
  writer.finish({"ran=" + std::to_string(out.ran), "failed=" + std::to_string(out.failed),
                 "skipped=" + std::to_string(out.skipped), "rerun=" + std::to_string(out.rerun),
                 "complete=" + std::string(out.interrupted ? "0" : "1"), "ended=" + utc_now()});
  return out;
}

}  // namespace dobibs
