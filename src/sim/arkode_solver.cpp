// SUNDIALS ARKODE ERKStep (explicit Runge-Kutta, embedded error estimate, Hermite dense output)
// behind the Integrator interface; RAII, every call checked. A one-step method needs no
// history, so a restart after a held input changes costs one right-hand-side evaluation and
// starts from the last step size the controller chose instead of a fresh estimate.
#include <arkode/arkode_erkstep.h>

#include <cstdlib>

#include "solvers.hpp"
#include "sundials_common.hpp"

namespace dobibs {

namespace {

std::string flag_name(int flag) {
  char* name = ERKStepGetReturnFlagName(flag);  // allocated by SUNDIALS
  std::string s = name ? name : "?";
  std::free(name);
  return s;
}
void check(int flag, const char* call) { sundials::check(flag, call, &flag_name); }
using sundials::check_ptr;

constexpr int kInterpolantDegree = 3;

ARKODE_ERKTableID table(IntegratorParams::Method m) {
  switch (m) {
    case IntegratorParams::Method::kDormandPrince54:
      return ARKODE_DORMAND_PRINCE_7_4_5;
    case IntegratorParams::Method::kBogackiShampine32:
      return ARKODE_BOGACKI_SHAMPINE_4_2_3;
    default:
      throw CvodeError("ARKODE ERKStep: not an explicit Runge-Kutta method", -1);
  }
}

class ArkodeErkSolver final : public Integrator {
 public:
  explicit ArkodeErkSolver(const IntegratorSetup& setup);
  ~ArkodeErkSolver() override {
    if (mem_) ERKStepFree(&mem_);
  }

  void reinit(double t, std::span<const double> y) override {
    // Keep the step size the error controller chose last: after a held input changes the
    // solution is still smooth on the next interval, so a fresh h0 estimate (and its extra
    // right-hand-side evaluations and rejected steps) buys nothing.
    double h = 0.0;
    if (stepped_) check(ERKStepGetCurrentStep(mem_, &h), "ERKStepGetCurrentStep");
    std::copy(y.begin(), y.end(), y_.begin());
    check(ERKStepReset(mem_, t, s_.y), "ERKStepReset");
    check(ERKStepSetInitStep(mem_, h), "ERKStepSetInitStep");  // 0: estimate
    restarts_ += 1;
    t_ = t;
  }
  Outcome advance(double tout, double tstop) override {
    check(ERKStepSetStopTime(mem_, tstop), "ERKStepSetStopTime");
    const int flag = ERKStepEvolve(mem_, tout, s_.y, &t_, ARK_NORMAL);
    stepped_ = true;
    return sundials::outcome<ARK_SUCCESS, ARK_TSTOP_RETURN, ARK_ROOT_RETURN>(
        flag, [&] { check(ERKStepGetRootInfo(mem_, roots_.data()), "ERKStepGetRootInfo"); },
        "ARKODE ERKStep", &flag_name, t_, failure_flag_, failure_message_);
  }
  SolverStats stats() const override {
    // ERKStepReset keeps the counters, so they already cover the whole run.
    SolverStats st;
    long nfe = 0;
    check(ERKStepGetNumSteps(mem_, &st.steps), "ERKStepGetNumSteps");
    check(ERKStepGetNumRhsEvals(mem_, &nfe), "ERKStepGetNumRhsEvals");
    check(ERKStepGetNumErrTestFails(mem_, &st.error_test_failures), "ERKStepGetNumErrTestFails");
    st.rhs_evals = nfe;
    st.restarts = restarts_;
    return st;
  }

 private:
  sundials::Common s_;  // declared first: destroyed after the package memory below
  void* mem_ = nullptr;
  bool stepped_ = false;  // at least one advance since construction
  long restarts_ = 0;
};

ArkodeErkSolver::ArkodeErkSolver(const IntegratorSetup& setup)
    : s_(setup.n, setup.f, setup.g, setup.user, &flag_name) {
  const IntegratorParams& p = setup.params;
  y_ = s_.state();
  mem_ = ERKStepCreate(&sundials::Common::rhs, 0.0, s_.y, s_.ctx);
  check_ptr(mem_, "ERKStepCreate");
  check(ERKStepSetTableNum(mem_, table(p.method)), "ERKStepSetTableNum");
  check(ERKStepSetUserData(mem_, &s_), "ERKStepSetUserData");
  check(ERKStepSetErrHandlerFn(mem_, &sundials::Common::silence_errors, nullptr),
        "ERKStepSetErrHandlerFn");
  if (setup.atol.empty())
    check(ERKStepSStolerances(mem_, p.rtol, p.atol), "ERKStepSStolerances");
  else
    check(ERKStepSVtolerances(mem_, p.rtol, s_.tolerance_vector(setup.atol)),
          "ERKStepSVtolerances");
  // Cubic Hermite dense output (y and f at both ends of the step): ARKODE's default degree 5
  // for Dormand-Prince costs extra right-hand-side evaluations at every output sample and at
  // every stop time (ARKODE interpolates to tstop), and buys nothing here: over a <= 4 ms step
  // the cubic's O(h^4) error is far below the tolerances (docs/integrator-study.md).
  check(ERKStepSetInterpolantDegree(mem_, kInterpolantDegree), "ERKStepSetInterpolantDegree");
  check(ERKStepSetMaxNumSteps(mem_, p.max_steps), "ERKStepSetMaxNumSteps");
  if (p.max_step > 0) check(ERKStepSetMaxStep(mem_, p.max_step), "ERKStepSetMaxStep");
  if (setup.nroots > 0) {
    check(ERKStepRootInit(mem_, setup.nroots, &sundials::Common::root), "ERKStepRootInit");
    // A root function that is identically zero for a while (an unused guard) is not an error.
    check(ERKStepSetNoInactiveRootWarn(mem_), "ERKStepSetNoInactiveRootWarn");
    roots_.assign(setup.nroots, 0);
  }
}

}  // namespace

IntegratorPtr make_erk_solver(const IntegratorSetup& setup) {
  return std::make_unique<ArkodeErkSolver>(setup);
}

}  // namespace dobibs
