#include "dobibs/sitl/pipeline.hpp"

#include <cmath>
#include <limits>
#include <utility>

namespace dobibs::sitl {

namespace {
constexpr double kTimeEps = 1e-9;  // s: events closer than this are simultaneous
}

SitlPipeline::SitlPipeline(const SitlPipelineParams& params, std::uint64_t seed,
                           SitlController controller)
    : params_(params),
      controller_(std::move(controller)),
      sensors_(params.sensors, derive_seed(seed, "sitl_sensors")),
      gps_driver_(params.gps_driver),
      lpe_(params.lpe),
      att_(params.attitude),
      output_clock_(params.output_clock, derive_seed(seed, "sitl_output_clock")),
      sim_clock_(params.sim_step, params.sim_step_jitter, derive_seed(seed, "sitl_sim_step")),
      seed_(seed),
      lpe_sub_(params.lpe_interval),
      ctrl_sub_(params.controller_interval),
      lpe_dt_(params.sim_step),
      ctrl_dt_(params.controller_interval),
      plant_mixer_(params.arm_length, params.max_reaction_torque / params.max_rotor_thrust) {
  // The 4w mixer's linear part on the plant: unit roll / pitch / yaw input -> rotor commands
  // -> body torque (diagonal element).
  const auto& rotors = mixer_.rotors();
  for (int j = 0; j < 3; ++j) {
    Vec4 f;
    for (int i = 0; i < 4; ++i) {
      const MixerRotor& r = rotors[static_cast<std::size_t>(i)];
      const double c = j == 0 ? r.roll_scale : j == 1 ? r.pitch_scale : r.yaw_scale;
      f[kPlantRotorOfMixerOutput[static_cast<std::size_t>(i)]] = params.max_rotor_thrust * c;
    }
    unit_torque_[j] = plant_mixer_.wrench(f)[j + 1];
  }
}

void SitlPipeline::set_step_controller(StepController c) {
  step_controller_ = std::move(c);
  step_rotors_ = Vec4::Constant(params_.hover_thrust / 4.0);
}

void SitlPipeline::init(double t0, const SensorTruth& truth) {
  sim_clock_ = FixedRateClock(params_.sim_step, params_.sim_step_jitter,
                              derive_seed(seed_, "sitl_sim_step"), t0);
  last_step_ = t0 - params_.sim_step;  // the first step's dt is sim_step
  gps_driver_ = GpsDriverHold(params_.gps_driver, t0);
  output_clock_ = JitteredClock(params_.output_clock, derive_seed(seed_, "sitl_output_clock"), t0);
  lpe_.init(t0, truth.p_N, truth.v_N);
  gps_age_ = gps_fusion_t_ = std::numeric_limits<double>::quiet_NaN();
  const Vec3 f = truth.R_NB.transpose() * (truth.a_N - params_.sensors.gravity * kN3);
  att_.init(truth.R_NB, truth.omega_B, f);
  // LPE's baro origin: the ground's altitude, so that baro - origin = -p_z (the flight starts
  // from a hover that PX4 reached from the ground at p_z = 0).
  baro_origin_ = params_.sensors.origin_alt;
  estimate_ = {t0, truth.p_N, truth.v_N, truth.R_NB, truth.omega_B};
  control_ = {params_.hover_thrust, Vec3::Zero()};
  output_periods_ = {};
  last_output_tick_ = std::numeric_limits<double>::quiet_NaN();  // the first tick has no period
  output_tick();
}

double SitlPipeline::next_event_time() const {
  return std::min(sim_clock_.next_event_time(), output_clock_.next_event_time());
}

void SitlPipeline::advance(double t, const SensorTruth& truth) {
  if (t + kTimeEps >= sim_clock_.next_event_time()) {
    sim_clock_.advance();
    simulator_step(t, truth);
  }
  if (t + kTimeEps >= output_clock_.next_event_time()) {
    const double tick = output_clock_.advance();
    if (std::isfinite(last_output_tick_)) {
      const double period = tick - last_output_tick_;
      output_periods_.n += 1;
      output_periods_.sum += period;
      output_periods_.sum_sq += period * period;
    }
    last_output_tick_ = tick;
    output_tick();
  }
}

void SitlPipeline::simulator_step(double t, const SensorTruth& truth) {
  sensors_.step(t, truth);
  // PX4's gpssim thread: wakes every `sleep`, publishes what it read at its previous wake-up.
  if (t + kTimeEps >= gps_driver_.next_event_time()) {
    if (auto published = gps_driver_.wake(t, sensors_.gps())) gps_pending_ = published;
  }
  const ImuMessage imu = sensors_.imu(truth);
  // attitude_estimator_q runs on every sensor_combined message, with the measured step when
  // the step jitters (exactly sim_step otherwise).
  const double dt = params_.sim_step_jitter > 0.0 ? t - last_step_ : params_.sim_step;
  last_step_ = t;
  att_.update(dt, imu.gyro_B, imu.accel_B, imu.mag_B);
  if (lpe_sub_.on_publication(t)) lpe_step(t, imu, truth);
  if (step_controller_) {
    SitlEstimate e = estimate_;
    if (!params_.estimator_truth) {
      e.R = att_.rotation();
      e.omega = att_.rates();
    }
    step_rotors_ = step_controller_(t, e);
  }
}

void SitlPipeline::lpe_step(double t, const ImuMessage& imu, const SensorTruth& truth) {
  const double dt = lpe_dt_.tick(t);
  if (params_.estimator_truth) {
    gps_pending_.reset();
    estimate_ = {t, truth.p_N, truth.v_N, truth.R_NB, truth.omega_B};
  } else {
    lpe_filter_step(t, dt, imu);
  }
  if (ctrl_sub_.on_publication(t)) {
    const double dt_c = ctrl_dt_.tick(t);
    control_ = controller_(t, dt_c, estimate_);
    ++controller_calls_;
  }
}

void SitlPipeline::lpe_filter_step(double t, double dt, const ImuMessage& imu) {
  const Mat3 R_hat = att_.rotation();
  const double h = imu.baro_alt - baro_origin_;
  LpeGps gps;
  const LpeGps* gps_ptr = nullptr;
  if (gps_pending_) {
    gps_age_ = t - gps_pending_->time;
    gps = {sensors_.message_position(*gps_pending_),
           JmavsimSensors::message_velocity(*gps_pending_), gps_age_};
    gps_ptr = &gps;
    gps_fusion_t_ = t;
    gps_pending_.reset();
  }
  lpe_.update(t, dt, R_hat, imu.accel_B, att_.rates(), &h, gps_ptr);
  att_.set_velocity(t, lpe_.velocity());
  estimate_ = {t, lpe_.position(), lpe_.velocity(), att_.rotation(), att_.rates()};
}

void SitlPipeline::output_tick() {
  using P = SitlPipelineParams;
  const double f_max = params_.max_rotor_thrust;
  if (step_controller_) {
    rotor_thrusts_ = step_rotors_;
    mixer_outputs_ = rotor_thrusts_ / f_max;
    return;
  }
  if (params_.output_stage == P::OutputStage::kIdeal) {
    // The law's physical command, scaled to the allocation's units, unclamped.
    const Vec3 tau = control_.torque.value_or(
        params_.output.inertia.cwiseProduct(control_.omega_dot.value_or(Vec3::Zero())));
    const Vec3 n = tau.cwiseQuotient(unit_torque_);
    mixer_input_ = {n.x(), n.y(), n.z(), control_.u / (4.0 * f_max)};
  } else {
    // J omega_dot, or the torque of a law that commands torque only, as the normalised torque.
    const Vec3 tau = control_.omega_dot ? params_.output.inertia.cwiseProduct(*control_.omega_dot)
                                        : control_.torque.value_or(Vec3::Zero());
    mixer_input_ = output_path_torque(params_.output, control_.u, tau, control_.torque_extra,
                                      control_.thrust_normalised);
  }
  if (params_.allocation == P::Allocation::kIdeal) {
    const Vec3 tau =
        unit_torque_.cwiseProduct(Vec3(mixer_input_.roll, mixer_input_.pitch, mixer_input_.yaw));
    const Vec4 f = plant_mixer_.allocate(4.0 * f_max * mixer_input_.thrust, tau);
    rotor_thrusts_ = f.cwiseMax(0.0).cwiseMin(f_max);
    mixer_outputs_ = rotor_thrusts_ / f_max;
  } else {
    mixer_outputs_ = mixer_.mix(mixer_input_);
    rotor_thrusts_ = plant_rotor_thrusts(mixer_outputs_, f_max);
  }
}

}  // namespace dobibs::sitl
