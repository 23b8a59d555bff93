// The process's interrupt request (SIGINT/SIGTERM): one flag, set by the signal
// handler, polled by one cheap call wherever work can be long (config loading, the solver's
// right-hand side, verify, eval-controller, the HDF5 build and write). A command that sees it
// stops, removes what it had half-written and exits 130 (apps/dobibs-sim.cpp).
#pragma once

#include <atomic>
#include <stdexcept>
#include <string>

namespace dobibs {

/// The flag itself (lock-free, so setting it from a signal handler is async-signal-safe).
std::atomic<bool>& interrupt_flag() noexcept;

/// True once an interrupt was requested: one relaxed atomic load.
inline bool interrupt_requested() noexcept {
  return interrupt_flag().load(std::memory_order_relaxed);
}

/// Thrown by check_interrupt(): the command stops and exits 130 (not an error of the input).
class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(const std::string& what) : std::runtime_error(what) {}
};

/// Throws Interrupted("interrupted while <doing>") when an interrupt was requested.
inline void check_interrupt(const char* doing) {
  if (interrupt_requested()) throw Interrupted(std::string("interrupted while ") + doing);
}

/// SIGINT and SIGTERM set the flag (a second signal of either kind ends the process at once,
/// exit 130, for a command stuck where nothing polls the flag).
void install_interrupt_handlers();

/// While one is alive, an interrupt ends the process at once from the signal handler (exit
/// 130): for long phases that only read (a resume scan over many record files) and whose code
/// has no poll of its own. Nothing may be written to disk while one is alive, and no other
/// thread may be writing. Entered with the flag already set, it throws Interrupted.
class ExitOnInterrupt {
 public:
  explicit ExitOnInterrupt(const char* doing);
  ~ExitOnInterrupt();
  ExitOnInterrupt(const ExitOnInterrupt&) = delete;
  ExitOnInterrupt& operator=(const ExitOnInterrupt&) = delete;
};

}  // namespace dobibs
