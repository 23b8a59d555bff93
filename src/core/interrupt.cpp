// The interrupt flag and the SIGINT/SIGTERM handlers (see interrupt.hpp).
#include "dobibs/core/interrupt.hpp"

#include <signal.h>
#include <unistd.h>

#include <cstring>

namespace dobibs {

namespace {

std::atomic<bool> g_interrupt{false};
std::atomic<int> g_exit_scopes{0};  // live ExitOnInterrupt scopes
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "the signal handler needs lock-free atomics");

// Only async-signal-safe calls here: atomic stores and loads, write(2), _exit(2).
void exit_now() {
  static const char kMsg[] = "interrupted\n";
  const ssize_t ignored = ::write(STDERR_FILENO, kMsg, sizeof kMsg - 1);
  (void)ignored;
  ::_exit(130);
}

extern "C" void on_interrupt(int) {
  const bool again = g_interrupt.exchange(true);
  if (again || g_exit_scopes.load() > 0) exit_now();
}

}  // namespace

std::atomic<bool>& interrupt_flag() noexcept { return g_interrupt; }

void install_interrupt_handlers() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // as signal(): interrupted reads and writes resume
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

ExitOnInterrupt::ExitOnInterrupt(const char* doing) {
  g_exit_scopes.fetch_add(1);
  // A signal that came before the scope began set only the flag.
  if (interrupt_requested()) {
    g_exit_scopes.fetch_sub(1);
    check_interrupt(doing);
  }
}

ExitOnInterrupt::~ExitOnInterrupt() { g_exit_scopes.fetch_sub(1); }

}  // namespace dobibs
