// `dobibs-sim sweep --plan`: calibrate on CPU time (plan_calibration.hpp), size the tasks, write
// the SLURM scripts.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numeric>
#include <set>
#include <sstream>

#include "dobibs/cli/commands.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/sweep.hpp"
#include "plan_calibration.hpp"
#include "slurm_script.hpp"
#include "sweep_dir.hpp"

namespace dobibs {

namespace fs = std::filesystem;
using slurm::shell_quote;

namespace {

std::string find_template(const std::string& name) {
  std::vector<fs::path> candidates;
  if (const char* d = std::getenv("DOBIBS_TEMPLATE_DIR")) candidates.emplace_back(d);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    candidates.push_back(exe.parent_path() / ".." / "share" / "dobibs-sim" / "slurm");
    candidates.push_back(exe.parent_path() / ".." / "scripts" / "slurm");
  }
#ifdef DOBIBS_SOURCE_DIR
  candidates.push_back(fs::path(DOBIBS_SOURCE_DIR) / "scripts" / "slurm");
#endif
  for (const auto& c : candidates) {
    const fs::path f = c / name;
    if (fs::exists(f, ec)) return f.string();
  }
  throw ConfigError("cannot find scripts/slurm/" + name + " (set DOBIBS_TEMPLATE_DIR)");
}

/// A duration for the report: seconds, minutes or hours.
std::string span(double seconds) {
  char b[32];
  if (seconds < 120.0)
    std::snprintf(b, sizeof b, "%.1f s", seconds);
  else if (seconds < 7200.0)
    std::snprintf(b, sizeof b, "%.1f min", seconds / 60.0);
  else
    std::snprintf(b, sizeof b, "%.2f h", seconds / 3600.0);
  return b;
}

std::string ms(double seconds) {
  char b[32];
  std::snprintf(b, sizeof b, seconds < 1.0 ? "%.2f ms" : "%.3f s",
                seconds < 1.0 ? 1e3 * seconds : seconds);
  return b;
}

/// The directories a container must see besides the output directory: those of the sweep file
/// and of every file the sweep's scenarios were read from (bases, sections, wind CSV files).
std::vector<std::string> input_directories(const SweepSpec& spec) {
  std::set<std::string> dirs;
  const auto add_file = [&](const std::string& file, const std::string& relative_to) {
    if (file.empty()) return;
    fs::path p(file);
    if (p.is_relative()) p = fs::path(relative_to).parent_path() / p;
    dirs.insert(fs::absolute(p).lexically_normal().parent_path().string());
  };
  add_file(spec.file, "");
  const auto walk = [&](const ConfigNode& n, const std::string& key, auto&& self) -> void {
    add_file(n.file, "");
    if (n.kind == ConfigNode::Kind::kScalar && (key == "path" || key == "library"))
      add_file(n.scalar, n.file);
    for (const auto& [k, child] : n.map) self(child, k, self);
    for (const auto& child : n.seq) self(child, "", self);
  };
  // A scenario's tree is its file's; its `set:` entries (dotted keys) are applied on top.
  const auto walk_set = [&](const std::vector<std::pair<std::string, ConfigNode>>& set) {
    for (const auto& [key, value] : set) walk(value, key.substr(key.rfind('.') + 1), walk);
  };
  for (const auto& sc : spec.scenarios) {
    walk(*sc.tree, "", walk);
    walk_set(sc.set);
  }
  for (const auto& c : spec.controllers) walk_set(c.set);
  for (const auto& pc : spec.per_controller) walk_set(pc.set);
  // Keep only the outermost of nested directories.
  std::vector<std::string> out;
  for (const auto& d : dirs) {
    if (!out.empty()) {
      const std::string& last = out.back();
      if (d == last || (d.rfind(last, 0) == 0 && (last == "/" || d[last.size()] == '/'))) continue;
    }
    out.push_back(d);
  }
  return out;
}

}  // namespace

int plan_slurm(const SweepSpec& spec, const SweepOptions& o, const std::string& dir) {
  check_caller_laws(spec, {});  // the tasks run dobibs-sim
  // What every task pays before its first run: start-up and loading the sweep (done by now).
  const double startup = process_cpu_seconds();
  const std::string file_key = spec.file + ": slurm.";
  const auto pick = [&](const std::string& flag, const std::string& key, const char* name,
                        std::string& what) {
    what = flag.empty() ? file_key + name : std::string("--") + name;
    return flag.empty() ? key : flag;
  };

  // --- Every value that reaches a script: checked, before any work -------------------------
  std::string what;
  const std::string partition = pick(o.partition, spec.slurm.partition, "partition", what);
  if (!partition.empty()) slurm::check_partition(partition, what);
  const std::string account = pick(o.account, spec.slurm.account, "account", what);
  if (!account.empty()) slurm::check_account(account, what);
  const std::string mem = pick(o.mem, spec.slurm.mem, "mem", what);
  if (!mem.empty()) slurm::check_mem(mem, what);
  const std::string time_text = pick(o.time, spec.slurm.time, "time", what);
  const long time_limit = time_text.empty() ? 0 : slurm::parse_time(time_text, what);
  const long task_time = slurm::parse_time(o.task_time, "--task-time");
  if (task_time < 0)
    throw ConfigError("--task-time: expected a finite time such as 30 or 01:00:00, got '" +
                      o.task_time + "'");
  const long merge_time =
      o.merge_time.empty() ? 0 : slurm::parse_time(o.merge_time, "--merge-time");
  std::vector<std::string> options;
  if (!partition.empty()) options.push_back("--partition=" + slurm::sbatch_quote(partition));
  if (!account.empty()) options.push_back("--account=" + slurm::sbatch_quote(account));
  if (!mem.empty()) options.push_back("--mem=" + mem);
  bool mem_per = false;
  for (const auto& [list, key] : {std::pair{&spec.slurm.sbatch, file_key + "sbatch"},
                                  std::pair{&o.sbatch, std::string("--sbatch")}})
    for (const auto& x : *list) {
      options.push_back(slurm::check_sbatch_option(x, key));
      mem_per = mem_per || options.back().rfind("--mem-per-", 0) == 0;
    }
  if (mem_per && !mem.empty())
    throw ConfigError("--mem and --sbatch=--mem-per-...: sbatch takes one of them, not both");

  std::string preamble = spec.slurm.preamble;
  const auto append = [&](const std::string& text) {
    if (!preamble.empty() && preamble.back() != '\n') preamble += "\n";
    preamble += text;
  };
  if (!spec.slurm.preamble.empty())
    slurm::check_preamble(spec.slurm.preamble, file_key + "preamble");
  for (const auto& f : o.preamble_file) {
    const std::string text = read_text_file(f);
    slurm::check_preamble(text, "--preamble-file " + f);
    append(text);
  }
  for (const auto& x : o.preamble) {
    slurm::check_preamble(x, "--preamble");
    append(x);
  }
  if (!preamble.empty()) {
    if (preamble.back() != '\n') preamble += "\n";
    slurm::check_preamble(preamble, "the preamble (slurm.preamble, --preamble-file, --preamble)");
  }

  std::error_code ec;
  const std::string exe = fs::read_symlink("/proc/self/exe", ec).string();
  const std::string output_abs = fs::absolute(dir).lexically_normal().string();
  const std::string sweep_abs = fs::absolute(spec.file).lexically_normal().string();
  slurm::check_path(output_abs, "output directory", !o.container.empty());
  slurm::check_path(sweep_abs, "sweep file");
  slurm::check_path(exe, "the dobibs-sim executable");
  const std::string log_dir = slurm::pattern_path(output_abs + "/slurm", "output directory");
  std::string image, binds;
  std::vector<std::string> bind_dirs;
  if (!o.container.empty()) {
    image = o.container;
    slurm::check_path(image, "--container");
    if (image.find("://") == std::string::npos) {
      image = fs::absolute(image).lexically_normal().string();
      if (!fs::is_regular_file(image, ec) && !fs::is_directory(image, ec))
        throw ConfigError("--container: " + image +
                          ": no such image (expected a .sif file, a sandbox directory or a URI "
                          "such as docker://...)");
    } else if (image[0] == '-') {
      throw ConfigError("--container: expected an image path or URI, got '" + slurm::shown(image) +
                        "'");
    }
    // Read-only inputs first, the output directory last: a later bind is mounted over an
    // earlier one, so an output directory inside an input's directory stays writable.
    const auto inside = [](const std::string& d, const std::string& root) {
      return d == root || (d.rfind(root, 0) == 0 && (root == "/" || d[root.size()] == '/'));
    };
    for (const auto& d : input_directories(spec)) {
      slurm::check_path(d, "a sweep input's directory", true);
      if (!inside(d, output_abs)) bind_dirs.push_back(d + ":" + d + ":ro");
    }
    for (const auto& b : o.bind) {
      slurm::check_path(b, "--bind", true);
      bind_dirs.push_back(fs::absolute(b).lexically_normal().string());
    }
    bind_dirs.push_back(output_abs);
    for (const auto& b : bind_dirs) binds += (binds.empty() ? "" : ",") + b;
  }

  // --- Calibration ---------------------------------------------------------------------------
  const std::uint64_t total_u = count_runs(spec);
  const long total = static_cast<long>(total_u);
  const int cpus = o.jobs > 0 ? o.jobs : 2;
  const Calibration cal = calibrate(spec, sweep_origin(o), total, o.calibration_runs, startup);
  const double task_fixed = cal.startup + cal.empty_shard;
  const double c = cal.mean;
  const double c_hi = std::max(cal.hi, std::isfinite(cal.sd) ? c + 2.0 * cal.sd : cal.hi);

  // --- Tasks, arrays and time limits ---------------------------------------------------------
  // A task of n runs on `cpus` threads: its fixed cost, then its runs shared by the threads.
  const auto task_seconds = [&](long n, double per_run) {
    return task_fixed + std::max(static_cast<double>(n) * per_run / cpus, n > 0 ? per_run : 0.0);
  };
  double target = static_cast<double>(task_time);
  if (time_limit > 0) target = std::min(target, 0.5 * static_cast<double>(time_limit));
  long tasks = 0;
  if (o.plan_tasks > 0) {
    tasks = std::min<long>(o.plan_tasks, total);
    if (tasks < o.plan_tasks)
      std::fprintf(stderr, "warning: --tasks %d: the sweep has %ld runs; using %ld tasks\n",
                   o.plan_tasks, total, tasks);
  } else {
    const double room = std::max(0.0, target - task_fixed) * cpus;
    const long per_task = std::max<long>(1, c > 0 ? static_cast<long>(room / c) : total);
    tasks = std::max<long>(1, (total + per_task - 1) / per_task);
  }
  const long runs_per_task = (total + tasks - 1) / tasks;
  const long max_array = o.max_array;
  const long chunks = (tasks + max_array - 1) / max_array;
  const double lone_merge = tasks == 1 ? cal.merge : 0.0;
  const double task_mean = task_seconds(runs_per_task, c) + lone_merge;
  const double task_upper = task_seconds(runs_per_task, c_hi) + lone_merge;
  const double limit_auto = std::max(600.0, 2.0 * task_upper);
  const std::string time_written = time_text.empty() ? slurm::format_time(limit_auto) : time_text;
  const std::string merge_written =
      merge_time != 0 ? o.merge_time : slurm::format_time(std::max(3600.0, 3.0 * cal.merge));
  if (o.plan_tasks > 0 && tasks > 1 && task_mean < 60.0)
    std::fprintf(stderr,
                 "warning: --tasks %ld makes tasks of ~%.1f s each; schedulers throttle floods of "
                 "short jobs: without --tasks they are sized by --task-time (%s)\n",
                 tasks, task_mean, slurm::format_time(static_cast<double>(task_time)).c_str());
  if (time_limit > 0 && task_upper > static_cast<double>(time_limit))
    std::fprintf(stderr,
                 "warning: --time %s is below the estimated task length (up to %.0f s); tasks "
                 "may be killed at the limit (resubmitting them resumes)\n",
                 time_text.c_str(), task_upper);
  // The tasks (a lone unsharded task also writes the summaries), then the merge job.
  const double cpu_tasks = static_cast<double>(total) * c +
                           static_cast<double>(tasks) * task_fixed + (tasks == 1 ? cal.merge : 0.0);
  const double cpu_total = cpu_tasks + cal.merge;
  const double half = cal.per_run.size() > 1
                          ? t_quantile_975(static_cast<long>(cal.per_run.size()) - 1) * cal.sd /
                                std::sqrt(static_cast<double>(cal.per_run.size()))
                          : NAN;

  // --- Scripts --------------------------------------------------------------------------------
  const fs::path d(dir);
  const std::string sbatch_path = (d / "sweep.sbatch").string();
  const std::string merge_path = (d / "merge.sbatch").string();
  const std::string submit_path = (d / "submit.sh").string();
  const std::string sbatch_abs = output_abs + "/sweep.sbatch";
  const std::string merge_abs = output_abs + "/merge.sbatch";
  const std::string submit_abs = output_abs + "/submit.sh";
  std::string extra;
  for (const auto& x : options) extra += "#SBATCH " + x + "\n";
  std::string site;
  if (!preamble.empty()) {
    const std::string delim = slurm::heredoc_delimiter(preamble);
    site =
        "# Site set-up (slurm.preamble, --preamble-file, --preamble), run before strict mode: the\n"
        "# module commands of Lmod and Environment Modules are not written for set -euo pipefail.\n"
        "# A batch shell is not a login shell: define `module` first where the site has not.\n"
        "if ! type module >/dev/null 2>&1; then\n"
        "  for f in \"${MODULESHOME:-/nonexistent}/init/bash\" /etc/profile.d/lmod.sh \\\n"
        "      /etc/profile.d/z00_lmod.sh /etc/profile.d/modules.sh \\\n"
        "      /usr/share/lmod/lmod/init/bash /usr/share/Modules/init/bash; do\n"
        "    if [[ -r $f ]]; then . \"$f\"; break; fi\n"
        "  done\n"
        "fi\n"
        "IFS= read -r -d '' dobibs_preamble <<'" +
        delim + "' || true\n" + preamble + delim +
        "\n"
        "eval \"$dobibs_preamble\" || echo \"warning: the preamble's last command failed (exit "
        "$?)\" >&2\n"
        "unset dobibs_preamble\n";
  }
  std::string sets;
  for (const auto& x : o.overrides) sets += " --set " + shell_quote(x);
  std::string container_setup, exec;
  if (image.empty()) {
    exec = shell_quote(exe);
  } else {
    container_setup =
        "if command -v apptainer >/dev/null 2>&1; then container=apptainer\n"
        "elif command -v singularity >/dev/null 2>&1; then container=singularity\n"
        "else\n"
        "  echo \"neither apptainer nor singularity is on PATH (load it in the preamble, e.g. "
        "--preamble 'module load apptainer')\" >&2\n"
        "  exit 2\n"
        "fi\n";
    exec = "\"$container\" exec --bind " + shell_quote(binds) + " " + shell_quote(image) +
           " dobibs-sim";
  }
  std::string paths = image.empty() ? exe + ", " : "the image " + image + ", ";
  paths += sweep_abs + " (and the scenario files it names), " + output_abs;
  std::string chunk_list;
  for (long k = 0; k < chunks; ++k) {
    const long n = std::min(max_array, tasks - k * max_array);
    chunk_list += (k ? " " : "") + std::to_string(k * max_array) + ":0-" + std::to_string(n - 1);
  }
  const std::map<std::string, std::string> values = {
      {"COMMENT_NAME", slurm::comment_text(spec.name)},
      {"COMMENT_SCRIPT", slurm::comment_text(sbatch_abs)},
      {"COMMENT_PATHS", slurm::comment_text(paths)},
      {"COMMENT_SUBMIT", chunks > 1 ? "Submit all " + std::to_string(chunks) +
                                          " arrays, the merge and the report "
                                          "job with " +
                                          slurm::comment_text(submit_abs) + "."
                                    : "Submit it with the merge and report jobs: " +
                                          slurm::comment_text(submit_abs) + "."},
      {"NAME_Q", shell_quote(spec.name)},
      {"JOB_NAME", slurm::job_name(spec.name)},
      {"ARRAY", "0-" + std::to_string(std::min(max_array, tasks) - 1)},
      {"CPUS", std::to_string(cpus)},
      {"TIME", time_written},
      {"MERGE_TIME", merge_written},
      {"LOG_OUT", slurm::sbatch_quote(log_dir + "/%A_%a.out")},
      {"LOG_ERR", slurm::sbatch_quote(log_dir + "/%A_%a.err")},
      {"LOG_MERGE", slurm::sbatch_quote(log_dir + "/merge-%j.out")},
      {"SBATCH_EXTRA", extra},
      {"SITE", site},
      {"TASKS", std::to_string(tasks)},
      {"CHUNKS", std::to_string(chunks)},
      {"MAX_ARRAY", std::to_string(max_array)},
      {"CHUNK_LIST", chunk_list},
      {"SUBMIT_Q", shell_quote(submit_abs)},
      {"SCRIPT_Q", shell_quote(sbatch_abs)},
      {"MERGE_Q", shell_quote(merge_abs)},
      {"SUBMITTED_Q", shell_quote(output_abs + "/slurm/submitted.txt")},
      {"OUTPUT_Q", shell_quote(output_abs)},
      {"SWEEP_Q", shell_quote(sweep_abs)},
      {"CONTAINER_SETUP", container_setup},
      {"EXEC", exec},
      {"SETS", sets}};
  // The checked reader (regular file, size limit, ConfigError naming it): an unreadable
  // template must not become an empty script.
  const std::string sbatch =
      slurm::fill_template(read_text_file(find_template("sweep.sbatch.in")), values);
  const std::string merge =
      slurm::fill_template(read_text_file(find_template("merge.sbatch.in")), values);
  const std::string submit =
      slurm::fill_template(read_text_file(find_template("submit.sh.in")), values);

  // The array tasks run `sweep` into this directory: it is this sweep's from now on.
  claim_directory(dir, sweep_origin(o));
  for (const auto& p : {merge_path, submit_path}) check_replaceable_output(p);
  // slurmd opens the --output/--error files before the script runs: their directory must exist.
  fs::create_directories(d / "slurm");
  write_file_atomic(sbatch_path, sbatch);
  write_file_atomic(merge_path, merge);
  write_file_atomic(submit_path, submit);
  fs::permissions(submit_path,
                  fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                  fs::perm_options::add, ec);

  // --- Report ----------------------------------------------------------------------------------
  std::printf("sweep        %s (%s)\n", spec.name.c_str(), spec.file.c_str());
  std::printf("runs         %ld = %zu scenarios x %d grid points x %d seeds x %zu controllers\n",
              total, spec.scenarios.size(), grid_size(spec), spec.seeds, spec.controllers.size());
  long sampled = 0;
  for (const long n : cal.runs) sampled += n;
  std::printf(
      "calibration  %ld runs in %zu shards of the sweep (stride %ld), %.2f s CPU: %s CPU "
      "per run (median of the shards)",
      sampled, cal.runs.size(), cal.stride, cal.seconds, ms(c).c_str());
  if (cal.per_run.size() > 1)
    std::printf(" (sd %s between the shards, %.0f %%; range %s to %s)\n", ms(cal.sd).c_str(),
                100.0 * cal.sd / c, ms(cal.lo).c_str(), ms(cal.hi).c_str());
  else
    std::printf(" (one shard: no spread)\n");
  std::printf(
      "per task     %s CPU before the first run (%s loading the sweep, %s listing and "
      "resume scan)\n",
      ms(task_fixed).c_str(), ms(cal.startup).c_str(), ms(cal.empty_shard).c_str());
  std::printf("tasks        %ld of about %ld runs, %d CPUs each: ~%s per task (%s)\n", tasks,
              runs_per_task, cpus, span(task_mean).c_str(),
              o.plan_tasks > 0 ? "--tasks" : ("target " + slurm::format_time(target)).c_str());
  std::printf("arrays       %ld of at most %ld tasks (--max-array)\n", chunks, max_array);
  if (std::isfinite(half))
    std::printf(
        "estimate     %.4g core-hours of CPU (95%% interval %.4g to %.4g), %.4g "
        "core-hours allocated (%ld tasks x %d CPUs x ~%s)\n",
        cpu_total / 3600.0, (cpu_total - total * half) / 3600.0,
        (cpu_total + total * half) / 3600.0, tasks * cpus * task_mean / 3600.0, tasks, cpus,
        span(task_mean).c_str());
  else
    std::printf("estimate     %.4g core-hours of CPU, %.4g core-hours allocated\n",
                cpu_total / 3600.0, tasks * cpus * task_mean / 3600.0);
  std::printf("merge        ~%s CPU (extrapolated from the calibration's records)\n",
              span(cal.merge).c_str());
  std::printf("time limit   %s per task (%s), %s for the merge job\n", time_written.c_str(),
              time_text.empty() ? "twice the upper estimate, at least 10 min" : "given",
              merge_written.c_str());
  std::printf("scripts      %s, %s, %s\n", sbatch_path.c_str(), merge_path.c_str(),
              submit_path.c_str());
  for (const auto& x : options) std::printf("             #SBATCH %s\n", x.c_str());
  if (!image.empty()) std::printf("container    %s (binds %s)\n", image.c_str(), binds.c_str());
  std::fprintf(stderr,
               "warning: the scripts name absolute paths that must exist on the cluster's "
               "compute nodes (shared file system, same layout): %s; plan on the cluster itself "
               "if they differ there\n",
               paths.c_str());
  std::printf(
      "\nOn the cluster:\n  %s            # %ld array job(s), merge (afterok), report "
      "(afterany)\n",
      submit_abs.c_str(), chunks);
  std::printf("  cat %s/slurm/report.txt      # only when a shard failed: what to resubmit\n",
              output_abs.c_str());
  return 0;
}

}  // namespace dobibs
