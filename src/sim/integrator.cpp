#include "dobibs/sim/integrator.hpp"

#include "dobibs/sim/arkode_solver.hpp"
#include "dobibs/sim/cvode_solver.hpp"

namespace dobibs {

void SolverStats::add(const SolverStats& o) {
  steps += o.steps;
  rhs_evals += o.rhs_evals;
  error_test_failures += o.error_test_failures;
  nonlinear_convergence_failures += o.nonlinear_convergence_failures;
  nonlinear_iterations += o.nonlinear_iterations;
  jacobian_evals += o.jacobian_evals;
  restarts += o.restarts;
}

std::unique_ptr<Integrator> make_integrator(int n, const IntegratorParams& p, Integrator::RhsFn f,
                                            void* user, int nroots, Integrator::RootFn g,
                                            std::span<const double> atol) {
  switch (p.method) {
    case IntegratorParams::Method::kAdams:
    case IntegratorParams::Method::kBdf:
      return std::make_unique<CvodeSolver>(n, p, f, user, nroots, g, atol);
    case IntegratorParams::Method::kDormandPrince54:
    case IntegratorParams::Method::kBogackiShampine32:
      return std::make_unique<ArkodeErkSolver>(n, p, f, user, nroots, g, atol);
  }
  throw CvodeError("unknown integrator method", -1);
}

}  // namespace dobibs
