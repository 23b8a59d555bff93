// The calibration of `dobibs-sim sweep --plan`: a few real sample shards of the sweep, run as
// the array tasks run them, timed in CPU (user + system), and a merge of what they wrote.
// Private to the CLI (sweep_slurm.cpp sizes the tasks from it).
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "dobibs/io/sweep.hpp"
#include "sweep_dir.hpp"

namespace dobibs {

/// CPU time of this process so far (every thread, user + system) [s].
double process_cpu_seconds();

/// What the sample shards cost, and what a task and the merge pay besides the runs.
struct Calibration {
  std::vector<double> per_run;  ///< CPU per run of each sample shard [s]
  std::vector<long> runs;       ///< runs in each sample shard
  long stride = 1;              ///< the sample shards are k of `stride`
  double startup = 0.0;         ///< CPU of a task before its shard starts [s]
  double empty_shard = 0.0;     ///< CPU of a shard with no run (listing, resume scan) [s]
  double merge = 0.0;           ///< CPU of merging the whole sweep, extrapolated [s]
  double seconds = 0.0;         ///< CPU the calibration took [s]
  std::string first_dir;        ///< the scratch directory of the first sample shard
  double mean = 0.0;            ///< the median of per_run [s]
  double sd = NAN, lo = 0.0, hi = 0.0;
};

/// The number of runs: scenarios x grid points x seeds x controllers.
std::uint64_t count_runs(const SweepSpec& spec);

/// Sample shards of the sweep: shards k of a stride M through the canonical order (M coprime to
/// seeds x controllers, so each shard meets every controller and many seeds), run as the array
/// tasks run them (run_sweep) on one thread: a task's threads have cores of their own, where
/// the CPU per run does not depend on their number (on a login node shared with other users,
/// more threads would measure the contention). At least `samples` runs and about 3 s of CPU in
/// six shards, where the sweep has them; at most about a minute. Then a merge of what they
/// wrote, extrapolated to the whole sweep.
Calibration calibrate(const SweepSpec& spec, const SweepOrigin& origin, long total, int samples,
                      double startup);

}  // namespace dobibs
