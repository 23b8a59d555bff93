// The one place that owns SUNDIALS CVODE: a move-only RAII wrapper whose every call is checked.
// The right-hand side and root functions are plain function pointers with a user pointer, so the
// hot path has no virtual or std::function dispatch.
#pragma once

#include <memory>
#include <span>
#include <stdexcept>
#include <string>

#include "dobibs/core/scenario.hpp"

namespace dobibs {

/// Per-run solver statistics, accumulated across integrator restarts.
struct SolverStats {
  long steps = 0;
  long rhs_evals = 0;
  long error_test_failures = 0;
  long nonlinear_convergence_failures = 0;
  long nonlinear_iterations = 0;
  long jacobian_evals = 0;
  long restarts = 0;
  void add(const SolverStats& o);
};

class CvodeError : public std::runtime_error {
 public:
  CvodeError(const std::string& what, int flag) : std::runtime_error(what), flag_(flag) {}
  int flag() const { return flag_; }

 private:
  int flag_;
};

class CvodeSolver {
 public:
  /// f(t, y, ydot, user) returns 0 on success, > 0 for a recoverable failure, < 0 to stop.
  using RhsFn = int (*)(double t, const double* y, double* ydot, void* user);
  /// g(t, y, gout, user) fills nroots root functions; CVODE stops where one changes sign.
  using RootFn = int (*)(double t, const double* y, double* gout, void* user);

  enum class Outcome { kReachedTout, kReachedStop, kRoot, kFailure };

  /// `atol`, when not empty, gives one absolute tolerance per component (else params.atol).
  CvodeSolver(int n, const IntegratorParams& params, RhsFn f, void* user, int nroots = 0,
              RootFn g = nullptr, std::span<const double> atol = {});
  ~CvodeSolver();
  CvodeSolver(CvodeSolver&&) noexcept;
  CvodeSolver& operator=(CvodeSolver&&) noexcept;
  CvodeSolver(const CvodeSolver&) = delete;
  CvodeSolver& operator=(const CvodeSolver&) = delete;

  /// Restart at (t, y) after a discontinuity (CVODE re-estimates its first step).
  void reinit(double t, std::span<const double> y);
  /// Integrate towards tout without passing tstop (tout <= tstop). On return the solution at
  /// the reached time is in state(); failure_flag() and failure_message() explain a kFailure.
  Outcome advance(double tout, double tstop);
  double time() const { return t_; }
  std::span<double> state();
  std::span<const double> state() const;
  /// Which root functions fired at the last kRoot outcome (+1/-1 per function, 0 if not).
  std::span<const int> roots() const;
  int failure_flag() const { return failure_flag_; }
  const std::string& failure_message() const { return failure_message_; }
  /// Statistics accumulated over the whole run.
  SolverStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double t_ = 0.0;
  int failure_flag_ = 0;
  std::string failure_message_;
};

}  // namespace dobibs
