// The SITL replica's run-time glue: the pipeline of sitl/pipeline.hpp with the
// law wrapped as its controller hook (sitl/authors_code.hpp), and jMAVSim's one-step latency
// between the output module and the plant. The simulator makes next_event_time() a solver stop,
// integrates to it, calls advance(t, truth) and restarts with rotor_commands().
#pragma once

#include <limits>
#include <memory>
#include <string>

#include "dobibs/sitl/authors_code.hpp"
#include "dobibs/sitl/pipeline.hpp"
#include "dobibs/sitl/procedure.hpp"

namespace dobibs::sitl {

/// The two histories' settings (docs/sitl-code-as-flown.md, docs/implementation-facts.md).
SitlReplicaParams sitl_preset_2019();
SitlReplicaParams sitl_preset_2020();

class SitlReplica {
 public:
  /// `law` is the paper's controller (gains as configured), `reference` the trajectory; the
  /// law's observer gain and model mass are needed for the d^ clamp.
  /// `hover_cascade`: PX4's cascade for the procedure (params.procedure; required when it is
  /// enabled, tick rate 1 / sim_step).
  /// `record_log`: keep the law's log of each loop (log()).
  SitlReplica(const SitlReplicaParams& params, std::uint64_t seed, std::unique_ptr<Controller> law,
              std::unique_ptr<Trajectory> reference, double k_df, double mass,
              std::unique_ptr<Controller> hover_cascade = nullptr, bool record_log = true);

  /// Switch-on at t0 from the truth: estimators at the truth, the law at its initial state,
  /// the rotors at the hover command.
  void init(double t0, const SensorTruth& truth);
  double next_event_time() const { return pipeline_->next_event_time(); }
  /// Process the pipeline's events at t; then the rotor commands for [t, next) are set.
  void advance(double t, const SensorTruth& truth);
  /// Rotor thrust commands [N] the plant integrates from the last advance on.
  const Vec4& rotor_commands() const { return applied_; }

  const ControlCommand& command() const { return command_; }
  std::span<const double> log() const { return law_.log(); }
  ControllerStatus status() const { return status_; }
  const SitlPipeline& pipeline() const { return *pipeline_; }
  const AuthorsCodeLaw& law() const { return law_; }
  /// What the law was fed at its last loop (LPE's p, v; the attitude filter's R, omega) and
  /// that loop's time (NaN before the first loop after switch-on).
  const Measurement& seen() const { return seen_; }
  double seen_time() const { return seen_t_; }

  /// The procedure (params.procedure): the run starts at init's t0 < 0 under PX4's cascade;
  /// switch-on is commanded at t = 0 and happens at the first controller loop at t >= 0
  /// (switch_on_time()); the law's reference runs on t - switch_on_time() from then on.
  bool procedure() const { return hover_ != nullptr; }
  bool switched_on() const { return switched_; }
  double switch_on_time() const { return t_switch_; }
  const Px4Hover* hover() const { return hover_.get(); }

 private:
  SitlControl control(double t, double dt, const SitlEstimate& est);

  SitlReplicaParams params_;
  AuthorsCodeLaw law_;
  std::unique_ptr<SitlPipeline> pipeline_;
  Vec4 applied_ = Vec4::Zero(), read_ = Vec4::Zero();
  ControlCommand command_;
  ControllerStatus status_ = ControllerStatus::kOk;
  std::unique_ptr<Px4Hover> hover_;  ///< the procedure's cascade, or null
  ReferenceSample hover_law_ref_;    ///< p_d the law sees in hover mode
  bool switched_ = true;
  double t_switch_ = 0.0;
  Measurement seen_{Vec3::Zero(), Vec3::Zero(), Mat3::Identity(), Vec3::Zero()};
  double seen_t_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace dobibs::sitl
