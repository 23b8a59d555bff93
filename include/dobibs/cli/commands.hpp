// The subcommands of dobibs-sim as plain functions of plain option structs (no CLI11 here).
// Each returns the process exit code; bad input throws ConfigError (exit 2).
#pragma once

#include <atomic>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace dobibs {

struct CallerLaw;  // io/sweep.hpp

struct ConfigOptions {
  std::string config;                  ///< empty: the bundled scenario
  std::vector<std::string> overrides;  ///< "key.path=value"
};

struct RunOptions : ConfigOptions {
  std::string output;
  std::optional<unsigned long long> seed;
  bool no_trace = false;
  bool quiet = false;
};

struct VerifyOptions : ConfigOptions {
  std::optional<double> duration;
  std::string json;
};

struct EvalOptions : ConfigOptions {
  std::string input;  ///< CSV of states; or:
  std::string trace;  ///< a trace whose states at `times` are evaluated
  std::string times;  ///< "20,30.5" [s]
  std::string output;
  std::string format;
  bool columns = false;  ///< print the output columns and exit
};

/// check-controller: the controller contract run on a plug-in (its smoke flight flies the
/// scenario `config`, default the bundled paper scenario, with the plug-in as its law).
struct CheckControllerOptions : ConfigOptions {
  std::string library;             ///< the plug-in's shared library
  std::string params;              ///< controller.plugin.params as YAML, e.g. "{k_p: 5}"
  std::optional<double> duration;  ///< of the smoke flight [s]
};

struct SweepOptions {
  std::string config;
  std::string output;
  int jobs = 0;       ///< 0: SLURM_CPUS_PER_TASK or all cores
  std::string shard;  ///< "K/N"; empty: from SLURM_ARRAY_TASK_ID if set
  bool plan = false;
  int plan_tasks = 0;             ///< array tasks for --plan (0: sized by task_time)
  std::string task_time = "30";   ///< --plan: target task length, SLURM time syntax
  int max_array = 1000;           ///< --plan: at most this many tasks per array job
  int calibration_runs = 24;      ///< --plan: runs sampled to calibrate the estimate
  std::string merge_time;         ///< --plan: the merge job's time limit (empty: from the tasks')
  std::string container;          ///< --plan: run each task in this Apptainer image
  std::vector<std::string> bind;  ///< --plan --container: more directories to bind
  /// --plan's sbatch options; each overrides the sweep's `slurm:` key of the same name, and
  /// sbatch/preamble lines are appended to the sweep's.
  std::string partition, account, mem, time;
  std::vector<std::string> sbatch;         ///< extra sbatch options, e.g. --qos=short
  std::vector<std::string> preamble;       ///< shell lines run before dobibs-sim (module load ...)
  std::vector<std::string> preamble_file;  ///< files of such lines
  bool quiet = false;
  std::vector<std::string> overrides;
  /// The caller's laws for the sweep's `type: python` laws (dobibs.sweep); none on the CLI.
  const std::map<std::string, CallerLaw>* laws = nullptr;
};

struct MergeOptions {
  std::vector<std::string> dirs;
  std::string output;
};

int cmd_sweep(const SweepOptions& o, const std::atomic<bool>* cancel);
int cmd_merge(const MergeOptions& o);
int cmd_run(const RunOptions& o, const std::atomic<bool>* cancel);
int cmd_validate(const ConfigOptions& o);
int cmd_dump_config(const ConfigOptions& o);
int cmd_verify(const VerifyOptions& o);
int cmd_eval_controller(const EvalOptions& o);
/// Exit 0 when every check passes, 3 when one fails (the report says which and why).
int cmd_check_controller(const CheckControllerOptions& o);
/// The --columns listing of eval-controller for the configured law (also in its --help).
std::string eval_controller_columns(const EvalOptions& o);

struct Scenario;
struct VerifyReport;
/// The scenario `verify` checks: `loaded` (null: the verification scenario with `overrides`)
/// put in the theorem's setting (continuous control, ideal actuators, exact sensors, no wind, a
/// constant d_f), with `duration` [s] if set and the metrics window the whole run; checked. A
/// law without the paper's error system is a ConfigError, its message prefixed by `where`.
Scenario verify_setting(const Scenario* loaded, const std::vector<std::string>& overrides,
                        std::optional<double> duration, const std::string& where = "");
/// verify's verdict: every variant ran, obeys the corrected error system (relative residual
/// < 1e-6), V5 is non-increasing and d~ decays as predicted.
bool verify_passed(const std::vector<VerifyReport>& reports);

/// Load the scenario named by the options (or the bundled one) with its overrides.
Scenario load_from_options(const ConfigOptions& o);

}  // namespace dobibs
