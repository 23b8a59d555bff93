#include "dobibs/sitl/jmavsim_sensors.hpp"

#include <cmath>

namespace dobibs::sitl {

JmavsimSensorParams JmavsimSensorParams::master() { return {}; }

JmavsimSensorParams JmavsimSensorParams::history2019() {
  JmavsimSensorParams p;
  p.noise_gyo = 0.01;
  p.noise_mag = 0.005;
  p.noise_prs = 0.1;
  p.gps_interval = 0.050;
  p.gps_delay = 0.200;
  return p;
}

namespace {
Vec3 normal3(RandomStream& r, double s) { return s * Vec3(r.normal(), r.normal(), r.normal()); }
constexpr double kDeg = M_PI / 180.0;
constexpr double kTimeEps = 1e-9;  // s
}  // namespace

JmavsimSensors::JmavsimSensors(const JmavsimSensorParams& params, std::uint64_t seed)
    : params_(params),
      rng_imu_(derive_seed(seed, "jmavsim_imu")),
      rng_gps_(derive_seed(seed, "jmavsim_gps")) {}

void JmavsimSensors::step(double t, const SensorTruth& truth) {
  if (has_prev_ && t > t_prev_) {
    const double dt = t - t_prev_;
    const Vec3 xi = normal3(rng_gps_, params_.gps_noise_std_dev);
    walk_ += std::sqrt(dt) * xi * dt - walk_ / params_.gps_correlation_time;
  }
  t_prev_ = t;
  has_prev_ = true;

  // jMAVSim compares whole milliseconds; kTimeEps stands in for that exactness with doubles.
  if (gps_next_ <= t + kTimeEps) {
    gps_next_ = t + params_.gps_interval;
    gps_updated_ = true;
    delay_line_.push_back(make_message(t, truth));
    // The newest sample at least gps_delay old replaces the output; younger ones wait.
    while (!delay_line_.empty() && t - delay_line_.front().time >= params_.gps_delay - kTimeEps) {
      gps_out_ = delay_line_.front();
      delay_line_.pop_front();
    }
  }
}

bool JmavsimSensors::take_gps_updated() {
  const bool u = gps_updated_;
  gps_updated_ = false;
  return u;
}

ImuMessage JmavsimSensors::imu(const SensorTruth& s) {
  ImuMessage m;
  const Mat3 R_BN = s.R_NB.transpose();
  m.accel_B = R_BN * (s.a_N - params_.gravity * kN3) + normal3(rng_imu_, params_.noise_acc);
  m.gyro_B = s.omega_B + normal3(rng_imu_, params_.noise_gyo);
  m.mag_B = R_BN * params_.mag_field_N + normal3(rng_imu_, params_.noise_mag);
  const double alt = params_.origin_alt - noisy_position(s.p_N).z();
  m.baro_alt = alt + params_.noise_prs * rng_imu_.normal();
  return m;
}

GpsMessage JmavsimSensors::make_message(double t, const SensorTruth& s) const {
  const Vec3 p = noisy_position(s.p_N);
  const double R = params_.earth_radius;
  const double lat = params_.origin_lat + p.x() / R / kDeg;
  const double lon = params_.origin_lon + p.y() / (R * std::cos(params_.origin_lat * kDeg)) / kDeg;
  const double alt = params_.origin_alt - p.z();
  GpsMessage m;
  m.time = t;
  // C++ integer conversion truncates toward zero, as Java's (long)/(int) casts.
  m.lat_e7 = static_cast<std::int64_t>(lat * 1e7);
  m.lon_e7 = static_cast<std::int64_t>(lon * 1e7);
  m.alt_mm = static_cast<std::int64_t>(alt * 1000.0);
  for (int i = 0; i < 3; ++i) m.vel_cm[i] = static_cast<std::int64_t>(s.v_N[i] * 100.0);
  return m;
}

Vec3 JmavsimSensors::message_position(const GpsMessage& m) const {
  const double R = params_.earth_radius;
  const double lat = static_cast<double>(m.lat_e7) * 1e-7;
  const double lon = static_cast<double>(m.lon_e7) * 1e-7;
  return {(lat - params_.origin_lat) * kDeg * R,
          (lon - params_.origin_lon) * kDeg * R * std::cos(params_.origin_lat * kDeg),
          params_.origin_alt - static_cast<double>(m.alt_mm) * 1e-3};
}

Vec3 JmavsimSensors::message_velocity(const GpsMessage& m) {
  return {m.vel_cm[0] * 0.01, m.vel_cm[1] * 0.01, m.vel_cm[2] * 0.01};
}

std::optional<GpsMessage> GpsDriverHold::wake(double t, const std::optional<GpsMessage>& latest) {
  std::optional<GpsMessage> published = held_;
  held_ = latest;
  next_ = t + params_.sleep;
  return published;
}

}  // namespace dobibs::sitl
