#include "dobibs/sim/arkode_solver.hpp"

#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <algorithm>
#include <cstdlib>
#include <vector>

namespace dobibs {

namespace {
std::string flag_name(int flag) {
  char* name = ERKStepGetReturnFlagName(flag);  // allocated by SUNDIALS
  std::string s = name ? name : "?";
  std::free(name);
  return s;
}
void check(int flag, const char* call) {
  if (flag < 0) throw CvodeError(std::string(call) + " failed: " + flag_name(flag), flag);
}
template <class T>
void check_ptr(T* p, const char* call) {
  if (!p) throw CvodeError(std::string(call) + " returned null", -1);
}
ARKODE_ERKTableID table(IntegratorParams::Method m) {
  switch (m) {
    case IntegratorParams::Method::kDormandPrince54: return ARKODE_DORMAND_PRINCE_7_4_5;
    case IntegratorParams::Method::kBogackiShampine32: return ARKODE_BOGACKI_SHAMPINE_4_2_3;
    default: throw CvodeError("ARKODE ERKStep: not an explicit Runge-Kutta method", -1);
  }
}
}  // namespace

struct ArkodeErkSolver::Impl {
  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr;
  N_Vector atol = nullptr;
  int n = 0;
  RhsFn f = nullptr;
  RootFn g = nullptr;
  void* user = nullptr;
  bool stepped = false;  // at least one advance since construction
  long restarts = 0;

  static int rhs(realtype t, N_Vector y, N_Vector ydot, void* self) {
    auto* s = static_cast<Impl*>(self);
    return s->f(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), s->user);
  }
  static int root(realtype t, N_Vector y, realtype* gout, void* self) {
    auto* s = static_cast<Impl*>(self);
    return s->g(t, N_VGetArrayPointer(y), gout, s->user);
  }
  ~Impl() {
    if (mem) ERKStepFree(&mem);
    if (y) N_VDestroy(y);
    if (atol) N_VDestroy(atol);
    if (ctx) SUNContext_Free(&ctx);
  }
};

ArkodeErkSolver::ArkodeErkSolver(int n, const IntegratorParams& p, RhsFn f, void* user,
                                 int nroots, RootFn g, std::span<const double> atol)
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
  s.mem = ERKStepCreate(&Impl::rhs, 0.0, s.y, s.ctx);
  check_ptr(s.mem, "ERKStepCreate");
  check(ERKStepSetTableNum(s.mem, table(p.method)), "ERKStepSetTableNum");
  check(ERKStepSetUserData(s.mem, &s), "ERKStepSetUserData");
  if (atol.empty()) {
    check(ERKStepSStolerances(s.mem, p.rtol, p.atol), "ERKStepSStolerances");
  } else {
    s.atol = N_VNew_Serial(n, s.ctx);
    check_ptr(s.atol, "N_VNew_Serial");
    std::copy(atol.begin(), atol.end(), N_VGetArrayPointer(s.atol));
    check(ERKStepSVtolerances(s.mem, p.rtol, s.atol), "ERKStepSVtolerances");
  }
  check(ERKStepSetMaxNumSteps(s.mem, p.max_steps), "ERKStepSetMaxNumSteps");
  if (p.max_step > 0) check(ERKStepSetMaxStep(s.mem, p.max_step), "ERKStepSetMaxStep");
  if (nroots > 0) {
    check(ERKStepRootInit(s.mem, nroots, &Impl::root), "ERKStepRootInit");
    // A root function that is identically zero for a while (an unused guard) is not an error.
    check(ERKStepSetNoInactiveRootWarn(s.mem), "ERKStepSetNoInactiveRootWarn");
    roots_.assign(nroots, 0);
  }
}

ArkodeErkSolver::~ArkodeErkSolver() = default;

void ArkodeErkSolver::reinit(double t, std::span<const double> y) {
  auto& s = *impl_;
  // Keep the step size the error controller chose last: after a held input changes the
  // solution is still smooth on the next interval, so a fresh h0 estimate (and its extra
  // right-hand-side evaluations and rejected steps) buys nothing.
  double h = 0.0;
  if (s.stepped) check(ERKStepGetCurrentStep(s.mem, &h), "ERKStepGetCurrentStep");
  std::copy(y.begin(), y.end(), N_VGetArrayPointer(s.y));
  check(ERKStepReset(s.mem, t, s.y), "ERKStepReset");
  check(ERKStepSetInitStep(s.mem, h), "ERKStepSetInitStep");  // 0: estimate
  s.restarts += 1;
  t_ = t;
}

Integrator::Outcome ArkodeErkSolver::advance(double tout, double tstop) {
  auto& s = *impl_;
  check(ERKStepSetStopTime(s.mem, tstop), "ERKStepSetStopTime");
  realtype t_reached = t_;
  const int flag = ERKStepEvolve(s.mem, tout, s.y, &t_reached, ARK_NORMAL);
  s.stepped = true;
  t_ = t_reached;
  switch (flag) {
    case ARK_SUCCESS: return Outcome::kReachedTout;
    case ARK_TSTOP_RETURN: return Outcome::kReachedStop;
    case ARK_ROOT_RETURN:
      check(ERKStepGetRootInfo(s.mem, roots_.data()), "ERKStepGetRootInfo");
      return Outcome::kRoot;
    default:
      failure_flag_ = flag;
      failure_message_ =
          "ARKODE ERKStep: " + flag_name(flag) + " at t = " + std::to_string(t_reached);
      return Outcome::kFailure;
  }
}

SolverStats ArkodeErkSolver::stats() const {
  // ERKStepReset keeps the counters, so they already cover the whole run.
  SolverStats st;
  long nfe = 0;
  check(ERKStepGetNumSteps(impl_->mem, &st.steps), "ERKStepGetNumSteps");
  check(ERKStepGetNumRhsEvals(impl_->mem, &nfe), "ERKStepGetNumRhsEvals");
  check(ERKStepGetNumErrTestFails(impl_->mem, &st.error_test_failures),
        "ERKStepGetNumErrTestFails");
  st.rhs_evals = nfe;
  st.restarts = impl_->restarts;
  return st;
}

}  // namespace dobibs
