// The calibration of `dobibs-sim sweep --plan` (plan_calibration.hpp).
//
// Calibration runs a few real shards of the sweep (run_sweep: the same per-run work a task does,
// records and traces included) into a scratch directory, each a stride sample over the whole
// sweep, and reads their CPU time (user + system). A task's fixed cost is what this process spent
// before the plan (start, loading and checking the sweep, as every task does) plus the cost of a
// shard without runs (listing the runs, the resume scan).
#include "plan_calibration.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numeric>

#include "dobibs/cli/commands.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/io/atomic_file.hpp"

namespace dobibs {

namespace fs = std::filesystem;

namespace {

/// A scratch directory removed with everything in it when the plan ends (also on an error).
class ScratchDir {
 public:
  ScratchDir() {
    const fs::path base = fs::temp_directory_path();
    std::string pattern = (base / "dobibs-plan.XXXXXX").string();
    if (!::mkdtemp(pattern.data()))
      throw OutputError("cannot create a scratch directory for the calibration in " +
                        base.string());
    path_ = pattern;
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace

/// CPU time of this process so far (every thread, user + system) [s].
double process_cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::uint64_t count_runs(const SweepSpec& spec) {
  return static_cast<std::uint64_t>(spec.scenarios.size()) *
         static_cast<std::uint64_t>(grid_size(spec)) * static_cast<std::uint64_t>(spec.seeds) *
         static_cast<std::uint64_t>(spec.controllers.size());
}

Calibration calibrate(const SweepSpec& spec, const SweepOrigin& origin, long total, int samples,
                      double startup) {
  Calibration c;
  c.startup = startup;
  ScratchDir scratch;
  const auto run_shard = [&](const std::string& name, Shard shard) {
    const std::string d = (fs::path(scratch.path()) / name).string();
    claim_directory(d, origin);
    SweepRunOptions ro;
    ro.output_dir = d;
    ro.jobs = 1;
    ro.shard = shard;
    const double t0 = process_cpu_seconds();
    const SweepOutcome out = run_sweep(spec, ro);
    const double cpu = process_cpu_seconds() - t0;
    if (out.interrupted) check_interrupt("calibrating the plan");
    return std::make_pair(cpu, out.total);
  };
  const long period = static_cast<long>(spec.seeds) * static_cast<long>(spec.controllers.size());
  const auto stride_for = [&](long per_shard) {
    long m = std::max<long>(1, total / std::max<long>(1, per_shard));
    while (m < total && std::gcd(m, period) != 1) ++m;
    return m;
  };
  const double t_start = process_cpu_seconds();
  // A shard with no run: what every task pays besides its runs (kMaxRuns + 1 still fits).
  c.empty_shard = run_shard("empty", {static_cast<int>(total), static_cast<int>(total + 1)}).first;
  const auto record = [&](double cpu, long n) {
    if (n <= 0) return;
    c.per_run.push_back(std::max(0.0, cpu - c.empty_shard) / static_cast<double>(n));
    c.runs.push_back(n);
  };
  // A first shard gives the cost of a run. Each shard also pays the listing and resume scan of
  // the whole sweep (empty_shard), so the first is grown until its runs cost several times
  // that; the other five are then sized so that their runs cost at least five times the scan
  // and all six about 3 s of CPU (short runs: more of them), within about a minute.
  const int shards = static_cast<int>(std::min<long>(6, total));
  long first_size = std::max<long>(1, samples / shards);
  double c0 = 0.0;
  for (int attempt = 0;; ++attempt) {
    const long m0 = stride_for(first_size);
    const auto [cpu0, n0] = run_shard(std::string("first").append(std::to_string(attempt)),
                                      {static_cast<int>(m0 / 2), static_cast<int>(m0)});
    const double runs_cpu = cpu0 - c.empty_shard;
    const bool enough = runs_cpu > 4.0 * c.empty_shard || n0 >= total / shards ||
                        process_cpu_seconds() - t_start > 20.0;
    if (enough && n0 > 0) {
      record(cpu0, n0);
      c0 = c.per_run.front();
      c.first_dir = std::string("first").append(std::to_string(attempt));
      break;
    }
    first_size = std::min<long>(total, 4 * std::max<long>(first_size, n0));
  }
  long per_shard = first_size;
  if (c0 > 0.0) {
    per_shard = std::max(per_shard, static_cast<long>(3.0 / (shards * c0)));
    per_shard = std::max(per_shard, static_cast<long>(5.0 * c.empty_shard / c0));
    per_shard = std::min(per_shard, std::max<long>(1, static_cast<long>(10.0 / c0)));
  }
  per_shard = std::min(per_shard, std::max<long>(1, total / shards));
  const long m = stride_for(per_shard);
  c.stride = m;
  // Each shard in a directory of its own: a shard's resume scan then finds no other's records.
  for (int j = 1; j < shards && j < m; ++j) {
    const long k = static_cast<long>((j + 0.5) * static_cast<double>(m) / shards);
    const auto [cpu, n] = run_shard(std::string("s").append(std::to_string(j)),
                                    {static_cast<int>(k), static_cast<int>(m)});
    record(cpu, n);
    if (j >= 2 && process_cpu_seconds() - t_start > 60.0) break;
  }
  // The merge: reading every record of the sweep and writing the summaries. Measured on the
  // sample shards' directories (the cost per record found) and on as many record-free ones
  // (what a merge pays whatever it finds), extrapolated to every run of the sweep.
  std::vector<std::string> sample_dirs, empty_dirs;
  sample_dirs.push_back((fs::path(scratch.path()) / c.first_dir).string());
  for (size_t j = 1; j < c.runs.size(); ++j)
    sample_dirs.push_back(
        (fs::path(scratch.path()) / std::string("s").append(std::to_string(j))).string());
  empty_dirs.assign(sample_dirs.size(), (fs::path(scratch.path()) / "empty").string());
  const std::string summaries = (fs::path(scratch.path()) / "empty").string();
  const auto merge_cpu = [&](const std::vector<std::string>& dirs) {
    const double t0 = process_cpu_seconds();
    const auto records = read_run_records(dirs, spec);
    write_summaries(summaries, spec, records);
    return std::make_pair(process_cpu_seconds() - t0, static_cast<double>(records.size()));
  };
  const double merge_fixed = merge_cpu(empty_dirs).first;
  const auto [merge_some, found] = merge_cpu(sample_dirs);
  const double per_record = found > 0 ? std::max(0.0, merge_some - merge_fixed) / found : 0.0;
  const double fixed_one = merge_fixed / static_cast<double>(empty_dirs.size());
  c.merge = c.startup + fixed_one + per_record * static_cast<double>(total);
  c.seconds = process_cpu_seconds() - t_start;
  const auto& v = c.per_run;
  const double k = static_cast<double>(v.size());
  // Each shard is a sample of the whole sweep, so the shards differ by chance and by what else
  // ran on the machine meanwhile (CPU time grows when other processes share the caches): the
  // median of the shards' costs per run resists a burst of load; the spread is reported.
  std::vector<double> sorted = v;
  std::sort(sorted.begin(), sorted.end());
  const size_t mid = sorted.size() / 2;
  c.mean = sorted.size() % 2 ? sorted[mid] : 0.5 * (sorted[mid - 1] + sorted[mid]);
  if (v.size() > 1) {
    const double plain = std::accumulate(v.begin(), v.end(), 0.0) / k;
    double ss = 0.0;
    for (const double x : v) ss += (x - plain) * (x - plain);
    c.sd = std::sqrt(ss / (k - 1.0));
  }
  c.lo = *std::min_element(v.begin(), v.end());
  c.hi = *std::max_element(v.begin(), v.end());
  return c;
}

}  // namespace dobibs
