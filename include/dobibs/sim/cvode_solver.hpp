// SUNDIALS CVODE (Adams or BDF) behind the Integrator interface: a move-only RAII wrapper
// whose every call is checked.
#pragma once

#include "dobibs/sim/integrator.hpp"

namespace dobibs {

class CvodeSolver final : public Integrator {
 public:
  CvodeSolver(int n, const IntegratorParams& params, RhsFn f, void* user, int nroots = 0,
              RootFn g = nullptr, std::span<const double> atol = {});
  ~CvodeSolver() override;

  /// Restart at (t, y) after a discontinuity (CVODE re-estimates its first step, order 1).
  void reinit(double t, std::span<const double> y) override;
  Outcome advance(double tout, double tstop) override;
  SolverStats stats() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dobibs
