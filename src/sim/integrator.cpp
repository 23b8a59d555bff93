#include "dobibs/sim/integrator.hpp"

#include "solvers.hpp"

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
  const IntegratorSetup setup{n, p, f, user, nroots, g, atol};
  switch (p.method) {
    case IntegratorParams::Method::kAdams:
    case IntegratorParams::Method::kBdf:
      return make_cvode_solver(setup);
    case IntegratorParams::Method::kDormandPrince54:
    case IntegratorParams::Method::kBogackiShampine32:
      return make_erk_solver(setup);
    case IntegratorParams::Method::kRk4:
      return make_rk4_solver(setup);
  }
  throw CvodeError("unknown integrator method", -1);
}

}  // namespace dobibs
