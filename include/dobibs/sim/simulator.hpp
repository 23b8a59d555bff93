// One closed-loop run: the plant (and, in continuous mode, the controller's states) under the
// integrator (ARKODE dp54 by default, CVODE, or RK4), with every known discontinuity (controller
// ticks, wind steps, sensor samples, trajectory breakpoints) a stop time followed by a restart. A
// run is a pure function of its Scenario.
#pragma once

#include <atomic>
#include <string>

#include "dobibs/core/metrics.hpp"
#include "dobibs/core/scenario.hpp"
#include "dobibs/core/trace.hpp"
#include "dobibs/sim/integrator.hpp"

namespace dobibs {

enum class RunStatus {
  kOk,
  kSolverFailure,    ///< the integrator could not continue
  kNonFinite,        ///< NaN or infinity in the state or the controller
  kControllerGuard,  ///< a run guard the controller declares tripped (backstepping: u <= u_min)
  kTiltLimit,        ///< angle between b3 and n3 beyond limits.max_tilt
  kGround,           ///< vehicle below limits.ground_z
  kDiverged,         ///< ||p - p_d|| beyond limits.max_position_error
  kInterrupted,      ///< cancelled from outside (signal)
  kControllerError,  ///< the law failed (a plug-in's error or an output the host refuses)
};
const char* to_string(RunStatus s);

struct RunResult {
  RunStatus status = RunStatus::kOk;
  std::string reason;  ///< human-readable; empty when ok
  double t_end = 0.0;  ///< time reached [s]
  SolverStats stats;
  RunMetrics metrics;
  long controller_ticks = 0;
  std::vector<Channel> controller_channels;  ///< what TraceSample::log holds, in order
  bool ok() const { return status == RunStatus::kOk; }
};

/// Run one scenario. Each output sample goes to `sink` (may be null). `cancel` (null: the
/// process's interrupt flag, core/interrupt.hpp) is polled at every stop time, every output
/// sample and every right-hand-side evaluation; once set, the run ends with kInterrupted.
/// `factory`, when set, builds the law in place of the registry (controller.type is then only
/// a label: the scenario's other controller keys are passed to the factory as they are).
RunResult simulate(const Scenario& scenario, SampleSink* sink = nullptr,
                   const std::atomic<bool>* cancel = nullptr,
                   const ControllerFactory& factory = {});

}  // namespace dobibs
