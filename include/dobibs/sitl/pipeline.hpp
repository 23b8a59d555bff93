// The SITL replica's pipeline between the true state and the rotors, as one event-driven unit:
// jMAVSim sensor messages every simulator step -> attitude filter on every IMU message -> LPE on
// the first IMU message after its interval (GPS through the gpssim hold, baro every loop) ->
// the controller on the first LPE publication after its interval (measured dt) -> the output
// module on its own (optionally jittered) clock: normalisation, clamps, PX4 "4w" mixer -> held
// per-rotor thrust commands in the plant's rotor order. Pure: no wall clock, no globals;
// deterministic given the seed. The controller is one std::function hook, so any control law
// can be adapted to it.
#pragma once

#include <functional>
#include <limits>
#include <optional>

#include "dobibs/core/plant.hpp"
#include "dobibs/sitl/attitude_q.hpp"
#include "dobibs/sitl/jmavsim_sensors.hpp"
#include "dobibs/sitl/lpe.hpp"
#include "dobibs/sitl/output_path.hpp"
#include "dobibs/sitl/params.hpp"
#include "dobibs/sitl/timing.hpp"

namespace dobibs::sitl {

/// What the controller sees: the estimators' outputs.
struct SitlEstimate {
  double t = 0.0;
  Vec3 p = Vec3::Zero();      ///< LPE position, 5 Hz low-passed (N) [m]
  Vec3 v = Vec3::Zero();      ///< LPE velocity, low-passed (N) [m/s]
  Mat3 R = Mat3::Identity();  ///< attitude estimate R_NB
  Vec3 omega = Vec3::Zero();  ///< published rates: filtered gyro + bias (B) [rad/s]
};

/// The controller's output in the authors' terms: thrust u [N] and the body angular
/// acceleration omega_dot [rad/s^2] that is sent as J_i omega_dot_i. A law that commands torque
/// only leaves omega_dot empty: its torque takes the place of J omega_dot.
struct SitlControl {
  SitlControl(double u_ = 15.7, std::optional<Vec3> omega_dot_ = Vec3::Zero())
      : u(u_), omega_dot(omega_dot_) {}
  double u = 15.7;
  std::optional<Vec3> omega_dot = Vec3::Zero();
  std::optional<double>
      thrust_normalised;             ///< replaces the thrust normalisation (before its clamp)
  Vec3 torque_extra = Vec3::Zero();  ///< normalised torque added to J omega_dot before clamps
  std::optional<Vec3> torque;        ///< the law's physical torque [N m]
};

/// The hook: (time, measured dt since its previous call, estimate) -> control.
using SitlController = std::function<SitlControl(double t, double dt, const SitlEstimate&)>;

class SitlPipeline {
 public:
  SitlPipeline(const SitlPipelineParams& params, std::uint64_t seed, SitlController controller);

  /// A flight controller of its own ticked on every simulator step after the estimators (and
  /// the controller hook) on the latest estimate (LPE's p, v; the attitude filter's R, omega),
  /// returning rotor thrusts [N, plant order] that the output module sends instead of the
  /// output path's: PX4's cascade before switch-on (sitl/procedure.hpp). Empty = none.
  using StepController = std::function<Vec4(double t, const SitlEstimate&)>;
  /// Set before init() (its rotors start at hover_thrust / 4) or clear (switch-on).
  void set_step_controller(StepController c);

  /// Initialise at t0 from the truth (estimators start at the true state, as after PX4's
  /// own take-off and hover) and hold the hover command.
  void init(double t0, const SensorTruth& truth);
  /// The next time at which something happens (a simulator step or an output tick).
  double next_event_time() const;
  /// The time of the next jMAVSim step.
  double next_step_time() const { return sim_clock_.next_event_time(); }
  /// Process every event due at t (t = next_event_time()), reading the truth at t.
  void advance(double t, const SensorTruth& truth);

  /// Held per-rotor thrust commands [N], plant rotor order (plant.hpp).
  const Vec4& rotor_thrusts() const { return rotor_thrusts_; }
  /// The mixer inputs and outputs of the last output tick.
  const MixerInput& mixer_input() const { return mixer_input_; }
  const Vec4& mixer_outputs() const { return mixer_outputs_; }
  const SitlEstimate& estimate() const { return estimate_; }
  const LocalPositionEstimator& lpe() const { return lpe_; }
  const AttitudeEstimatorQ& attitude() const { return att_; }
  int controller_calls() const { return controller_calls_; }
  /// Age [s] of the last GPS sample LPE fused, at its fusion (fusion time - the time jMAVSim
  /// sampled it), and when that fusion was; NaN before the first.
  double gps_age_at_fusion() const { return gps_age_; }
  double gps_fusion_time() const { return gps_fusion_t_; }
  /// Output-module periods seen so far: count, sum and sum of squares [s, s^2].
  struct PeriodStats {
    long n = 0;
    double sum = 0.0, sum_sq = 0.0;
  };
  const PeriodStats& output_periods() const { return output_periods_; }
  /// Roll, pitch, yaw torque [N m] the plant receives per unit of normalised input through
  /// the 4w mixer (its diagonal, without saturation).
  Vec3 mixer_unit_torque() const { return unit_torque_; }

 private:
  void simulator_step(double t, const SensorTruth& truth);
  void lpe_step(double t, const ImuMessage& imu, const SensorTruth& truth);
  void lpe_filter_step(double t, double dt, const ImuMessage& imu);
  void output_tick();

  SitlPipelineParams params_;
  SitlController controller_;
  JmavsimSensors sensors_;
  GpsDriverHold gps_driver_;
  LocalPositionEstimator lpe_;
  AttitudeEstimatorQ att_;
  Px4MultirotorMixer mixer_;
  JitteredClock output_clock_;
  FixedRateClock sim_clock_;
  std::uint64_t seed_;
  IntervalSubscription lpe_sub_, ctrl_sub_;
  MeasuredDt lpe_dt_, ctrl_dt_;
  double last_step_ = 0.0;
  double baro_origin_ = 0.0;
  std::optional<GpsMessage> gps_pending_;  ///< published by gpssim, not yet read by LPE
  SitlEstimate estimate_;
  SitlControl control_;
  MixerInput mixer_input_;
  Vec4 mixer_outputs_ = Vec4::Zero();
  Vec4 rotor_thrusts_ = Vec4::Zero();
  Mixer plant_mixer_;
  Vec3 unit_torque_ = Vec3::Zero();
  int controller_calls_ = 0;
  double gps_age_ = std::numeric_limits<double>::quiet_NaN();
  double gps_fusion_t_ = std::numeric_limits<double>::quiet_NaN();
  StepController step_controller_;
  Vec4 step_rotors_ = Vec4::Zero();
  PeriodStats output_periods_;
  double last_output_tick_ = 0.0;
};

}  // namespace dobibs::sitl
