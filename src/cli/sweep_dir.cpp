// A sweep's output directory: its origin file, and the checks before a sweep takes it.
#include "sweep_dir.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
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

namespace {
std::string origin_text(const SweepOrigin& o);
}  // namespace

void write_origin(const std::string& dir, const SweepOrigin& o) {
  write_file_atomic((fs::path(dir) / "sweep.origin").string(), origin_text(o));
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
/// new or replaceable (a regular file that no input is: atomic_file.hpp); anything under
/// journal/, traces/ and shards/ that is not a directory must be too (a symlink, FIFO or device
/// there is refused, whichever run it belongs to). Creates nothing.
void check_sweep_outputs(const std::string& dir) {
  for (const char* f :
       {"sweep.sbatch", "runs.csv", "summary.csv", "summary.md", "summary.h5", "sweep.lock"})
    check_replaceable_output((fs::path(dir) / f).string());
  for (const char* sub : {"journal", "traces", "shards", "slurm"}) {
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

/// Entries of a directory without sweep.origin that a sweep may find there while another
/// process claims it: the lock file and temporary files (the other process's sweep.origin
/// being created, its probe of the directory).
bool only_claim_files(const std::string& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    const bool temp = n.size() > 1 && n[0] == '.' && n.find(".tmp.") != std::string::npos;
    if (n != "sweep.lock" && !temp) return false;
  }
  return true;
}

std::string origin_text(const SweepOrigin& o) {
  std::ostringstream s;
  s << "sweep_file " << o.file << "\n";
  for (const auto& x : o.overrides) s << "set " << x << "\n";
  return s.str();
}

/// Create `dir`/sweep.origin only if it does not exist: a complete temporary file linked to the
/// final name (link(2) is atomic, also on NFS, and fails when the name exists). False when
/// another process created it first.
bool create_origin(const std::string& dir, const SweepOrigin& o) {
  static std::atomic<unsigned> counter{0};
  const fs::path final_path = fs::path(dir) / "sweep.origin";
  const fs::path temp = fs::path(dir) / (".sweep.origin.tmp." + std::to_string(::getpid()) + "." +
                                         std::to_string(counter.fetch_add(1)));
  const std::string text = origin_text(o);
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) output_fail(final_path.string(), std::strerror(errno));
  const bool written = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  const int write_err = errno;
  if (::close(fd) != 0 || !written) {
    ::unlink(temp.c_str());
    output_fail(final_path.string(), std::strerror(written ? errno : write_err));
  }
  const int rc = ::link(temp.c_str(), final_path.c_str());
  const int link_err = errno;
  ::unlink(temp.c_str());
  if (rc == 0) return true;
  if (link_err == EEXIST) return false;
  output_fail(final_path.string(), std::strerror(link_err));
}

}  // namespace

/// Make `dir` this sweep's: a new path, an empty directory or a directory whose sweep.origin
/// names the same sweep file and overrides; never a directory holding anything else (its files
/// would be replaced), nor one another sweep claims at the same time. Checks every output first,
/// then creates the directory and, holding its claim lock, sweep.origin.
void claim_directory(const std::string& dir, const SweepOrigin& origin) {
  check_layout(dir);
  check_sweep_outputs(dir);
  auto same = [&](const SweepOrigin& prev) {
    if (prev.file != origin.file || prev.overrides != origin.overrides)
      throw ConfigError(dir + ": holds results of another sweep (" + prev.file +
                        "); choose another -o directory");
  };
  auto foreign = [&] {
    throw ConfigError(dir +
                      ": not empty and not a sweep output directory (no sweep.origin); "
                      "refusing to write into it: choose a new or empty -o directory");
  };
  std::error_code ec;
  if (fs::is_directory(fs::status(dir, ec))) {
    std::optional<SweepOrigin> prev = read_origin(dir);
    // The listing comes after the look for sweep.origin: another process may claim the
    // directory and start writing into it in between, so an entry other than the claim's own
    // makes the directory foreign only if there is still no sweep.origin.
    if (!prev && !only_claim_files(dir)) {
      prev = read_origin(dir);
      if (!prev) foreign();
    }
    if (prev) same(*prev);
  }
  try {
    // Creates the directory and probes it with a temporary file (sweep.origin, once read, is an
    // input and never replaced).
    check_output_path((fs::path(dir) / "runs.csv").string());
  } catch (const OutputError& e) {
    throw ConfigError(std::string("output directory: ") + e.what());
  }
  std::string note;  // locks unsupported: said once, by the sweep (sweep.origin's link suffices)
  with_claim_lock(
      dir,
      [&] {
        // Again under the lock: another process may have claimed the directory meanwhile.
        if (const auto prev = read_origin(dir)) return same(*prev);
        if (!only_claim_files(dir)) foreign();
        if (!create_origin(dir, origin)) {
          const auto prev = read_origin(dir);  // the other process was first
          if (prev) same(*prev);
        }
      },
      &note);
}

SweepOrigin sweep_origin(const SweepOptions& o) {
  return {fs::absolute(o.config).lexically_normal().string(), o.overrides};
}

}  // namespace dobibs
