#include "dobibs/sim/cvode_solver.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>
#include <sunnonlinsol/sunnonlinsol_newton.h>

#include <vector>

namespace dobibs {

namespace {
void check(int flag, const char* call) {
  if (flag < 0) throw CvodeError(std::string(call) + " failed: " + CVodeGetReturnFlagName(flag), flag);
}
template <class T>
void check_ptr(T* p, const char* call) {
  if (!p) throw CvodeError(std::string(call) + " returned null", -1);
}
}  // namespace

struct CvodeSolver::Impl {
  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr;
  N_Vector atol = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  SUNNonlinearSolver NLS = nullptr;
  int n = 0;
  bool newton = false;
  RhsFn f = nullptr;
  RootFn g = nullptr;
  void* user = nullptr;
  SolverStats done;  // statistics of the segments before the last restart

  static int rhs(realtype t, N_Vector y, N_Vector ydot, void* self) {
    auto* s = static_cast<Impl*>(self);
    return s->f(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), s->user);
  }
  static int root(realtype t, N_Vector y, realtype* gout, void* self) {
    auto* s = static_cast<Impl*>(self);
    return s->g(t, N_VGetArrayPointer(y), gout, s->user);
  }
  SolverStats segment() const {
    SolverStats s;
    CVodeGetNumSteps(mem, &s.steps);
    CVodeGetNumRhsEvals(mem, &s.rhs_evals);
    CVodeGetNumErrTestFails(mem, &s.error_test_failures);
    CVodeGetNumNonlinSolvConvFails(mem, &s.nonlinear_convergence_failures);
    CVodeGetNumNonlinSolvIters(mem, &s.nonlinear_iterations);
    if (newton) {
      long nje = 0, nfels = 0;
      CVodeGetNumJacEvals(mem, &nje);
      CVodeGetNumLinRhsEvals(mem, &nfels);
      s.jacobian_evals = nje;
      s.rhs_evals += nfels;  // difference-quotient Jacobian evaluations of f
    }
    return s;
  }
  ~Impl() {
    if (mem) CVodeFree(&mem);
    if (NLS) SUNNonlinSolFree(NLS);
    if (LS) SUNLinSolFree(LS);
    if (A) SUNMatDestroy(A);
    if (y) N_VDestroy(y);
    if (atol) N_VDestroy(atol);
    if (ctx) SUNContext_Free(&ctx);
  }
};

CvodeSolver::CvodeSolver(int n, const IntegratorParams& p, RhsFn f, void* user, int nroots,
                         RootFn g, std::span<const double> atol)
    : impl_(std::make_unique<Impl>()) {
  auto& s = *impl_;
  s.n = n;
  s.f = f;
  s.g = g;
  s.user = user;
  check(SUNContext_Create(nullptr, &s.ctx), "SUNContext_Create");
  s.y = N_VNew_Serial(n, s.ctx);
  check_ptr(s.y, "N_VNew_Serial");
  N_VConst(0.0, s.y);
  y_ = {N_VGetArrayPointer(s.y), static_cast<size_t>(n)};
  const bool bdf = p.method == IntegratorParams::Method::kBdf;
  s.mem = CVodeCreate(bdf ? CV_BDF : CV_ADAMS, s.ctx);
  check_ptr(s.mem, "CVodeCreate");
  check(CVodeInit(s.mem, &Impl::rhs, 0.0, s.y), "CVodeInit");
  check(CVodeSetUserData(s.mem, &s), "CVodeSetUserData");
  if (atol.empty()) {
    check(CVodeSStolerances(s.mem, p.rtol, p.atol), "CVodeSStolerances");
  } else {
    s.atol = N_VNew_Serial(n, s.ctx);
    check_ptr(s.atol, "N_VNew_Serial");
    std::copy(atol.begin(), atol.end(), N_VGetArrayPointer(s.atol));
    check(CVodeSVtolerances(s.mem, p.rtol, s.atol), "CVodeSVtolerances");
  }
  check(CVodeSetMaxNumSteps(s.mem, p.max_steps), "CVodeSetMaxNumSteps");
  if (p.max_step > 0) check(CVodeSetMaxStep(s.mem, p.max_step), "CVodeSetMaxStep");
  // BDF with a dense Newton solver for stiff settings; Adams with fixed-point iteration
  // (no Jacobian) for the non-stiff default.
  s.newton = bdf;
  if (bdf) {
    s.A = SUNDenseMatrix(n, n, s.ctx);
    check_ptr(s.A, "SUNDenseMatrix");
    s.LS = SUNLinSol_Dense(s.y, s.A, s.ctx);
    check_ptr(s.LS, "SUNLinSol_Dense");
    check(CVodeSetLinearSolver(s.mem, s.LS, s.A), "CVodeSetLinearSolver");
  } else {
    s.NLS = SUNNonlinSol_FixedPoint(s.y, 0, s.ctx);
    check_ptr(s.NLS, "SUNNonlinSol_FixedPoint");
    check(CVodeSetNonlinearSolver(s.mem, s.NLS), "CVodeSetNonlinearSolver");
  }
  if (nroots > 0) {
    check(CVodeRootInit(s.mem, nroots, &Impl::root), "CVodeRootInit");
    roots_.assign(nroots, 0);
  }
}

CvodeSolver::~CvodeSolver() = default;

void CvodeSolver::reinit(double t, std::span<const double> y) {
  auto& s = *impl_;
  s.done.add(s.segment());
  s.done.restarts += 1;
  std::copy(y.begin(), y.end(), N_VGetArrayPointer(s.y));
  check(CVodeReInit(s.mem, t, s.y), "CVodeReInit");
  t_ = t;
}

CvodeSolver::Outcome CvodeSolver::advance(double tout, double tstop) {
  auto& s = *impl_;
  check(CVodeSetStopTime(s.mem, tstop), "CVodeSetStopTime");
  realtype t_reached = t_;
  const int flag = CVode(s.mem, tout, s.y, &t_reached, CV_NORMAL);
  t_ = t_reached;
  switch (flag) {
    case CV_SUCCESS: return Outcome::kReachedTout;
    case CV_TSTOP_RETURN: return Outcome::kReachedStop;
    case CV_ROOT_RETURN:
      check(CVodeGetRootInfo(s.mem, roots_.data()), "CVodeGetRootInfo");
      return Outcome::kRoot;
    default:
      failure_flag_ = flag;
      failure_message_ = std::string("CVODE: ") + CVodeGetReturnFlagName(flag) + " at t = " +
                         std::to_string(t_reached);
      return Outcome::kFailure;
  }
}

SolverStats CvodeSolver::stats() const {
  SolverStats s = impl_->done;
  s.add(impl_->segment());
  return s;
}

}  // namespace dobibs
