// `dobibs-sim merge`: the shards of one sweep into one set of summaries.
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
#include "dobibs/io/sweep.hpp"
#include "sweep_dir.hpp"

namespace dobibs {

namespace fs = std::filesystem;

namespace {

/// Report shard completeness against the expected runs. Returns the number of missing runs.
long report_missing(const SweepSpec& spec, const std::map<long, RunRecord>& runs,
                    const std::vector<std::string>& dirs) {
  const auto all = expand(spec);
  // Which sharding was used: the largest N of the status files' "K-of-N.status" names, else 1.
  int n_shards = 0;
  for (const auto& d : dirs) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(fs::path(d) / "shards", ec)) {
      const std::string name = e.path().filename().string();
      const auto of = name.find("-of-"), dot = name.rfind(".status");
      if (of == std::string::npos || dot == std::string::npos || dot < of + 4) continue;
      // The one integer parser (a name that is not K-of-N.status is not a status file).
      if (const auto n = parse_decimal_uint64(name.substr(of + 4, dot - of - 4), 1u << 30))
        n_shards = std::max(n_shards, static_cast<int>(*n));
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
    std::fprintf(stderr,
                 "merge: shard %d of %d is incomplete: %ld of its runs are missing "
                 "(resubmit it: --shard %d/%d, or sbatch --array=%d)\n",
                 k, n_shards, m, k, n_shards, k);
  return missing;
}

/// merge -o: a new path, an empty directory, or a directory of the same sweep; every summary
/// file it would write must be writable (checked before reading any record).
void check_merge_output(const std::string& out, const SweepOrigin& origin) {
  std::error_code ec;
  const auto st = fs::symlink_status(out, ec);
  if (fs::exists(st)) {
    if (!fs::is_directory(st))
      throw ConfigError("merge -o " + out +
                        ": not a directory (a new path, an empty directory "
                        "or a directory of the same sweep)");
    const auto other = read_origin(out);
    if (other && (other->file != origin.file || other->overrides != origin.overrides))
      throw ConfigError("merge -o " + out + ": belongs to another sweep (" + other->file + ")");
    if (!other && !fs::is_empty(out, ec))
      throw ConfigError("merge -o " + out +
                        ": not empty and not a sweep output directory "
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
  if (!origin)
    throw ConfigError(o.dirs.front() + ": not a sweep output directory (no sweep.origin)");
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
  // Records that are all rejected (made with another configuration, damaged) are no summary:
  // writing one would replace good summaries with empty ones.
  if (runs.empty() && !rejected.empty())
    throw ConfigError("merge: none of the " + std::to_string(rejected.size()) +
                      " records found is valid for this sweep (first: " + rejected.front().problem +
                      "); the summaries in " + out + " are left unchanged");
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
  std::fprintf(stderr, "merge: %zu runs found, %ld missing, %ld failed\n", runs.size(), missing,
               failed);
  return missing > 0 ? 3 : 0;
}

}  // namespace dobibs
