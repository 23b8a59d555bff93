// Private to src/sim: the integrators behind make_integrator (integrator.hpp), one factory per
// package.
#pragma once

#include "dobibs/sim/integrator.hpp"

namespace dobibs {

using IntegratorPtr = std::unique_ptr<Integrator>;

/// make_integrator's arguments.
struct IntegratorSetup {
  int n;
  const IntegratorParams& params;
  Integrator::RhsFn f;
  void* user;
  int nroots;
  Integrator::RootFn g;
  std::span<const double> atol;  // empty: params.atol for every component
};

/// SUNDIALS CVODE, Adams (fixed-point iteration) or BDF (dense Newton): cvode_solver.cpp.
IntegratorPtr make_cvode_solver(const IntegratorSetup& setup);
/// SUNDIALS ARKODE ERKStep with an embedded explicit Runge-Kutta pair: arkode_solver.cpp.
IntegratorPtr make_erk_solver(const IntegratorSetup& setup);
/// Classical fixed-step Runge-Kutta 4 with its order-3 continuous extension: rk4_solver.cpp.
IntegratorPtr make_rk4_solver(const IntegratorSetup& setup);

}  // namespace dobibs
