// dobibs-sim: a thin table of subcommands; each is a function in src/cli/ (usage: README.md).
// Exit codes: 0 success, 2 bad input (config, arguments, unwritable output path), 3 the
// simulation ended with a failure status (recorded in the output), 4 an output could not be
// written mid-run, 130 interrupted, 1 internal error.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "dobibs/cli/commands.hpp"
#include "dobibs/core/controller_registry.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/core/version.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/input_file.hpp"

namespace {

// An output option given as "" is bad input, not "option not given".
const CLI::Validator kNonEmptyPath(
    [](std::string& v) {
      return v.empty() ? std::string("expected a path, got an empty string \"\"") : std::string();
    },
    "PATH");

/// A command's exit code, unless what it printed to stdout did not all get there (a full disk,
/// `> /dev/full`, a closed descriptor): then exit 4 (an output could not be written), since the
/// output of validate, dump-config, eval-controller and the tables is the result.
int finish_stdout(int rc) {
  errno = 0;
  const bool flush_failed = std::fflush(stdout) != 0;
  const int err = errno;
  if (!flush_failed && !std::ferror(stdout)) return rc;
  std::fprintf(stderr, "error: cannot write the output to stdout%s%s%s\n", err ? " (" : "",
               err ? std::strerror(err) : "", err ? ")" : "");
  return rc == 130 ? rc : 4;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace dobibs;
  dobibs::install_interrupt_handlers();  // first: a signal during start-up is an interrupt too
  CLI::App app{
      "dobibs-sim: batch simulator for disturbance observer-based integral backstepping "
      "control of multirotor UAVs (Moeini et al.)"};
  app.set_version_flag("--version", std::string("dobibs-sim ") + version_string());
  app.require_subcommand(1);
  // The controllers come from the registry, as a table aligned on the longest name. They are
  // listed where a controller is chosen: the overview, run, sweep and eval-controller; verify
  // names the laws it checks.
  const std::string exit_codes =
      "Exit codes: 0 ok, 1 internal error, 2 bad input, 3 simulation failed (recorded), "
      "4 output write failed, 130 interrupted.";
  std::size_t name_width = 0;
  for (const auto& e : dobibs::controller_registry())
    name_width = std::max(name_width, std::string(e.name).size());
  const auto controller_table = [&](const std::string& heading) {
    std::string out = "\n" + heading;
    for (const auto& e : dobibs::controller_registry()) {
      const std::string name = e.name;
      out += "\n  " + name + std::string(name_width - name.size() + 2, ' ') + e.description;
    }
    return out;
  };
  std::string verified;
  for (const auto& e : dobibs::controller_registry())
    if (e.error_system) verified += (verified.empty() ? "" : ", ") + std::string(e.name);
  app.footer(exit_codes);  // copied into each subcommand as it is added

  // run
  RunOptions run;
  auto* run_cmd = app.add_subcommand("run", "Simulate one scenario and write its HDF5 trace");
  run_cmd->add_option("config", run.config, "Scenario YAML (default: the bundled paper scenario)");
  run_cmd->add_option("-o,--output", run.output, "Output HDF5 path (overrides output.path)")
      ->check(kNonEmptyPath);
  // The config's `seed:` parser (parse_decimal_uint64), not CLI11's own: CLI11 takes '0x1',
  // '+1' and '010' (octal) as numbers; the canonical digits are what CLI11 then converts.
  run_cmd->add_option("--seed", run.seed, "Seed (overrides the scenario's seed; decimal digits)")
      ->transform(CLI::Validator(
          [](std::string& v) {
            const auto s = dobibs::parse_decimal_uint64(v);
            if (!s)
              return "expected " + dobibs::decimal_expectation(0, UINT64_MAX) +
                     " (decimal digits only), got '" + dobibs::escaped_text(v) + "'";
            v = std::to_string(*s);
            return std::string();
          },
          "SEED"));
  run_cmd->add_option("--set", run.overrides, "Override a config key: key.path=value (repeatable)");
  run_cmd->add_flag("--no-trace", run.no_trace, "Do not write the HDF5 trace");
  run_cmd->add_flag("-q,--quiet", run.quiet, "Print nothing but errors");
  run_cmd->footer(exit_codes + controller_table("Controllers (the scenario's controller.type):"));

  // validate
  ConfigOptions validate;
  auto* validate_cmd = app.add_subcommand("validate", "Check a scenario file and exit");
  validate_cmd->add_option("config", validate.config, "Scenario YAML")->required();
  validate_cmd->add_option("--set", validate.overrides, "Override a config key: key.path=value");

  // dump-config
  ConfigOptions dump;
  auto* dump_cmd = app.add_subcommand("dump-config", "Print the fully resolved scenario");
  dump_cmd->add_option("config", dump.config, "Scenario YAML (default: the bundled scenario)");
  dump_cmd->add_option("--set", dump.overrides, "Override a config key: key.path=value");

  // verify
  VerifyOptions verify;
  auto* verify_cmd = app.add_subcommand(
      "verify", "Check the closed-loop error system of Theorem 1 numerically for each variant");
  verify_cmd->add_option("config", verify.config,
                         "Scenario YAML (default: configs/verify/verify.yaml settings built in)");
  verify_cmd->add_option("--set", verify.overrides, "Override a config key: key.path=value");
  verify_cmd->add_option("--duration", verify.duration, "Simulated seconds per variant");
  verify_cmd->add_option("--json", verify.json, "Also write the report as JSON to this file")
      ->check(kNonEmptyPath);
  verify_cmd->footer(exit_codes +
                     "\nChecks the laws that obey the paper's error system: " + verified + ".");

  // eval-controller
  EvalOptions eval;
  auto* eval_cmd = app.add_subcommand(
      "eval-controller",
      "Evaluate a controller at states read from a CSV file, or from a trace at given times; "
      "write every intermediate");
  eval_cmd->add_option("input", eval.input,
                       "CSV of states: t, p_x..p_z, v_x..v_z, q_w..q_z, omega_x..omega_z, the "
                       "law's state, optionally pd{0..4}_{x,y,z} (--columns lists them)");
  eval_cmd->add_option("--trace", eval.trace,
                       "Take the states from this HDF5 trace (the last sample at or before each "
                       "time); the law's parameters are the trace's unless -c is given");
  eval_cmd->add_option("--times", eval.times,
                       "With --trace: comma-separated times [s], e.g. 20,30.5");
  eval_cmd->add_flag(
      "--columns", eval.columns,
      "List the input and output columns (units, meaning) for the configured law and exit");
  eval_cmd->add_option("-c,--config", eval.config, "Scenario YAML for the controller parameters");
  eval_cmd->add_option("--set", eval.overrides, "Override a config key: key.path=value");
  eval_cmd
      ->add_option("-o,--output", eval.output, "Output file (.csv or .json; default: stdout CSV)")
      ->check(kNonEmptyPath);
  eval_cmd->add_option("--format", eval.format, "csv or json (default: from the output name)");
  eval_cmd->footer(
      "Output columns, in order: t, status (ok, non-finite controller input, controller guard "
      "violated), thrust [N], "
      "torque_x..z [N m], xdot_<state> (x' of each state component, or its next value for a "
      "sampled-only law), the law's declared log channels (e.g. DOB-IBS: d_hat, z, delta1..5, "
      "alpha1..4, beta, omega_dot, u, u_dot, ...) and its constants (DOB-IBS: c4, c_beta, k of "
      "the closed-loop error system). `eval-controller --columns [-c FILE]` lists every column "
      "of the configured law with its unit and meaning.\n" +
      exit_codes + controller_table("Controllers (the scenario's controller.type):"));

  // sweep
  SweepOptions sweep;
  auto* sweep_cmd = app.add_subcommand(
      "sweep", "Run controllers x scenarios x grid x seeds in parallel (resumable, shardable)");
  sweep_cmd->add_option("sweep", sweep.config, "Sweep YAML (e.g. configs/paper/table1.yaml)")
      ->required();
  sweep_cmd
      ->add_option("-o,--output", sweep.output, "Output directory (default: the sweep's `output`)")
      ->check(kNonEmptyPath);
  sweep_cmd
      ->add_option("-j,--jobs", sweep.jobs,
                   "Worker threads (default: SLURM_CPUS_PER_TASK, else all cores)")
      ->check(CLI::Range(1, 4096));
  sweep_cmd->add_option("--shard", sweep.shard,
                        "Run only shard K/N (0 <= K < N); default inside a SLURM array task: "
                        "SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN / SLURM_ARRAY_TASK_COUNT");
  sweep_cmd->add_flag("--plan", sweep.plan,
                      "Print the run count and a core-hour estimate, write DIR/sweep.sbatch");
  sweep_cmd
      ->add_option("--tasks", sweep.plan_tasks,
                   "Array tasks for --plan (default: sized by --task-time)")
      ->check(CLI::Range(1, 1000000));
  sweep_cmd->add_option("--task-time", sweep.task_time,
                        "--plan: target task length, SLURM syntax (default 30 minutes)");
  sweep_cmd
      ->add_option("--max-array", sweep.max_array,
                   "--plan: at most this many tasks per array job, below the cluster's "
                   "MaxArraySize (default 1000)")
      ->check(CLI::Range(1, 1000000));
  sweep_cmd
      ->add_option("--calibrate", sweep.calibration_runs,
                   "--plan: runs to calibrate the estimate on (default 24)")
      ->check(CLI::Range(1, 10000));
  sweep_cmd->add_option("--merge-time", sweep.merge_time,
                        "--plan: the merge job's time limit (default: the tasks', at least 1 h)");
  sweep_cmd->add_option("--container", sweep.container,
                        "--plan: run every task in this Apptainer image (dobibs.sif)");
  sweep_cmd->add_option("--bind", sweep.bind,
                        "--plan --container: another directory the tasks read (repeatable)");
  sweep_cmd->add_option("--partition", sweep.partition,
                        "--plan: #SBATCH --partition (default: slurm.partition)");
  sweep_cmd->add_option("--account", sweep.account,
                        "--plan: #SBATCH --account (default: slurm.account)");
  sweep_cmd->add_option("--mem", sweep.mem, "--plan: #SBATCH --mem, e.g. 2G (default: slurm.mem)");
  sweep_cmd->add_option(
      "--time", sweep.time,
      "--plan: #SBATCH --time, e.g. 02:00:00 (default: slurm.time, else 2x the estimate)");
  sweep_cmd->add_option(
      "--sbatch", sweep.sbatch,
      "--plan: an extra sbatch option, e.g. --qos=short (repeatable; after slurm.sbatch)");
  sweep_cmd->add_option("--preamble", sweep.preamble,
                        "--plan: a shell line run before the sweep, e.g. 'module load hdf5' "
                        "(repeatable; after slurm.preamble)");
  sweep_cmd->add_option("--preamble-file", sweep.preamble_file,
                        "--plan: a file of shell lines run before the sweep (module set-up; "
                        "repeatable; before --preamble)");
  sweep_cmd->add_flag("-q,--quiet", sweep.quiet, "No progress bar and no summary table");
  sweep_cmd->add_option("--set", sweep.overrides, "Override a key in every run: key.path=value");
  sweep_cmd->footer(exit_codes + controller_table("Controllers (the sweep's controllers: list):"));

  // check-controller
  CheckControllerOptions check;
  auto* check_cmd = app.add_subcommand(
      "check-controller",
      "Run the controller contract on a plug-in (docs/plugins.md): load, declaration, "
      "determinism, reset, reference, hover, sizes, non-finite inputs, threads, smoke flight");
  check_cmd->add_option("library", check.library, "The plug-in's shared library")->required();
  check_cmd->add_option("--params", check.params,
                        "controller.plugin.params as YAML, e.g. '{k_p: 5, k_d: 3}'");
  check_cmd->add_option("-c,--config", check.config,
                        "Scenario of the smoke flight (default: the bundled paper scenario)");
  check_cmd->add_option("--set", check.overrides, "Override a config key: key.path=value");
  check_cmd->add_option("--duration", check.duration, "Smoke flight duration [s]")
      ->check(CLI::PositiveNumber);

  // merge
  MergeOptions merge;
  auto* merge_cmd = app.add_subcommand("merge", "Combine shard outputs into the sweep's summary");
  merge_cmd->add_option("dirs", merge.dirs, "Shard output directories")->required();
  merge_cmd
      ->add_option("-o,--output", merge.output, "Where to write the summary (default: first DIR)")
      ->check(kNonEmptyPath);

  // The overview's own footer adds the controllers (validate, dump-config and merge keep only
  // the exit codes).
  app.footer(exit_codes + controller_table("Controllers (controller.type):"));

  // The first argument that is not an option names the subcommand: a misspelt one is named
  // (CLI11 would only say that a subcommand is required).
  if (argc > 1 && argv[1][0] != '-') {
    std::vector<std::string> names;
    for (const CLI::App* sub : app.get_subcommands({})) names.push_back(sub->get_name());
    if (std::find(names.begin(), names.end(), argv[1]) == names.end()) {
      const std::string near = closest_name(argv[1], names);
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      std::fprintf(stderr,
                   "error: unknown subcommand '%s'%s; expected one of: %s\nRun with --help for "
                   "more information.\n",
                   visible_text(argv[1]).c_str(),
                   near.empty() ? "" : (" (did you mean '" + near + "'?)").c_str(), list.c_str());
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return finish_stdout(app.exit(e));  // --help
    std::fprintf(stderr, "error: %s\nRun with --help for more information.\n", e.what());
    return 2;
  }

  std::atomic<bool>* const cancel = &interrupt_flag();
  try {
    if (*run_cmd) return finish_stdout(cmd_run(run, cancel));
    if (*validate_cmd) return finish_stdout(cmd_validate(validate));
    if (*dump_cmd) return finish_stdout(cmd_dump_config(dump));
    if (*verify_cmd) return finish_stdout(cmd_verify(verify));
    if (*eval_cmd) return finish_stdout(cmd_eval_controller(eval));
    if (*sweep_cmd) return finish_stdout(cmd_sweep(sweep, cancel));
    if (*merge_cmd) return finish_stdout(cmd_merge(merge));
    if (*check_cmd) return finish_stdout(cmd_check_controller(check));
  } catch (const Interrupted& e) {
    // SIGINT/SIGTERM: what was half-written is removed, earlier complete outputs are kept.
    std::fprintf(stderr, "%s; stopped (exit 130)\n", e.what());
    return 130;
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const OutputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 4;
  } catch (const std::bad_alloc&) {
    // A resource limit, not a bug: each worker thread holds one run (and its trace buffer).
    std::fprintf(stderr,
                 "error: out of memory (address space limit?); with sweep, fewer worker "
                 "threads (-j) need less\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "internal error: %s\n", e.what());
    return 1;
  }
  return 1;
}
