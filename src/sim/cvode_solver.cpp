// SUNDIALS CVODE (Adams or BDF) behind the Integrator interface; RAII, every call checked. A
// restart re-estimates the first step at order 1.
#include <cvode/cvode.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>
#include <sunnonlinsol/sunnonlinsol_newton.h>

#include <cstdlib>

#include "solvers.hpp"
#include "sundials_common.hpp"

namespace dobibs {

namespace {

std::string flag_name(int flag) {
  char* name = CVodeGetReturnFlagName(flag);  // allocated by SUNDIALS: free it (LeakSanitizer)
  std::string s = name ? name : "?";
  std::free(name);
  return s;
}
void check(int flag, const char* call) { sundials::check(flag, call, &flag_name); }
using sundials::check_ptr;

class CvodeSolver final : public Integrator {
 public:
  explicit CvodeSolver(const IntegratorSetup& setup);
  ~CvodeSolver() override {
    if (mem_) CVodeFree(&mem_);
    if (NLS_) SUNNonlinSolFree(NLS_);
    if (LS_) SUNLinSolFree(LS_);
    if (A_) SUNMatDestroy(A_);
  }

  void reinit(double t, std::span<const double> y) override {
    done_.add(segment());
    done_.restarts += 1;
    std::copy(y.begin(), y.end(), y_.begin());
    check(CVodeReInit(mem_, t, s_.y), "CVodeReInit");
    t_ = t;
  }
  Outcome advance(double tout, double tstop) override {
    check(CVodeSetStopTime(mem_, tstop), "CVodeSetStopTime");
    const int flag = CVode(mem_, tout, s_.y, &t_, CV_NORMAL);
    return sundials::outcome<CV_SUCCESS, CV_TSTOP_RETURN, CV_ROOT_RETURN>(
        flag, [&] { check(CVodeGetRootInfo(mem_, roots_.data()), "CVodeGetRootInfo"); }, "CVODE",
        &flag_name, t_, failure_flag_, failure_message_);
  }
  SolverStats stats() const override {
    SolverStats s = done_;
    s.add(segment());
    return s;
  }

 private:
  /// The counters since the last CVodeReInit (which zeroes them).
  SolverStats segment() const {
    SolverStats s;
    CVodeGetNumSteps(mem_, &s.steps);
    CVodeGetNumRhsEvals(mem_, &s.rhs_evals);
    CVodeGetNumErrTestFails(mem_, &s.error_test_failures);
    CVodeGetNumNonlinSolvConvFails(mem_, &s.nonlinear_convergence_failures);
    CVodeGetNumNonlinSolvIters(mem_, &s.nonlinear_iterations);
    if (A_) {  // Newton with a dense difference-quotient Jacobian
      long nje = 0, nfels = 0;
      CVodeGetNumJacEvals(mem_, &nje);
      CVodeGetNumLinRhsEvals(mem_, &nfels);
      s.jacobian_evals = nje;
      s.rhs_evals += nfels;  // difference-quotient Jacobian evaluations of f
    }
    return s;
  }

  sundials::Common s_;  // declared first: destroyed after the package memory below
  void* mem_ = nullptr;
  SUNMatrix A_ = nullptr;
  SUNLinearSolver LS_ = nullptr;
  SUNNonlinearSolver NLS_ = nullptr;
  SolverStats done_;  // statistics of the segments before the last restart
};

CvodeSolver::CvodeSolver(const IntegratorSetup& setup)
    : s_(setup.n, setup.f, setup.g, setup.user, &flag_name) {
  const IntegratorParams& p = setup.params;
  y_ = s_.state();
  const bool bdf = p.method == IntegratorParams::Method::kBdf;
  mem_ = CVodeCreate(bdf ? CV_BDF : CV_ADAMS, s_.ctx);
  check_ptr(mem_, "CVodeCreate");
  check(CVodeInit(mem_, &sundials::Common::rhs, 0.0, s_.y), "CVodeInit");
  check(CVodeSetUserData(mem_, &s_), "CVodeSetUserData");
  check(CVodeSetErrHandlerFn(mem_, &sundials::Common::silence_errors, nullptr),
        "CVodeSetErrHandlerFn");
  if (setup.atol.empty())
    check(CVodeSStolerances(mem_, p.rtol, p.atol), "CVodeSStolerances");
  else
    check(CVodeSVtolerances(mem_, p.rtol, s_.tolerance_vector(setup.atol)), "CVodeSVtolerances");
  check(CVodeSetMaxNumSteps(mem_, p.max_steps), "CVodeSetMaxNumSteps");
  if (p.max_step > 0) check(CVodeSetMaxStep(mem_, p.max_step), "CVodeSetMaxStep");
  // BDF with a dense Newton solver for stiff settings; Adams with fixed-point iteration
  // (no Jacobian) for the non-stiff default.
  if (bdf) {
    A_ = SUNDenseMatrix(setup.n, setup.n, s_.ctx);
    check_ptr(A_, "SUNDenseMatrix");
    LS_ = SUNLinSol_Dense(s_.y, A_, s_.ctx);
    check_ptr(LS_, "SUNLinSol_Dense");
    check(CVodeSetLinearSolver(mem_, LS_, A_), "CVodeSetLinearSolver");
  } else {
    NLS_ = SUNNonlinSol_FixedPoint(s_.y, 0, s_.ctx);
    check_ptr(NLS_, "SUNNonlinSol_FixedPoint");
    check(CVodeSetNonlinearSolver(mem_, NLS_), "CVodeSetNonlinearSolver");
  }
  if (setup.nroots > 0) {
    check(CVodeRootInit(mem_, setup.nroots, &sundials::Common::root), "CVodeRootInit");
    roots_.assign(setup.nroots, 0);
  }
}

}  // namespace

IntegratorPtr make_cvode_solver(const IntegratorSetup& setup) {
  return std::make_unique<CvodeSolver>(setup);
}

}  // namespace dobibs
