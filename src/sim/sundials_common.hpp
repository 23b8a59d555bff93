// Private to src/sim: what the CVODE and ARKODE wrappers share — the checked-call helpers, the
// SUNDIALS context and solution/tolerance vectors, and the trampolines from SUNDIALS' N_Vector
// callbacks to the Integrator's plain function pointers.
#pragma once

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <algorithm>
#include <span>
#include <string>

#include "dobibs/sim/integrator.hpp"
#include "fast_nvector.hpp"

namespace dobibs::sundials {

/// The package's name for a return flag (CVodeGetReturnFlagName, ERKStepGetReturnFlagName...).
using FlagNameFn = std::string (*)(int flag);

/// Throws CvodeError naming the call and the flag when flag < 0 (a SUNDIALS error).
inline void check(int flag, const char* call, FlagNameFn name) {
  if (flag < 0) throw CvodeError(std::string(call) + " failed: " + name(flag), flag);
}
template <class T>
void check_ptr(T* p, const char* call) {
  if (!p) throw CvodeError(std::string(call) + " returned null", -1);
}

/// The state every wrapper holds besides the package's memory block; pass its address as the
/// package's user data, so rhs() and root() recover it. Declare it before the package memory,
/// which must be freed first (this frees the vectors and the context).
struct Common {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;     // the solution vector the Integrator's state() views
  N_Vector atol = nullptr;  // per-component absolute tolerances, or null for a scalar one
  int n = 0;
  Integrator::RhsFn f = nullptr;
  Integrator::RootFn g = nullptr;
  void* user = nullptr;

  /// Creates the context and a zeroed solution vector of n components.
  Common(int n_, Integrator::RhsFn f_, Integrator::RootFn g_, void* user_, FlagNameFn name)
      : n(n_), f(f_), g(g_), user(user_) {
    check(SUNContext_Create(nullptr, &ctx), "SUNContext_Create", name);
    y = N_VNew_Serial(n, ctx);
    check_ptr(y, "N_VNew_Serial");
    N_VConst(0.0, y);
    // Compiled kernels (fast_nvector.cpp); the integrators' work vectors are clones of y and
    // inherit them.
    install_fast_kernels(y);
  }
  Common(const Common&) = delete;
  Common& operator=(const Common&) = delete;
  ~Common() {
    if (y) N_VDestroy(y);
    if (atol) N_VDestroy(atol);
    if (ctx) SUNContext_Free(&ctx);
  }

  std::span<double> state() { return {N_VGetArrayPointer(y), static_cast<size_t>(n)}; }

  /// A vector of the per-component tolerances `a` (a.size() == n), kept alive with *this.
  N_Vector tolerance_vector(std::span<const double> a) {
    atol = N_VNew_Serial(n, ctx);
    check_ptr(atol, "N_VNew_Serial");
    install_fast_kernels(atol);
    std::copy(a.begin(), a.end(), N_VGetArrayPointer(atol));
    return atol;
  }

  static int rhs(double t, N_Vector y, N_Vector ydot, void* self) {
    auto* s = static_cast<Common*>(self);
    return s->f(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), s->user);
  }
  static int root(double t, N_Vector y, double* gout, void* self) {
    auto* s = static_cast<Common*>(self);
    return s->g(t, N_VGetArrayPointer(y), gout, s->user);
  }
  /// The package's error handler (CVodeSetErrHandlerFn, ERKStepSetErrHandlerFn): SUNDIALS
  /// prints nothing itself (its "[ARKODE ERROR] ... failed in an unrecoverable manner" came
  /// before our own "interrupted", and for a real failure repeated what the run reports). A
  /// failure is reported once, by the wrappers: the return flag's name and the time reached
  /// (outcome() below) become the run's status and reason.
  static void silence_errors(int, const char*, const char*, char*, void*) {}
};

/// The Integrator outcome of a CVode / ERKStepEvolve return flag. `get_roots` fills the
/// integrator's roots() on a root return; any other flag >= 0 or < 0 is a failure whose message
/// names the package, the flag and the time reached.
template <int kSuccess, int kStop, int kRoot, class GetRoots>
Integrator::Outcome outcome(int flag, GetRoots get_roots, const char* package, FlagNameFn name,
                            double t_reached, int& failure_flag, std::string& failure_message) {
  switch (flag) {
    case kSuccess:
      return Integrator::Outcome::kReachedTout;
    case kStop:
      return Integrator::Outcome::kReachedStop;
    case kRoot:
      get_roots();
      return Integrator::Outcome::kRoot;
    default:
      failure_flag = flag;
      failure_message =
          std::string(package) + ": " + name(flag) + " at t = " + std::to_string(t_reached);
      return Integrator::Outcome::kFailure;
  }
}

}  // namespace dobibs::sundials
