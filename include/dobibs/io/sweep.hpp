// Sweeps: the cartesian product controllers x scenarios x grid points x seeds, each point a
// fully resolved run. A run's seed derives from (base seed, seed index) only, so every
// controller, every grid point and every scenario meets the same random streams for a given
// seed index (a scenario can opt out with a seed salt, see SweepScenario).
// Each finished run is one small file written atomically (runs/<id>.run); the summaries are
// rebuilt from those files, so a resumed, sharded or merged sweep gives the same bytes.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "dobibs/core/scenario.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/sim/simulator.hpp"

namespace dobibs {

struct SweepScenario {
  std::string name;
  ConfigNode tree;  ///< the resolved YAML tree (base file + its overrides)
  /// Empty: seeds paired with every other scenario (derived from base seed and seed index).
  /// Otherwise mixed into the base seed, so this scenario meets its own realisations
  /// (`seed_salt: <text>`, or `pair_seeds: false`, which salts with the scenario's name).
  std::string seed_salt;
};

struct GridAxis {
  std::string key;                 ///< dotted config key, e.g. wind.sigma
  std::vector<ConfigNode> values;  ///< YAML values
};

struct SweepSpec {
  std::string name = "sweep";
  std::string file;  ///< where the spec came from
  std::vector<ControllerParams::Type> controllers;
  std::vector<SweepScenario> scenarios;
  std::vector<GridAxis> grid;
  /// `per_controller: {se3: {actuator.allocation: thrust_priority}}`: keys set for one listed
  /// controller's runs only, after its controller.type and before the grid (its law's own keys,
  /// or a plant option a baseline's row uses).
  struct ControllerSet {
    ControllerParams::Type controller;
    std::vector<std::pair<std::string, ConfigNode>> set;
  };
  std::vector<ControllerSet> per_controller;
  int seeds = 1;
  std::uint64_t base_seed = 1;
  enum class Traces { kNone, kAll, kFirst } traces = Traces::kNone;
  int trace_seeds = 0;  ///< with kFirst: seeds 0..trace_seeds-1 keep traces
  std::string output = "results/sweep";
  std::map<std::string, double> paper_rmse;  ///< controller display name -> Table 1 value [m]
  /// Paired differences in the summary (`paired:`): against controller `reference` (index into
  /// controllers) and against grid point `grid_reference`.
  int paired_reference = -1;  ///< -1: the last listed controller
  int grid_reference = 0;
  /// `slurm:` defaults for --plan (flags override them); empty: not written.
  struct Slurm {
    std::string partition, account, mem, time;  ///< time: SLURM syntax, e.g. 02:00:00
    std::vector<std::string> sbatch;            ///< extra "#SBATCH" option lines, e.g. --qos=short
    std::string preamble;                       ///< shell lines before the run (module load ...)
  } slurm;
  std::vector<std::string> overrides;  ///< applied to every run (--set)
  std::string text;                    ///< the spec as loaded (for the output dir)
};

/// One point of the sweep.
struct RunSpec {
  long index = 0;  ///< position in the canonical order
  std::string id;  ///< e.g. "paper/g000/dob_ibs/s007"
  int scenario = 0, grid = 0, seed_index = 0;
  ControllerParams::Type controller{};
  std::uint64_t seed = 0;
  bool trace = false;
};

/// What a finished run leaves behind (all fields deterministic: no wall time here).
struct RunRecord {
  RunSpec spec;
  std::string status, reason;
  double t_end = 0.0;
  RunMetrics metrics;
  SolverStats stats;
  long ticks = 0;
};

SweepSpec load_sweep(const std::string& path, const std::vector<std::string>& overrides = {});
/// Top-level keys only a sweep file has (a file with one of them is a sweep, not a scenario).
const std::vector<std::string>& sweep_only_keys();
/// The seed of seed index k of scenario sc: derive(base seed, k), or with the scenario's salt
/// derive(derive(base seed, salt), k). Never the controller or the grid point.
std::uint64_t run_seed(const SweepSpec& spec, int scenario, int seed_index);
/// All runs in canonical order: scenario, grid point, seed, controller.
std::vector<RunSpec> expand(const SweepSpec& spec);
/// The resolved scenario of one run (throws ConfigError for a bad grid value).
Scenario resolve_run(const SweepSpec& spec, const RunSpec& run);
/// "scenario=paper wind.sigma=[3, 4, 0]"-style label of a grid point.
std::string grid_label(const SweepSpec& spec, int grid_index);
/// Limits on a sweep's size (docs/configuration.md): grid points, and runs in all.
inline constexpr std::uint64_t kMaxGridPoints = 1000000;
inline constexpr std::uint64_t kMaxRuns = 10000000;
int grid_size(const SweepSpec& spec);
/// A count from the command line or the environment: decimal digits only (no sign, space or
/// base prefix), in [lo, hi]; ConfigError naming `what` otherwise.
std::uint64_t parse_count(const std::string& text, const std::string& what, std::uint64_t lo,
                          std::uint64_t hi);

/// Shard K of N (0-based K): runs whose index is K mod N.
struct Shard {
  int k = 0, n = 1;
};
std::optional<Shard> parse_shard(const std::string& text);  ///< "K/N"
/// From SLURM_ARRAY_TASK_ID / _COUNT / _MIN (task ids need not start at 0).
std::optional<Shard> shard_from_slurm_env();

struct SweepProgress {
  long done = 0, total = 0, failed = 0, skipped = 0;
};

struct SweepRunOptions {
  std::string output_dir;
  int jobs = 1;
  Shard shard;
  const std::atomic<bool>* cancel = nullptr;
  std::function<void(const SweepProgress&)>
      on_progress;  ///< called from worker threads, serialised
};

struct SweepOutcome {
  long total = 0, ran = 0, skipped = 0, failed = 0;
  long rerun = 0;        ///< runs whose record (or trace) was present but invalid: run again
  long stale_temps = 0;  ///< leftover temporary files of this shard's runs, removed
  bool interrupted = false;
};

/// Run (or resume) the runs of one shard into output_dir; completed runs are skipped.
SweepOutcome run_sweep(const SweepSpec& spec, const SweepRunOptions& opts);

/// A record file that exists but is not a valid record of its run (or whose trace is not).
struct RejectedRun {
  long index = 0;
  std::string id;
  std::string problem;  ///< "<record path>: <why>"
};

/// Read the valid run records found in the directories (the first valid one of each run): the
/// checksum, the run's identity, configuration hash and code version, and, for a run with a
/// trace, the trace itself (trace_mismatch). Missing and invalid ones are absent from the map;
/// the invalid ones (file present) are appended to `rejected` when given.
std::map<long, RunRecord> read_run_records(const std::vector<std::string>& dirs,
                                           const SweepSpec& spec,
                                           std::vector<RejectedRun>* rejected = nullptr);
/// Where a run's trace lives inside an output directory.
std::string trace_path(const std::string& dir, const RunSpec& r);

struct Aggregate {
  std::string scenario, grid, controller;
  int grid_index = 0;
  long n = 0, failed = 0;
  double mean = NAN, stddev = NAN, ci95 = NAN;  ///< RMSE over the successful seeds [m]
  double max_error_mean = NAN, saturation_mean = NAN, thrust_rms_mean = NAN, torque_rms_mean = NAN;
  /// Paired RMSE differences (this group minus a reference group, seed index by seed index,
  /// over the seeds where both runs succeeded): against the reference controller at the same
  /// grid point, and against the reference grid point for the same controller. The reference
  /// itself has 0 pairs and NaN statistics.
  long ref_pairs = 0, grid_pairs = 0;
  double ref_diff_mean = NAN, ref_diff_ci95 = NAN, ref_diff_p = NAN;
  double grid_diff_mean = NAN, grid_diff_ci95 = NAN, grid_diff_p = NAN;
};
std::vector<Aggregate> aggregate(const SweepSpec& spec, const std::map<long, RunRecord>& runs);

/// Write runs.csv, summary.csv, summary.md and summary.h5 into dir (atomically, each file).
/// Returns the Markdown table (with the paper's Table 1 when the spec has it).
std::string write_summaries(const std::string& dir, const SweepSpec& spec,
                            const std::map<long, RunRecord>& runs);

/// Two-sided 95% Student t quantile for `dof` degrees of freedom (the 0.975 quantile, exact to
/// ~1e-13: the root of student_t_two_sided_p(t, dof) = 0.05).
double t_quantile_975(long dof);
/// P(|T| >= |t|) for Student's t with `dof` degrees of freedom: I_{dof/(dof+t^2)}(dof/2, 1/2).
double student_t_two_sided_p(double t, double dof);

/// Mean, sample standard deviation, 95% CI half-width (Student t) and paired t-test p-value
/// (two-sided, H0: mean difference 0) of a sample of differences. n < 2: NaN spread; sd = 0:
/// p = NaN unless the mean is also 0 (p = 1).
struct PairedStatistics {
  long n = 0;
  double mean = NAN, stddev = NAN, ci95 = NAN, p = NAN;
};
PairedStatistics paired_statistics(const std::vector<double>& differences);

}  // namespace dobibs
