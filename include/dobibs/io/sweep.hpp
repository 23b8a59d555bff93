// Sweeps: the cartesian product controllers x scenarios x grid points x seeds, each point a
// fully resolved run. A run's seed derives from (base seed, seed index) only, so every
// controller, every grid point and every scenario meets the same random streams for a given
// seed index (a scenario can opt out with a seed salt, see SweepScenario).
// Each finished run is one checksummed line appended to its shard's journal
// (DIR/journal/<K>-of-<N>.journal, docs/sweep-directory.md); the summaries are rebuilt from the
// journals in run order, so a resumed, sharded or merged sweep gives the same bytes.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dobibs/core/channels.hpp"
#include "dobibs/core/controller.hpp"
#include "dobibs/core/scenario.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/sim/simulator.hpp"

namespace dobibs {

struct SweepScenario {
  std::string name;
  /// The scenario file's tree (base chains and section files resolved), shared by every
  /// scenario of the sweep that names the same file.
  std::shared_ptr<const ConfigNode> tree;
  /// `scenarios[].set`: applied to a copy of the tree, in order, before the sweep's --set.
  std::vector<std::pair<std::string, ConfigNode>> set;
  /// Empty: seeds paired with every other scenario (derived from base seed and seed index).
  /// Otherwise mixed into the base seed, so this scenario meets its own realisations
  /// (`seed_salt: <text>`, or `pair_seeds: false`, which salts with the scenario's name).
  std::string seed_salt;
};

struct GridAxis {
  std::string key;                 ///< dotted config key, e.g. wind.sigma
  std::vector<ConfigNode> values;  ///< YAML values
  std::vector<std::string> texts;  ///< each value as one-line (flow) YAML, e.g. "[3, 4, 0]"
};

/// One law of a sweep's `controllers:` list: a built-in law by its type name, or a law named in
/// the sweep's `laws:` section (a plug-in, a built-in law with its own keys, or a law of the
/// Python caller), docs/configuration.md "Named laws".
struct SweepController {
  std::string name;   ///< as listed: run ids, per_controller, paired.reference
  std::string label;  ///< the name in records, summaries and traces (display_name for a built-in)
  /// The controller.type its runs set. Not used by a Python law, whose runs keep the scenario's
  /// controller section (its type then only names the section; mode and rate apply).
  ControllerParams::Type type = ControllerParams::Type::kDobIBS;
  bool python = false;  ///< `type: python`: flown by the caller's law (SweepRunOptions::laws)
  bool named = false;   ///< defined in `laws:` (not a built-in law listed by its type name)
  /// `laws.NAME`'s other keys as controller.KEY, set after the type, before per_controller.
  std::vector<std::pair<std::string, ConfigNode>> set;
};

struct SweepSpec {
  std::string name = "sweep";
  std::string file;  ///< where the spec came from
  std::vector<SweepController> controllers;
  std::vector<SweepScenario> scenarios;
  std::vector<GridAxis> grid;
  /// `per_controller: {se3: {actuator.allocation: thrust_priority}}`: keys set for one listed
  /// controller's runs only, after its controller.type and before the grid (its law's own keys,
  /// or a plant option a baseline's row uses).
  struct ControllerSet {
    int controller = 0;  ///< index into controllers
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
  /// controllers) and against grid point `grid_reference`. load_sweep always sets
  /// paired_reference; -1 (a spec built in code) means the default, default_reference().
  int paired_reference = -1;
  int grid_reference = 0;
  /// `slurm:` defaults for --plan (flags override them); empty: not written.
  struct Slurm {
    std::string partition, account, mem, time;  ///< time: SLURM syntax, e.g. 02:00:00
    std::vector<std::string> sbatch;            ///< extra "#SBATCH" option lines, e.g. --qos=short
    std::string preamble;                       ///< shell lines before the run (module load ...)
  } slurm;
  std::vector<std::string> overrides;  ///< applied to every run (--set)
  std::string text;                    ///< the spec as loaded (for the output dir)
  /// scenario_digest() of each (scenario, grid point, controller) group's resolved scenario
  /// (seed 0), indexed by group_index(); filled by load_sweep, which resolves every group.
  std::vector<std::uint64_t> group_digests;
};

/// One point of the sweep.
struct RunSpec {
  long index = 0;  ///< position in the canonical order
  std::string id;  ///< e.g. "paper/g000/dob_ibs/s007"
  int scenario = 0, grid = 0, seed_index = 0;
  int controller_index = 0;  ///< position in SweepSpec::controllers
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
/// All runs in canonical order: scenario, grid point, seed, controller. (A vector of every run:
/// for small sweeps; the sweep itself walks the runs with run_at.)
std::vector<RunSpec> expand(const SweepSpec& spec);
/// The number of runs: scenarios x grid points x seeds x controllers.
long run_count(const SweepSpec& spec);
/// The run at position `index` of the canonical order (0 <= index < run_count).
RunSpec run_at(const SweepSpec& spec, long index);
/// The (scenario, grid point, controller) group of a run: (scenario x G + grid) x C + controller.
long group_index(const SweepSpec& spec, const RunSpec& run);
/// The resolved scenario of one run (throws ConfigError for a bad grid value).
Scenario resolve_run(const SweepSpec& spec, const RunSpec& run);
/// What a run's outputs depend on besides the code version: its group's digest (the resolved
/// scenario without the seed) mixed with the run's seed.
std::uint64_t run_config_hash(const SweepSpec& spec, const RunSpec& run);
/// "wind.sigma=[3, 4, 0] controller.rate=250"-style label of a grid point ("-" without a grid).
std::string grid_label(const SweepSpec& spec, int grid_index);
/// The value index on each grid axis of a grid point (last axis fastest).
std::vector<int> grid_indices(const SweepSpec& spec, int grid_index);
/// The controller every other one is compared with when the sweep names none: the paper's law
/// (DOB-IBS) when the sweep has it, else the first listed. Stable when controllers are added.
int default_reference(const SweepSpec& spec);
/// The reference controller's index (paired_reference, or the default).
int reference_controller(const SweepSpec& spec);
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

/// A law the caller provides for a sweep's `type: python` law: `make(scenario)` gives the factory
/// of one run's law (called once per run, from a worker thread); `log_channels` and
/// `state_names` are what its traces hold.
struct CallerLaw {
  std::function<ControllerFactory(const Scenario&)> make;
  std::vector<Channel> log_channels;
  std::vector<std::string> state_names;
};

struct SweepRunOptions {
  std::string output_dir;
  /// The caller's laws by name; every `type: python` law of the spec needs one.
  std::map<std::string, CallerLaw> laws;
  int jobs = 1;
  Shard shard;
  const std::atomic<bool>* cancel = nullptr;
  std::function<void(const SweepProgress&)>
      on_progress;  ///< called from worker threads, serialised
};

struct SweepOutcome {
  long total = 0, ran = 0, skipped = 0, failed = 0;
  long rerun = 0;        ///< runs whose record (or trace) was present but invalid: run again
  long stale_temps = 0;  ///< leftover temporary files of killed processes, removed
  long temps_kept = 0;   ///< temporary files left because another process may be writing them
  bool interrupted = false;
  std::vector<std::string> notes;  ///< warnings for stderr (e.g. locks unsupported)
};

/// ConfigError naming the law unless `laws` has a law for every `type: python` law of the spec
/// (the command line has none: such a sweep is flown from Python, and merged anywhere).
void check_caller_laws(const SweepSpec& spec, const std::map<std::string, CallerLaw>& laws);

/// Run (or resume) the runs of one shard into output_dir; completed runs are skipped. The
/// process appends to the shard's journal, which it holds locked (ConfigError when another
/// process runs the same shard); see docs/sweep-directory.md.
SweepOutcome run_sweep(const SweepSpec& spec, const SweepRunOptions& opts);

/// A record that exists but is not a valid record of its run (or whose trace is not).
struct RejectedRun {
  long index = -1;      ///< -1: the line names no run of this sweep
  std::string id;       ///< the run's id ("" when unknown)
  std::string problem;  ///< "<journal>:<line>: <why>"
};

/// The valid run records found in sweep directories' journals: at most one per run (the first
/// valid one in directory, file-name and line order). Only where each record is, is kept
/// (8 bytes per run of the sweep); records are read back on demand.
class RecordSet {
 public:
  /// Scan every journal of `dirs`: each entry's checksum, the run's identity (index, id, seed),
  /// configuration hash and code version, and, for a run with a trace, the trace itself
  /// (trace_mismatch). Invalid entries are passed to `rejected` when given (a torn last line of
  /// a journal, from a killed process, is not an error and is only counted). ConfigError for a
  /// directory in the old layout (check_layout).
  RecordSet(const std::vector<std::string>& dirs, const SweepSpec& spec,
            const std::function<void(const RejectedRun&)>& rejected = {});
  ~RecordSet();
  RecordSet(RecordSet&&) noexcept;
  RecordSet(const RecordSet&) = delete;
  RecordSet& operator=(const RecordSet&) = delete;
  long size() const { return count_; }
  /// Records whose status is not "ok".
  long failed() const { return failed_; }
  /// The longest status and reason of the records (bytes), for fixed-width tables.
  std::size_t status_width() const { return status_width_; }
  std::size_t reason_width() const { return reason_width_; }
  bool has(long index) const;
  /// The record of run `index`; false when there is none. Reads it from its journal (throws
  /// ConfigError if the file changed meanwhile).
  bool get(long index, RunRecord& out) const;
  /// Lines cut off at the end of a journal (a process killed while appending).
  long torn() const { return torn_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  long count_ = 0, torn_ = 0, failed_ = 0;
  std::size_t status_width_ = 0, reason_width_ = 0;
};

/// Refuse (ConfigError) a directory written by an older dobibs-sim, with one record file per
/// run under DIR/runs/: the message says why its records cannot be used and what to do.
void check_layout(const std::string& dir);

/// Another process's use of a sweep directory, as its locks tell (docs/sweep-directory.md,
/// "Locks").
struct DirectoryState {
  bool in_use = false;    ///< another sweep or merge process works in it now
  std::string lock_note;  ///< a warning when the file system does not support locks
  long stale_temps_removed = 0, temps_kept = 0;
};
/// For a command that does not run the sweep (merge): whether another process works in `dir`;
/// when none does and `remove_stale`, the temporary files of killed processes are removed.
DirectoryState tidy_directory(const std::string& dir, bool remove_stale);
/// Run `fn` holding the claim lock of DIR/sweep.lock (created if needed), so that two
/// processes deciding whether a directory is theirs (reading or creating sweep.origin) do it one
/// after the other. `note` receives a warning when the file system does not support locks.
void with_claim_lock(const std::string& dir, const std::function<void()>& fn, std::string* note);

/// Read the valid run records of the directories into a map (every record in memory: for
/// small sweeps and tests; RecordSet for large ones).
std::map<long, RunRecord> read_run_records(const std::vector<std::string>& dirs,
                                           const SweepSpec& spec,
                                           std::vector<RejectedRun>* rejected = nullptr);
/// Where a run's trace lives inside an output directory.
std::string trace_path(const std::string& dir, const RunSpec& r);

/// The numbers of one (scenario, grid point, controller) group's statistics.
struct AggregateStats {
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
  /// Holm-adjusted p-values: ref_diff_p within the family of every controller comparison of the
  /// summary, grid_diff_p within the family of every grid-point comparison (NaN where p is).
  double ref_diff_p_holm = NAN, grid_diff_p_holm = NAN;
};
/// A group's statistics with its labels.
struct Aggregate : AggregateStats {
  std::string scenario, grid, controller;
  int grid_index = 0;
};

/// A source of run records by index (a RecordSet, or a map in tests).
using RecordLookup = std::function<bool(long index, RunRecord& out)>;
RecordLookup lookup(const RecordSet& records);
RecordLookup lookup(const std::map<long, RunRecord>& records);

/// The per-(scenario, grid point, controller) statistics, in canonical order, in one pass over
/// the records in run order (memory: the aggregates and one grid point's RMSEs).
std::vector<Aggregate> aggregate(const SweepSpec& spec, const RecordLookup& records);
std::vector<Aggregate> aggregate(const SweepSpec& spec, const std::map<long, RunRecord>& runs);

/// Holm's step-down adjustment of p-values (NaN ones are not counted and stay NaN): with the m
/// finite p sorted ascending, p_(j) becomes min(1, max over i <= j of (m - i + 1) p_(i)).
std::vector<double> holm_adjust(const std::vector<double>& p);

/// Write runs.csv, summary.csv, summary.md and summary.h5 into dir as one set: every file is
/// complete in a temporary file before any is renamed into place, so a failed write (full disk)
/// leaves the previous set as it was (OutputError). Returns the Markdown summary (its first
/// 256 KiB for a large one).
std::string write_summaries(const std::string& dir, const SweepSpec& spec,
                            const RecordSet& records);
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
