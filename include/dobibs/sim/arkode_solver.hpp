// SUNDIALS ARKODE ERKStep (explicit Runge-Kutta, embedded error estimate, Hermite dense output)
// behind the Integrator interface; RAII, every call checked. A one-step method needs no
// history, so a restart after a held input changes costs one right-hand-side evaluation and
// starts from the last step size the controller chose instead of a fresh estimate.
#pragma once

#include "dobibs/sim/integrator.hpp"

namespace dobibs {

class ArkodeErkSolver final : public Integrator {
 public:
  ArkodeErkSolver(int n, const IntegratorParams& params, RhsFn f, void* user, int nroots = 0,
                  RootFn g = nullptr, std::span<const double> atol = {});
  ~ArkodeErkSolver() override;

  void reinit(double t, std::span<const double> y) override;
  Outcome advance(double tout, double tstop) override;
  SolverStats stats() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dobibs
