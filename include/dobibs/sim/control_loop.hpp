// The control loop: everything between the plant's true state and its inputs — sensors or
// estimators, the controller and its execution (continuous, sampled at a rate, or inside the
// SITL replica's pipeline), the output stage — with the discrete events it owns. The simulator
// integrates the plant (and the states the loop adds to the integrator) between events, detects
// roots, and asks the loop what happens next; it knows no execution mode. A new mode or a new
// SITL stage is a new loop (or a change inside one), made by make_control_loop.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "dobibs/core/channels.hpp"
#include "dobibs/core/plant.hpp"
#include "dobibs/core/scenario.hpp"
#include "dobibs/core/trace.hpp"
#include "dobibs/core/trajectory.hpp"
#include "dobibs/sim/simulator.hpp"

namespace dobibs {

/// kOk, or why the run ends (a recorded status with its reason).
struct LoopOutcome {
  RunStatus status = RunStatus::kOk;
  std::string reason;
  bool ok() const { return status == RunStatus::kOk; }
};

class ControlLoop {
 public:
  virtual ~ControlLoop() = default;

  /// States the loop adds to the integrator after the plant's (continuous mode: the
  /// controller's own states).
  virtual int integrated_size() const { return 0; }
  /// When the run starts (before 0 when the loop first flies a procedure) and from where.
  virtual double start_time() const { return 0.0; }
  virtual Vec3 start_position(const Vec3& configured) const { return configured; }
  /// Switch-on at t0: y holds the plant's initial state; the loop initialises itself and
  /// writes its integrated states after the plant's.
  virtual void start(double t0, std::span<double> y, const Vec3& wind) = 0;

  /// After each solver stop (not at the start): projects the loop's integrated states onto
  /// their admissible set (the law's integrator clamps).
  virtual void project(std::span<double> /*y*/) {}
  /// The next time at which the loop acts (+inf: never); a solver stop.
  virtual double next_event_time() const = 0;
  /// The loop's events due at t; y is the state at t after the plant's projection (the loop
  /// projects its own integrated states). Not ok: the run ends with that status at t.
  virtual LoopOutcome on_events(double t, std::span<double> y, const Vec3& wind) = 0;
  /// y' between events under the held wind; false when the controller's input is not finite
  /// (the solver step fails).
  virtual bool derivative(double t, std::span<const double> y, const Vec3& wind,
                          std::span<double> y_dot) = 0;
  /// Why derivative() returned false when the run cannot go on (the law failed: a retry with
  /// a smaller step would not help); ok when it was a recoverable failure.
  virtual LoopOutcome failure() const { return {}; }

  /// Root functions the loop adds (> 0 while the run may go on) and what ends the run when
  /// one reaches zero.
  virtual int root_count() const { return 0; }
  virtual void roots(std::span<const double> /*y*/, std::span<double> /*g*/) const {}
  virtual LoopOutcome root_outcome() const { return {RunStatus::kControllerGuard, ""}; }

  /// The reference at t (what the trace and the metrics compare against).
  virtual const ReferenceSample& reference(double t) = 0;
  /// Times at which the reference is not smooth (solver stops).
  virtual std::vector<double> breakpoints() const = 0;
  /// The loop's part of an output sample at t with state y: the command, the controller's
  /// log (when the loop was made with logging on) and the plant's outputs.
  virtual void sample(double t, std::span<const double> y, const Vec3& wind, TraceSample& s) = 0;

  /// Controller evaluations at its own rate so far (0 in continuous mode).
  virtual long controller_ticks() const = 0;
  /// The channels of the log that sample() writes (the controller's declaration).
  virtual const std::vector<Channel>& log_channels() const = 0;
  /// The loop's own channels that sample() writes into TraceSample::loop_log (what the
  /// controller saw, an estimator's internals); loop_channels(scenario) lists the same.
  virtual const std::vector<Channel>& loop_channels() const {
    static const std::vector<Channel> none;
    return none;
  }
};

struct LoopOptions {
  /// Build the controller's log at each evaluation (a trace records it); off, the law is
  /// evaluated without one.
  bool record_log = true;
  /// Builds the law the loop flies (empty: the registry's, make_controller). The SITL
  /// procedure's PX4 cascade is always the registry's.
  ControllerFactory make_controller;
};

/// The channels make_control_loop(sc, ...)'s loop writes into TraceSample::loop_log (the trace
/// writer's /loop/ datasets), without building the loop.
std::vector<Channel> loop_channels(const Scenario& sc);

/// The loop a scenario asks for: the SITL replica when `sitl` is on, else the controller's
/// mode (continuous or sampled). `plant` outlives the loop.
std::unique_ptr<ControlLoop> make_control_loop(const Scenario& sc, const Plant& plant,
                                               const LoopOptions& options);

}  // namespace dobibs
