#include "dobibs/sitl/pipeline.hpp"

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
      seed_(seed),
      lpe_sub_(params.lpe_interval),
      ctrl_sub_(params.controller_interval),
      lpe_dt_(params.sim_step),
      ctrl_dt_(params.controller_interval) {}

void SitlPipeline::init(double t0, const SensorTruth& truth) {
  next_step_ = t0;
  gps_driver_ = GpsDriverHold(params_.gps_driver, t0);
  output_clock_ = JitteredClock(params_.output_clock, derive_seed(seed_, "sitl_output_clock"), t0);
  lpe_.init(t0, truth.p_N, truth.v_N);
  const Vec3 f = truth.R_NB.transpose() * (truth.a_N - params_.sensors.gravity * kN3);
  att_.init(truth.R_NB, truth.omega_B, f);
  // LPE's baro origin: the ground's altitude, so that baro - origin = -p_z (the flight starts
  // from a hover that PX4 reached from the ground at p_z = 0).
  baro_origin_ = params_.sensors.origin_alt;
  estimate_ = {t0, truth.p_N, truth.v_N, truth.R_NB, truth.omega_B};
  control_ = {params_.hover_thrust, Vec3::Zero()};
  output_tick();
}

double SitlPipeline::next_event_time() const {
  return std::min(next_step_, output_clock_.next_event_time());
}

void SitlPipeline::advance(double t, const SensorTruth& truth) {
  if (t + kTimeEps >= next_step_) {
    simulator_step(t, truth);
    next_step_ += params_.sim_step;
  }
  if (t + kTimeEps >= output_clock_.next_event_time()) {
    output_clock_.advance();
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
  // attitude_estimator_q runs on every sensor_combined message.
  att_.update(params_.sim_step, imu.gyro_B, imu.accel_B, imu.mag_B);
  if (lpe_sub_.on_publication(t)) lpe_step(t, imu);
}

void SitlPipeline::lpe_step(double t, const ImuMessage& imu) {
  const double dt = lpe_dt_.tick(t);
  const Mat3 R_hat = att_.rotation();
  const double h = imu.baro_alt - baro_origin_;
  LpeGps gps;
  const LpeGps* gps_ptr = nullptr;
  if (gps_pending_) {
    gps = {sensors_.message_position(*gps_pending_), JmavsimSensors::message_velocity(*gps_pending_)};
    gps_ptr = &gps;
    gps_pending_.reset();
  }
  lpe_.update(t, dt, R_hat, imu.accel_B, att_.rates(), &h, gps_ptr);
  att_.set_velocity(t, lpe_.velocity());
  estimate_ = {t, lpe_.position(), lpe_.velocity(), att_.rotation(), att_.rates()};
  if (ctrl_sub_.on_publication(t)) {
    const double dt_c = ctrl_dt_.tick(t);
    control_ = controller_(t, dt_c, estimate_);
    ++controller_calls_;
  }
}

void SitlPipeline::output_tick() {
  mixer_input_ = output_path(params_.output, control_.u, control_.omega_dot);
  mixer_outputs_ = mixer_.mix(mixer_input_);
  rotor_thrusts_ = plant_rotor_thrusts(mixer_outputs_, params_.max_rotor_thrust);
}

}  // namespace dobibs::sitl
