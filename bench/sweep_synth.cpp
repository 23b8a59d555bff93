// Synthesised sweep records for the summary and scan benchmarks (bench/sweep_scale.py): writes a
// sweep output directory whose journals hold valid records of every run of a sweep file (the
// configuration hashes and code version of this build), with made-up metrics, so that `merge`
// and a resume scan of 10^6 runs can be measured without flying them.
//
// Usage: dobibs_sweep_synth SWEEP.yaml DIR [--shards N] [--fail-every K] [--leave-out M]
//   --shards N      one journal per shard, runs K mod N in journal K (default 1)
//   --fail-every K  every K-th run (by index) is a failed run with NaN metrics (default 97)
//   --leave-out M   the last M runs get no record (default 0): a resume has M runs to do
//
// Usage: dobibs_sweep_synth --summarise SWEEP.yaml DIR
//   times the two halves of a merge of DIR on their own: the scan of the journals (RecordSet:
//   every record's checksum, identity and configuration hash checked) and write_summaries (the
//   four summary files rewritten in DIR). Prints one line: `scan_cpu S summary_cpu S
//   summary_wall S records N peak_rss_mb M` (CPU: user + system of this process [s]).
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "../src/io/sweep/journal.hpp"
#include "../src/io/sweep/records.hpp"
#include "dobibs/core/random.hpp"
#include "dobibs/core/version.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/sweep.hpp"

using namespace dobibs;
namespace fs = std::filesystem;

namespace {

double cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

int summarise(const std::string& sweep_yaml, const std::string& dir) {
  const SweepSpec spec = load_sweep(fs::absolute(sweep_yaml).lexically_normal().string());
  const double t0 = cpu_seconds();
  const RecordSet records({dir}, spec);
  const double t1 = cpu_seconds();
  const auto w0 = std::chrono::steady_clock::now();
  write_summaries(dir, spec, records);
  const double t2 = cpu_seconds();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  std::printf("scan_cpu %.3f summary_cpu %.3f summary_wall %.3f records %ld peak_rss_mb %.1f\n",
              t1 - t0, t2 - t1, wall, records.size(), static_cast<double>(ru.ru_maxrss) / 1024.0);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 4 && !std::strcmp(argv[1], "--summarise")) {
    try {
      return summarise(argv[2], argv[3]);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return 2;
    }
  }
  if (argc < 3) {
    std::fprintf(stderr,
                 "usage: %s SWEEP.yaml DIR [--shards N] [--fail-every K] [--leave-out M]\n"
                 "       %s --summarise SWEEP.yaml DIR\n",
                 argv[0], argv[0]);
    return 2;
  }
  int shards = 1;
  long fail_every = 97, leave_out = 0;
  for (int i = 3; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--shards")) shards = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--fail-every")) fail_every = std::atol(argv[i + 1]);
    if (!std::strcmp(argv[i], "--leave-out")) leave_out = std::atol(argv[i + 1]);
  }
  try {
    const std::string file = fs::absolute(argv[1]).lexically_normal().string();
    const SweepSpec spec = load_sweep(file);
    const std::string dir = argv[2];
    fs::create_directories(dir);
    write_file_atomic((fs::path(dir) / "sweep.origin").string(), "sweep_file " + file + "\n");
    journal::Session session;
    session.code_version = version_string();
    session.sweep = spec.name;
    session.pid = static_cast<long>(::getpid());
    session.host = "synthesised";
    session.started = "2000-01-01T00:00:00Z";
    session.fields = records::field_names();
    std::vector<std::unique_ptr<journal::Writer>> writers;
    for (int k = 0; k < shards; ++k) {
      session.shard = std::to_string(k) + "/" + std::to_string(shards);
      writers.push_back(std::make_unique<journal::Writer>(dir, Shard{k, shards}, session, nullptr));
    }
    const long n = run_count(spec);
    for (long i = 0; i < n - leave_out; ++i) {
      RunRecord r;
      r.spec = run_at(spec, i);
      // Metrics that depend on the run only (a pure function of the index, as a real run is of
      // its configuration and seed).
      std::uint64_t h = derive_seed(std::uint64_t{0x5eed}, static_cast<std::uint64_t>(i));
      auto u = [&h] { return static_cast<double>(splitmix64(h) >> 11) * 0x1.0p-53; };
      const bool fail = fail_every > 0 && i % fail_every == fail_every - 1;
      r.status = fail ? "diverged" : "ok";
      r.reason = fail ? "||p - p_d|| = 12.5 m" : "";
      r.t_end = fail ? 0.25 : 0.5;
      r.metrics.rmse = fail ? NAN : 0.05 + 0.1 * u();
      r.metrics.rmse_axis = Vec3(u(), u(), u()) * 0.05;
      r.metrics.max_error = 0.2 * u();
      r.metrics.thrust_rms = 15.0 + u();
      r.metrics.torque_rms = 0.05 * u();
      r.metrics.saturation_fraction = u() < 0.9 ? 0.0 : u();
      r.metrics.samples = 101;
      r.stats.steps = 500 + static_cast<long>(100 * u());
      r.stats.rhs_evals = 7 * r.stats.steps;
      r.ticks = 125;
      writers[static_cast<std::size_t>(i % shards)]->append(
          records::encode(r, run_config_hash(spec, r.spec)));
    }
    for (auto& w : writers) w->finish({"synthesised=1"});
    std::printf("%ld records of %ld runs in %d journal(s) under %s\n", n - leave_out, n, shards,
                dir.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
