// `dobibs-sim sweep --plan`: calibrate one run, size the SLURM array, write its sbatch script.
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

/// One word for a POSIX shell: single-quoted, each ' written as '\''.
std::string shell_quote(const std::string& word) {
  std::string q = "'";
  for (const char c : word) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string find_template() {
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
    const fs::path f = c / "sweep.sbatch.in";
    if (fs::exists(f, ec)) return f.string();
  }
  throw ConfigError("cannot find scripts/slurm/sweep.sbatch.in (set DOBIBS_TEMPLATE_DIR)");
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size()))
    s.replace(p, from.size(), to);
  return s;
}

}  // namespace

int plan_slurm(const SweepSpec& spec, const SweepOptions& o, const std::string& dir) {
  const auto runs = expand(spec);
  // Calibrate on the first run, shortened to at most 5 simulated seconds.
  Scenario s = resolve_run(spec, runs.front());
  const double full = s.duration;
  s.duration = std::min(full, 5.0);
  s.metrics.window_start = 0.0;
  s.metrics.window_end.reset();
  check_scenario(s);
  const auto t0 = std::chrono::steady_clock::now();
  simulate(s);
  check_interrupt("calibrating the plan");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double per_run = wall * full / s.duration;
  const double core_hours = per_run * static_cast<double>(runs.size()) / 3600.0;
  const int tasks =
      o.plan_tasks > 0
          ? o.plan_tasks
          : static_cast<int>(std::clamp<long>(static_cast<long>(runs.size()) / 50, 1, 1000));
  const int cpus = o.jobs > 0 ? o.jobs : 2;
  // Time limit: the task's share of the work on its cores, times 3 for safety, at least 5 min.
  const double task_seconds = per_run * std::ceil(static_cast<double>(runs.size()) / tasks) / cpus;
  const long limit_min = std::max<long>(5, static_cast<long>(std::ceil(3.0 * task_seconds / 60.0)));
  std::printf("sweep        %s (%s)\n", spec.name.c_str(), spec.file.c_str());
  std::printf("runs         %zu = %zu scenarios x %d grid points x %d seeds x %zu controllers\n",
              runs.size(), spec.scenarios.size(), grid_size(spec), spec.seeds,
              spec.controllers.size());
  std::printf("calibration  %.3f s wall for %.1f simulated s -> %.3f s per run\n", wall, s.duration,
              per_run);
  std::printf("estimate     %.4f core-hours in all\n", core_hours);

  // The checked reader (regular file, size limit, ConfigError naming it): an unreadable
  // template must not become an empty sweep.sbatch.
  std::string script = read_text_file(find_template());
  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  std::string sets;
  for (const auto& x : o.overrides) sets += " --set " + shell_quote(x);
  script = replace_all(script, "@JOB_NAME@", spec.name);
  script = replace_all(script, "@ARRAY@", "0-" + std::to_string(tasks - 1));
  script = replace_all(script, "@TASKS@", std::to_string(tasks));
  // The sbatch options: flags over the sweep's `slurm:` section; lists are appended.
  const auto pick = [](const std::string& flag, const std::string& key) {
    return flag.empty() ? key : flag;
  };
  std::vector<std::string> options;
  const auto option = [&](const char* name, const std::string& value) {
    if (!value.empty()) options.push_back(std::string("--") + name + "=" + value);
  };
  option("partition", pick(o.partition, spec.slurm.partition));
  option("account", pick(o.account, spec.slurm.account));
  option("mem", pick(o.mem, spec.slurm.mem));
  for (const auto* list : {&spec.slurm.sbatch, &o.sbatch})
    for (const auto& x : *list) {
      if (x.rfind("--", 0) != 0 && x.rfind("-", 0) != 0)
        throw ConfigError(
            "--sbatch / slurm.sbatch: expected an sbatch option such as --qos=short, got '" + x +
            "'");
      if (x.find('\n') != std::string::npos) throw ConfigError("--sbatch: '" + x + "' spans lines");
      options.push_back(x);
    }
  std::string extra;
  for (const auto& x : options) extra += "#SBATCH " + x + "\n";
  std::string preamble = spec.slurm.preamble;
  if (!preamble.empty() && preamble.back() != '\n') preamble += "\n";
  for (const auto& x : o.preamble) preamble += x + "\n";
  const std::string time = pick(o.time, spec.slurm.time);
  // Absolute paths baked into the script: on a cluster they must name the same files there.
  const std::string output_abs = fs::absolute(dir).string();
  const std::string sweep_abs = fs::absolute(spec.file).string();
  const std::string paths =
      exe + ", " + sweep_abs + " (and the scenario files it names), " + output_abs;
  script = replace_all(script, "@TIME@", time.empty() ? std::to_string(limit_min) : time);
  script = replace_all(script, "@SBATCH_EXTRA@", extra);
  script = replace_all(script, "@PREAMBLE@", preamble);
  script = replace_all(script, "@PATHS@", paths);
  script = replace_all(script, "@CPUS@", std::to_string(cpus));
  // The exec line takes shell-quoted words (a path may hold spaces, quotes or '$').
  script = replace_all(script, "@OUTPUT_Q@", shell_quote(output_abs));
  script = replace_all(script, "@SWEEP_Q@", shell_quote(sweep_abs));
  script = replace_all(script, "@DOBIBS_Q@", shell_quote(exe));
  script = replace_all(script, "@OUTPUT@", output_abs);
  script = replace_all(script, "@SWEEP@", sweep_abs);
  script = replace_all(script, "@DOBIBS@", exe);
  script = replace_all(script, "@SETS@", sets);
  // The array tasks run `sweep` into this directory: it is this sweep's from now on.
  claim_directory(dir, sweep_origin(o));
  // slurmd opens the --output/--error files before the script runs: their directory must exist.
  fs::create_directories(fs::path(dir) / "slurm");
  const std::string path = (fs::path(dir) / "sweep.sbatch").string();
  write_file_atomic(path, script);
  std::printf("sbatch       %s (array 0-%d, %d cpus per task, time limit %s)\n", path.c_str(),
              tasks - 1, cpus,
              time.empty() ? (std::to_string(limit_min) + " min").c_str() : time.c_str());
  for (const auto& x : options) std::printf("             #SBATCH %s\n", x.c_str());
  std::fprintf(stderr,
               "warning: %s names absolute paths that must exist on the cluster's compute nodes "
               "(shared file system, same layout): the executable %s, the sweep file %s and the "
               "scenario files it names, and the output directory %s; plan on the cluster itself "
               "if they differ there\n",
               path.c_str(), exe.c_str(), sweep_abs.c_str(), output_abs.c_str());
  std::printf("\nOn the cluster:\n  sbatch --wait %s\n  %s merge %s\n", path.c_str(), exe.c_str(),
              fs::absolute(dir).string().c_str());
  return 0;
}

}  // namespace dobibs
