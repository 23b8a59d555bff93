// `dobibs-sim merge`: the shards of one sweep into one set of summaries.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dobibs/cli/commands.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/sweep.hpp"
#include "sweep_dir.hpp"

namespace dobibs {

namespace fs = std::filesystem;

namespace {

/// The largest N of the shards that wrote into the directories: status files
/// (shards/K-of-N.status) and journals (journal/K-of-N.journal); 1 when there are none.
int shard_count(const std::vector<std::string>& dirs) {
  int n_shards = 1;
  for (const auto& d : dirs)
    for (const auto& [sub, ext] :
         {std::pair{"shards", ".status"}, std::pair{"journal", ".journal"}}) {
      std::error_code ec;
      for (const auto& e : fs::directory_iterator(fs::path(d) / sub, ec)) {
        const std::string name = e.path().filename().string();
        const auto of = name.find("-of-"), dot = name.rfind(ext);
        if (of == std::string::npos || dot == std::string::npos || dot < of + 4) continue;
        // The one integer parser (a name that is not K-of-N.<ext> is not a shard's file).
        if (const auto n = parse_decimal_uint64(name.substr(of + 4, dot - of - 4), 1u << 30))
          n_shards = std::max(n_shards, static_cast<int>(*n));
      }
    }
  return n_shards;
}

/// Report shard completeness against the expected runs. Returns the number of missing runs.
long report_missing(const SweepSpec& spec, const RecordSet& runs,
                    const std::vector<std::string>& dirs) {
  const int n_shards = shard_count(dirs);
  std::map<int, long> missing_by_shard;
  long missing = 0;
  const long n = run_count(spec);
  for (long i = 0; i < n; ++i)
    if (!runs.has(i)) {
      ++missing;
      ++missing_by_shard[static_cast<int>(i % n_shards)];
    }
  for (const auto& [k, m] : missing_by_shard)
    std::fprintf(stderr,
                 "merge: shard %d of %d is incomplete: %ld of its runs are missing "
                 "(resubmit it: --shard %d/%d, or sbatch --array=%d)\n",
                 k, n_shards, m, k, n_shards, k);
  return missing;
}

/// The data rows of an existing runs.csv (0 when there is none).
long existing_rows(const std::string& dir) {
  std::ifstream in(fs::path(dir) / "runs.csv", std::ios::binary);
  if (!in) return 0;
  long lines = 0;
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    lines += std::count(buf, buf + in.gcount(), '\n');
    if (!in) break;
  }
  return std::max<long>(lines - 1, 0);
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
  check_replaceable_output((fs::path(out) / "sweep.lock").string());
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
    check_layout(d);
  }
  const SweepSpec spec = load_sweep(origin->file, origin->overrides);
  const std::string out = o.output.empty() ? o.dirs.front() : o.output;
  check_merge_output(out, *origin);
  for (const auto& d : o.dirs) {
    // Temporary files of killed processes go when nobody works in the directory; a sweep still
    // running there is only noted (its runs in flight are not in this merge).
    const DirectoryState st = tidy_directory(d, true);
    if (!st.lock_note.empty()) std::fprintf(stderr, "merge: %s\n", st.lock_note.c_str());
    if (st.in_use)
      std::fprintf(stderr,
                   "merge: note: another process is still working in %s; its runs in flight "
                   "are not counted\n",
                   d.c_str());
  }
  // The first 20 invalid records are reported once it is known that some record is valid.
  long rejected = 0;
  std::string first_problem;
  std::vector<std::string> notes;
  const RecordSet runs = [&] {
    const ExitOnInterrupt scan("reading the shards' records");  // nothing written yet
    return RecordSet(o.dirs, spec, [&](const RejectedRun& x) {
      if (rejected == 0) first_problem = x.problem;
      if (rejected++ < 20)
        notes.push_back((x.id.empty() ? std::string("(unknown run)") : x.id) +
                        ": invalid record, counted as missing: " + x.problem);
    });
  }();
  // Records that are all rejected (made with another configuration, damaged) are no summary:
  // writing one would replace good summaries with empty ones.
  if (runs.size() == 0 && rejected > 0)
    throw ConfigError("merge: none of the " + std::to_string(rejected) +
                      " records found is valid for this sweep (first: " + first_problem +
                      "); the summaries in " + out + " are left unchanged");
  for (const auto& n : notes) std::fprintf(stderr, "merge: %s\n", n.c_str());
  if (rejected > 20)
    std::fprintf(stderr, "merge: ... and %ld more invalid records, counted as missing\n",
                 rejected - 20);
  const long missing = report_missing(spec, runs, o.dirs);
  // Never replace summaries of more runs with those of fewer: records that are no longer valid
  // (another code version, an edited input) must not silently empty good summaries.
  const long before = existing_rows(out);
  if (runs.size() < before) {
    std::fprintf(stderr,
                 "merge: found %ld valid records, fewer than the %ld runs in the existing %s; the "
                 "existing summaries are kept (run the missing runs with `dobibs-sim sweep`, then "
                 "merge again, or merge into a new directory with -o)\n",
                 runs.size(), before, (fs::path(out) / "runs.csv").c_str());
    return 3;
  }
  if (out != o.dirs.front()) {
    fs::create_directories(out);
    if (!read_origin(out)) write_origin(out, *origin);
  }
  const std::string md = write_summaries(out, spec, runs);
  std::fputs(md.c_str(), stdout);
  std::fprintf(stderr, "merge: %ld runs found, %ld missing, %ld failed\n", runs.size(), missing,
               runs.failed());
  return missing > 0 ? 3 : 0;
}

}  // namespace dobibs
