// The simulator's side of the SITL replica: one event source and the per-rotor
// input. The simulator makes next_event_time() a stop, integrates to it, calls advance() with
// its state and restarts with rotor_commands() held until the next stop.
#pragma once

#include <memory>
#include <string>

#include "dobibs/core/controller.hpp"
#include "dobibs/core/plant.hpp"
#include "dobibs/core/scenario.hpp"
#include "dobibs/sitl/replica.hpp"

namespace dobibs {

class SitlHook {
 public:
  /// Null when the scenario's `sitl` section is off.
  static std::unique_ptr<SitlHook> make(const Scenario& sc);
  explicit SitlHook(const Scenario& sc);

  /// Switch-on at t0 from the plant state y (with wind w for the acceleration).
  void init(double t0, const Plant& plant, const double* y, const Vec3& wind);
  double next_event_time() const { return replica_->next_event_time(); }
  /// The pipeline's events at t; the law's first non-ok status, if any.
  ControllerStatus advance(double t, const Plant& plant, const double* y, const Vec3& wind);
  const Vec4& rotor_commands() const { return replica_->rotor_commands(); }
  const ControlCommand& command() const { return replica_->command(); }
  const ControllerLog& log() const { return replica_->log(); }
  long controller_calls() const { return replica_->pipeline().controller_calls(); }

  /// The procedure (sitl.procedure): the run starts at start_time() = -hover_duration from
  /// start_position(); before switch-on the trace's reference is PX4's hover point, after it
  /// the scenario's trajectory at t - switch_on_time() (reference()).
  bool procedure() const { return replica_->procedure(); }
  double start_time() const;
  Vec3 start_position(const Vec3& scenario_initial) const;
  /// The reference sample of the trace and the metrics at t, given the trajectory.
  ReferenceSample reference(double t, const Trajectory& traj) const;
  /// Changes once, at switch-on (a cached reference must be re-evaluated then).
  bool switched_on() const { return replica_->switched_on(); }

 private:
  /// p, v, a_N (the plant derivative at t under the held rotor commands), R_NB, omega_B.
  sitl::SensorTruth truth(const Plant& plant, const double* y, const Vec3& wind) const;

  std::unique_ptr<sitl::SitlReplica> replica_;
  bool flown_ = false;
  sitl::ProcedureParams procedure_;
};

}  // namespace dobibs
