// Private to the sweep commands (sweep.cpp, sweep_dir.cpp, sweep_slurm.cpp, merge.cpp): a sweep's
// output directory and what it belongs to, and the SLURM plan.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "dobibs/cli/commands.hpp"
#include "dobibs/io/sweep.hpp"

namespace dobibs {

/// The sweep a directory belongs to: the spec file (absolute) and the --set overrides.
struct SweepOrigin {
  std::string file;
  std::vector<std::string> overrides;
};

/// Write `dir`/sweep.origin (atomically).
void write_origin(const std::string& dir, const SweepOrigin& o);
/// The origin of `dir`, or nothing when it has no sweep.origin (ConfigError when damaged).
std::optional<SweepOrigin> read_origin(const std::string& dir);
/// Take `dir` for the sweep `origin`: a new path, an empty directory or one of the same sweep;
/// every file the sweep writes is checked first (exit 2 before any work).
void claim_directory(const std::string& dir, const SweepOrigin& origin);
/// The origin a `sweep` command line names.
SweepOrigin sweep_origin(const SweepOptions& o);
/// `sweep --plan`: calibrate, write the SLURM array script and the directory's origin.
int plan_slurm(const SweepSpec& spec, const SweepOptions& o, const std::string& dir);

}  // namespace dobibs
