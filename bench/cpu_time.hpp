// CPU time for the benchmarks that time whole runs (a loaded machine inflates wall time).
#pragma once

#include <time.h>

namespace dobibs::bench {

/// CPU seconds of `clock`: CLOCK_PROCESS_CPUTIME_ID (all threads) or CLOCK_THREAD_CPUTIME_ID.
inline double cpu_seconds(clockid_t clock = CLOCK_PROCESS_CPUTIME_ID) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace dobibs::bench
