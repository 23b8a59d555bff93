// What the fuzz targets share: a scratch file per process for inputs that are read from disk,
// and the one way a finding is reported (libFuzzer keeps the input that aborted).
#pragma once

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace fuzz {

[[noreturn]] inline void finding(const char* what, const std::string& detail = {}) {
  std::fprintf(stderr, "\nFINDING: %s\n%s\n", what, detail.c_str());
  std::abort();
}

/// A file name in the temporary directory, unique to this process and `tag`.
inline std::string scratch(const char* tag) {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir && *dir ? dir : "/tmp") + "/dobibs-fuzz-" + std::to_string(::getpid()) +
         "-" + tag;
}

/// Write `data` to `path` (replacing it); false on failure.
inline bool write_file(const std::string& path, const std::string& data) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  const bool ok = std::fwrite(data.data(), 1, data.size(), f) == data.size();
  return std::fclose(f) == 0 && ok;
}

}  // namespace fuzz
