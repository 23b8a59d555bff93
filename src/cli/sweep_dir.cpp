// A sweep's output directory: its origin file, and the checks before a sweep takes it.
#include "sweep_dir.hpp"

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

namespace dobibs {

namespace fs = std::filesystem;

void write_origin(const std::string& dir, const SweepOrigin& o) {
  std::ostringstream s;
  s << "sweep_file " << o.file << "\n";
  for (const auto& x : o.overrides) s << "set " << x << "\n";
  write_file_atomic((fs::path(dir) / "sweep.origin").string(), s.str());
}

std::optional<SweepOrigin> read_origin(const std::string& dir) {
  const std::string path = (fs::path(dir) / "sweep.origin").string();
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(path, ec))) return std::nullopt;
  std::istringstream in(read_text_file(path));
  SweepOrigin o;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("sweep_file ", 0) == 0) o.file = line.substr(11);
    if (line.rfind("set ", 0) == 0) o.overrides.push_back(line.substr(4));
  }
  return o;
}

namespace {

/// Before anything is written to a sweep's directory: each file the sweep writes there must be
/// new or replaceable (a regular file that no input is: atomic_file.hpp); anything under runs/,
/// traces/ and shards/ that is not a directory must be too (a symlink, FIFO or device there is
/// refused, whichever run it belongs to). Creates nothing.
void check_sweep_outputs(const std::string& dir) {
  for (const char* f : {"sweep.sbatch", "runs.csv", "summary.csv", "summary.md", "summary.h5"})
    check_replaceable_output((fs::path(dir) / f).string());
  for (const char* sub : {"runs", "traces", "shards", "slurm"}) {
    const fs::path root = fs::path(dir) / sub;
    std::error_code ec;
    const auto st = fs::symlink_status(root, ec);
    if (!fs::exists(st)) continue;
    if (!fs::is_directory(st)) {
      check_replaceable_output(root.string());  // names a symlink, FIFO or device as such
      throw ConfigError("cannot write " + root.string() + ": expected a directory, found a file");
    }
    for (auto it = fs::recursive_directory_iterator(root, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
      check_interrupt("checking the sweep's output directory");
      if (!fs::is_directory(it->symlink_status(ec))) check_replaceable_output(it->path().string());
    }
  }
}

}  // namespace

/// Make `dir` this sweep's: a new path, an empty directory or a directory whose sweep.origin
/// names the same sweep file and overrides; never a directory holding anything else (its files
/// would be replaced). Checks every output first, then creates the directory and writes
/// sweep.origin.
void claim_directory(const std::string& dir, const SweepOrigin& origin) {
  check_sweep_outputs(dir);
  std::error_code ec;
  std::optional<SweepOrigin> prev;
  if (fs::is_directory(fs::status(dir, ec))) {
    prev = read_origin(dir);
    if (!prev) {
      // Entries other than another shard's sweep.origin being written (it renames its
      // temporary file into place before it writes anything else, hence the second look).
      bool foreign = false;
      for (const auto& e : fs::directory_iterator(dir, ec))
        foreign = foreign || e.path().filename().string().rfind(".sweep.origin.tmp.", 0) != 0;
      if (foreign) prev = read_origin(dir);
      if (foreign && !prev)
        throw ConfigError(dir +
                          ": not empty and not a sweep output directory (no sweep.origin); "
                          "refusing to write into it: choose a new or empty -o directory");
    }
    if (prev && (prev->file != origin.file || prev->overrides != origin.overrides))
      throw ConfigError(dir + ": holds results of another sweep (" + prev->file +
                        "); choose another -o directory");
  }
  try {
    // Creates the directory and probes it with a temporary file (sweep.origin, once read, is an
    // input and never replaced).
    check_output_path((fs::path(dir) / "runs.csv").string());
  } catch (const OutputError& e) {
    throw ConfigError(std::string("output directory: ") + e.what());
  }
  if (!prev) write_origin(dir, origin);
}

SweepOrigin sweep_origin(const SweepOptions& o) {
  return {fs::absolute(o.config).lexically_normal().string(), o.overrides};
}

}  // namespace dobibs
