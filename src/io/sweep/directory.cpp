// A sweep directory's housekeeping and its locks (docs/sweep-directory.md).
#include "directory.hpp"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>

#include "dobibs/io/sweep.hpp"
#include "lock.hpp"

namespace dobibs {

namespace fs = std::filesystem;

namespace sweepdir {

namespace {

/// A temporary file is stale when no process holds the directory (the caller has its lock
/// exclusively) and it has not been written for this long: the second condition keeps the
/// files of a writer on another host safe where locks are not seen across hosts.
constexpr auto kStaleAge = std::chrono::seconds(60);

bool is_temp_name(const std::string& n) {
  return n.size() > 1 && n[0] == '.' && n.find(".tmp.") != std::string::npos;
}

}  // namespace

std::pair<long, long> stale_temps(const std::string& dir, bool remove) {
  long removed = 0, kept = 0;
  const auto now = fs::file_time_type::clock::now();
  auto look = [&](const fs::directory_entry& e) {
    const std::string n = e.path().filename().string();
    std::error_code ec;
    if (!is_temp_name(n) || !fs::is_regular_file(e.symlink_status(ec))) return;
    const auto age = now - e.last_write_time(ec);
    if (remove && !ec && age >= kStaleAge && fs::remove(e.path(), ec))
      ++removed;
    else
      ++kept;
  };
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) look(e);
  for (const char* sub : {"shards", "journal"}) {
    const fs::path p = fs::path(dir) / sub;
    if (!fs::is_directory(fs::symlink_status(p, ec))) continue;
    for (const auto& e : fs::directory_iterator(p, ec)) look(e);
  }
  const fs::path traces = fs::path(dir) / "traces";
  if (fs::is_directory(fs::symlink_status(traces, ec)))
    for (auto it = fs::recursive_directory_iterator(traces, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec))
      look(*it);
  return {removed, kept};
}

}  // namespace sweepdir

void check_layout(const std::string& dir) {
  const fs::path runs = fs::path(dir) / "runs";
  std::error_code ec;
  if (!fs::is_directory(fs::symlink_status(runs, ec))) return;
  for (auto it = fs::recursive_directory_iterator(runs, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it->path().extension() != ".run" || it->path().filename().string()[0] == '.') continue;
    std::string version;
    std::ifstream in(it->path());
    for (std::string line; std::getline(in, line) && version.empty();)
      if (line.rfind("code_version ", 0) == 0) version = line.substr(13);
    throw ConfigError(
        dir + ": holds run records in the old layout (one file per run under runs/" +
        (version.empty() ? "" : ", written by dobibs-sim " + version) +
        "); this version keeps them in per-shard journals (journal/, docs/sweep-directory.md) and "
        "does not read the old files: every record names the code version that made it, so none "
        "of them would be reused by this version anyway. Run the sweep into a new -o directory "
        "(or finish this one with the version that wrote it); its summaries (runs.csv, "
        "summary.*) stay readable as they are");
  }
}

DirectoryState tidy_directory(const std::string& dir, bool remove_stale) {
  DirectoryState st;
  const std::string path = (fs::path(dir) / "sweep.lock").string();
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(path, ec))) {
    // No sweep process has used the directory since locks came in: nobody to wait for.
    if (remove_stale) {
      const auto [removed, kept] = sweepdir::stale_temps(dir, false);
      st.temps_kept = kept + removed;
    }
    return st;
  }
  std::optional<sweeplock::LockFile> opened;
  try {
    opened.emplace(path);
  } catch (const ConfigError&) {
    return st;  // cannot be opened for writing (a read-only copy of a sweep): nobody to ask
  }
  sweeplock::LockFile& lock = *opened;
  using R = sweeplock::LockFile::Result;
  const R r = lock.lock(sweeplock::Range::kMember, true, false);
  st.in_use = r == R::kBusy;
  if (r == R::kUnsupported)
    st.lock_note = "warning: " + path + ": the file system does not support locks (" +
                   lock.unsupported_reason() + "): other processes in " + dir + " are not detected";
  const auto [removed, kept] = sweepdir::stale_temps(dir, remove_stale && r == R::kLocked);
  st.stale_temps_removed = removed;
  st.temps_kept = kept;
  return st;
}

void with_claim_lock(const std::string& dir, const std::function<void()>& fn, std::string* note) {
  sweeplock::LockFile lock((fs::path(dir) / "sweep.lock").string());
  if (lock.lock(sweeplock::Range::kClaim, true, true) ==
          sweeplock::LockFile::Result::kUnsupported &&
      note)
    *note = "warning: " + lock.path() + ": the file system does not support locks (" +
            lock.unsupported_reason() + "): two sweeps starting in " + dir +
            " at the same time are told apart by sweep.origin alone";
  fn();
}

}  // namespace dobibs
