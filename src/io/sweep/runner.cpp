// Running a sweep: the runs of one shard on a pool of worker threads, each run leaving its
// record (and trace) behind; a run whose record exists is skipped (resume).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <system_error>
#include <thread>

#include "dobibs/core/controller.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/h5_trace.hpp"
#include "dobibs/io/trace_reader.hpp"
#include "records.hpp"

namespace dobibs {

namespace fs = std::filesystem;

namespace {

RunRecord execute(const SweepSpec& spec, const RunSpec& run, const std::string& dir,
                  const std::atomic<bool>* cancel) {
  const Scenario s = resolve_run(spec, run);
  RunRecord rec;
  rec.spec = run;
  std::optional<TraceBuffer> trace;
  if (run.trace) trace.emplace(s);
  const RunResult r = simulate(s, trace ? &*trace : nullptr, cancel);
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
    info.controller = display_name(s.controller.type);
    info.controller_state_names = make_controller(s.controller, s.vehicle)->state_names();
    write_trace_h5(trace_path(dir, run), info, r, *trace);
  }
  // The record comes last: its presence means the run (and its trace) is complete.
  write_file_atomic(records::record_path(dir, run),
                    records::serialise(rec, records::config_hash(s)));
  return rec;
}

/// Remove the temporaries (".NAME.tmp.PID.N", io/atomic_file) of these runs' records and traces
/// left by an interrupted or killed earlier process. Only names of this shard's own runs: another
/// shard writing into the same directory at the same time keeps its files. Returns the count.
long remove_stale_temps(const std::string& dir, const std::vector<RunSpec>& runs) {
  // Per directory, the file names whose temporaries are ours.
  std::map<fs::path, std::set<std::string>> ours;
  for (const auto& r : runs)
    for (const fs::path& p : {fs::path(records::record_path(dir, r)), fs::path(trace_path(dir, r))})
      ours[p.parent_path()].insert(p.filename().string());
  long removed = 0;
  for (const auto& [d, names] : ours) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(d, ec)) {
      const std::string n = e.path().filename().string();
      const auto tmp = n.find(".tmp.");
      if (n.size() < 2 || n[0] != '.' || tmp == std::string::npos) continue;
      if (!names.count(n.substr(1, tmp - 1))) continue;
      std::error_code rm;
      if (e.is_regular_file(rm) && fs::remove(e.path(), rm)) ++removed;
    }
  }
  return removed;
}

}  // namespace

SweepOutcome run_sweep(const SweepSpec& spec, const SweepRunOptions& o) {
  const auto all = expand(spec);
  std::vector<RunSpec> mine;
  for (const auto& r : all)
    if (r.index % o.shard.n == o.shard.k) mine.push_back(r);
  SweepOutcome out;
  out.total = static_cast<long>(mine.size());

  // Resume: a run whose valid record (same run, configuration and code version, checksum,
  // trace) exists is done; an invalid one is reported and run again.
  std::vector<RunSpec> todo;
  {
    // The scan only reads (one file per run) and nothing is being written yet: an interrupt
    // during it ends the process at once.
    const ExitOnInterrupt scan("scanning the sweep's records (resume)");
    out.stale_temps = remove_stale_temps(o.output_dir, mine);
    std::vector<RejectedRun> rejected;
    const auto done = read_run_records({o.output_dir}, spec, &rejected);
    std::set<long> in_shard;
    for (const auto& r : mine) {
      in_shard.insert(r.index);
      if (!done.count(r.index)) todo.push_back(r);
    }
    for (const auto& x : rejected) {
      if (!in_shard.count(x.index)) continue;
      ++out.rerun;
      std::fprintf(stderr, "sweep: re-run %s: invalid record or trace: %s\n", x.id.c_str(),
                   x.problem.c_str());
    }
    out.skipped = out.total - static_cast<long>(todo.size());
  }
  // The caller's flag, or the process's (a trace write polls the latter).
  const auto stopped = [&] { return (o.cancel && o.cancel->load()) || interrupt_requested(); };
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
        const RunRecord rec = execute(spec, todo[i], o.output_dir, o.cancel);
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
  const int jobs =
      std::max(1, std::min<int>(o.jobs, static_cast<int>(std::max<size_t>(todo.size(), 1))));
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
  if (!error && !thread_note.empty()) std::fputs(thread_note.c_str(), stderr);
  if (error) std::rethrow_exception(error);
  out.ran = ran.load();
  out.failed = failed.load();
  out.interrupted = stopped();
  return out;
}

}  // namespace dobibs
