// Running a sweep: the runs of one shard on a pool of worker threads, each run leaving its
// record (and trace) behind; a run whose record exists is skipped (resume).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <optional>
#include <system_error>
#include <thread>

#include "dobibs/core/controller.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/h5_trace.hpp"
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
  if (run.trace) {
    TraceFileInfo info;
    info.config_yaml = dump_scenario(s);
    info.seed = s.seed;
    info.controller = display_name(s.controller.type);
    info.controller_state_names = make_controller(s.controller, s.vehicle)->state_names();
    write_trace_h5((fs::path(dir) / "traces" / (run.id + ".h5")).string(), info, r,
                   *trace);
  }
  // The record comes last: its presence means the run (and its trace) is complete.
  write_file_atomic(records::record_path(dir, run),
                    records::serialise(rec, records::config_hash(s)));
  return rec;
}

}  // namespace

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
    // The scan only reads (one file per run) and nothing is being written yet: an interrupt
    // during it ends the process at once.
    const ExitOnInterrupt scan("scanning the sweep's records (resume)");
    const auto done = read_run_records({o.output_dir}, spec);
    for (const auto& r : mine)
      if (!done.count(r.index)) todo.push_back(r);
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
  const int jobs = std::max(1, std::min<int>(o.jobs, static_cast<int>(std::max<size_t>(todo.size(), 1))));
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
