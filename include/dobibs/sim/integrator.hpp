// The integrator seen by the simulator: one interface over SUNDIALS CVODE (multistep Adams/BDF)
// and ARKODE ERKStep (one-step explicit Runge-Kutta pairs). The right-hand side and root
// functions are plain function pointers with a user pointer, so the hot path has no virtual or
// std::function dispatch; only advance() and reinit() are virtual (once per stop).
#pragma once

#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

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

/// A SUNDIALS call failed during set-up or between steps (not a step failure, see kFailure).
class CvodeError : public std::runtime_error {
 public:
  CvodeError(const std::string& what, int flag) : std::runtime_error(what), flag_(flag) {}
  int flag() const { return flag_; }

 private:
  int flag_;
};

class Integrator {
 public:
  /// f(t, y, ydot, user) returns 0 on success, > 0 for a recoverable failure, < 0 to stop.
  using RhsFn = int (*)(double t, const double* y, double* ydot, void* user);
  /// g(t, y, gout, user) fills nroots root functions; the integrator stops where one changes sign.
  using RootFn = int (*)(double t, const double* y, double* gout, void* user);

  enum class Outcome { kReachedTout, kReachedStop, kRoot, kFailure };

  virtual ~Integrator() = default;
  Integrator() = default;
  Integrator(const Integrator&) = delete;
  Integrator& operator=(const Integrator&) = delete;

  /// Restart at (t, y) after a discontinuity of the right-hand side or a projection of y.
  virtual void reinit(double t, std::span<const double> y) = 0;
  /// Integrate towards tout without passing tstop (tout <= tstop). A tout before tstop is
  /// reached by the method's dense output (interpolation) when a step passes it. On return the
  /// solution at the reached time is in state(); failure_flag() and failure_message() explain a
  /// kFailure.
  virtual Outcome advance(double tout, double tstop) = 0;
  double time() const { return t_; }
  std::span<double> state() { return y_; }
  std::span<const double> state() const { return y_; }
  /// Which root functions fired at the last kRoot outcome (+1/-1 per function, 0 if not).
  std::span<const int> roots() const { return roots_; }
  int failure_flag() const { return failure_flag_; }
  const std::string& failure_message() const { return failure_message_; }
  /// Statistics accumulated over the whole run.
  virtual SolverStats stats() const = 0;

 protected:
  double t_ = 0.0;
  std::span<double> y_;     // the implementation's solution vector
  std::vector<int> roots_;  // one entry per root function
  int failure_flag_ = 0;
  std::string failure_message_;
};

/// The integrator `params.method` names: CVODE for adams/bdf, ARKODE ERKStep for the explicit
/// Runge-Kutta pairs. `atol`, when not empty, gives one absolute tolerance per component (else
/// params.atol).
std::unique_ptr<Integrator> make_integrator(int n, const IntegratorParams& params,
                                            Integrator::RhsFn f, void* user, int nroots = 0,
                                            Integrator::RootFn g = nullptr,
                                            std::span<const double> atol = {});

}  // namespace dobibs
