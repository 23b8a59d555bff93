// jMAVSim's sensor messages as the authors' SITL produced them (docs/implementation-facts.md
// §1, §5; facts read from jMAVSim's SimpleSensors, DelayLine, GlobalPositionProjector and
// MAVLinkHILSystem in the authors' fork), and the PX4 gpssim driver's hold. Implementation is
// dobibs' own.
//
// - IMU (accelerometer, gyro, magnetometer, barometer): fresh white noise in every message.
// - GPS position: the true position plus a per-axis random walk updated every simulator step,
//   w += 10 sqrt(dt) xi dt - w / 30 (increment 10 dt^1.5 xi, decay 1/30 per step, not per
//   second); the barometer reads the same noisy altitude plus its own noise.
// - GPS messages when a simulator step reaches the previous message + gps_interval (at 4 ms
//   steps: 20 ms stays 20 ms, but 50 ms becomes 52 ms), through a delay line examined at GPS
//   ticks only (the newest sample at least gps_delay old; none before: master 40 ms, 2019 208 ms),
//   latitude/longitude sent as integers of 1e-7 deg and altitude as integer mm, both truncated
//   toward zero ((long) casts); velocity truncated to whole cm/s.
// - Local tangent plane: dobibs converts N/E metres to latitude/longitude with the
//   equirectangular small-offset map lat = lat0 + x/R, lon = lon0 + y/(R cos lat0), R = 6371 km,
//   and back with its exact inverse. jMAVSim and PX4 use the azimuthal equidistant projection;
//   within 100 m of the origin the two differ by < 1e-9 m, far below the 1e-7 deg (1.1 cm N,
//   0.75 cm E at 47.4 deg) quantisation that matters here.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <limits>
#include <optional>

#include "dobibs/core/math.hpp"
#include "dobibs/core/random.hpp"

namespace dobibs::sitl {

struct JmavsimSensorParams {
  double noise_acc = 0.05;             ///< noise_Acc [m/s^2] (master; 2019: 0.05)
  double noise_gyo = 0.001;            ///< noise_Gyo [rad/s] (master; 2019: 0.01)
  double noise_mag = 0.001;            ///< noise_Mag [Gauss] (master; 2019: 0.005)
  double noise_prs = 0.01;             ///< noise_Prs, baro altitude [m] (master; 2019: 0.1)
  double gps_interval = 0.020;         ///< setGPSInterval [s] (master 20 ms; 2019: 50 ms)
  double gps_delay = 0.030;            ///< setGPSDelay, delay line [s] (master 30 ms; 2019: 200 ms)
  double gps_noise_std_dev = 10.0;     ///< gpsNoiseStdDev of the random walk
  double gps_correlation_time = 30.0;  ///< gpsCorrelationTime, decay per *step* 1/30
  double origin_lat = 47.397742;       ///< DEFAULT_ORIGIN_POS latitude [deg]
  double origin_lon = 8.545594;        ///< DEFAULT_ORIGIN_POS longitude [deg]
  double origin_alt = 488.0;           ///< DEFAULT_ORIGIN_POS altitude [m]
  double earth_radius = 6371000.0;     ///< GlobalPositionProjector r_earth [m]
  Vec3 mag_field_N{0.44831, 0.01664, 0.89372};  ///< DEFAULT_MAG_FIELD (Zurich) [Gauss], N
  double gravity = 9.80665;                     ///< jMAVSim's g [m/s^2]

  static JmavsimSensorParams master();       ///< ANCL/UAV_DOBIBS 65f39f5 (Aug 2020)
  static JmavsimSensorParams history2019();  ///< ed6a6b6 (Nov 2019)
};

/// The true state a jMAVSim step reads.
struct SensorTruth {
  Vec3 p_N = Vec3::Zero();  ///< position [m]
  Vec3 v_N = Vec3::Zero();  ///< velocity [m/s]
  Vec3 a_N = Vec3::Zero();  ///< acceleration [m/s^2]
  Mat3 R_NB = Mat3::Identity();
  Vec3 omega_B = Vec3::Zero();  ///< body rate [rad/s]
};

struct ImuMessage {
  Vec3 accel_B;     ///< specific force R^T (a - g n3) + noise [m/s^2]
  Vec3 gyro_B;      ///< [rad/s]
  Vec3 mag_B;       ///< [Gauss]
  double baro_alt;  ///< altitude above sea level [m]
};

/// The HIL_GPS fields as integers, the way they cross MAVLink.
struct GpsMessage {
  double time = 0.0;                     ///< when jMAVSim sampled it [s]
  std::int64_t lat_e7 = 0;               ///< latitude [1e-7 deg], truncated
  std::int64_t lon_e7 = 0;               ///< longitude [1e-7 deg], truncated
  std::int64_t alt_mm = 0;               ///< altitude [mm], truncated
  std::array<std::int64_t, 3> vel_cm{};  ///< vn, ve, vd [cm/s], truncated
};

class JmavsimSensors {
 public:
  JmavsimSensors(const JmavsimSensorParams& params, std::uint64_t seed);

  /// One simulator step at time t [s]: random walk, then the GPS schedule and delay line.
  void step(double t, const SensorTruth& truth);
  /// An IMU message from the truth (noise drawn now).
  ImuMessage imu(const SensorTruth& truth);
  /// The delay line's current output (none until a sample is gps_delay old).
  const std::optional<GpsMessage>& gps() const { return gps_out_; }
  /// True once after each GPS tick (jMAVSim's isGPSUpdated).
  bool take_gps_updated();

  /// Local NED position [m] of the (noisy) GPS antenna, before quantisation.
  Vec3 noisy_position(const Vec3& p_N) const { return p_N + walk_; }
  const Vec3& random_walk() const { return walk_; }
  /// Position (N, m) and velocity (N, m/s) that PX4 recovers from a message.
  Vec3 message_position(const GpsMessage& m) const;
  static Vec3 message_velocity(const GpsMessage& m);
  /// The message jMAVSim would build now (before the delay line).
  GpsMessage make_message(double t, const SensorTruth& truth) const;
  const JmavsimSensorParams& params() const { return params_; }

 private:
  JmavsimSensorParams params_;
  RandomStream rng_imu_, rng_gps_;
  Vec3 walk_ = Vec3::Zero();
  double t_prev_ = 0.0;
  bool has_prev_ = false;
  double gps_next_ = -std::numeric_limits<double>::infinity();  ///< first step sends GPS (any t0)
  std::deque<GpsMessage> delay_line_;
  std::optional<GpsMessage> gps_out_;
  bool gps_updated_ = false;
};

/// PX4's simulated GPS driver (gpssim): read the newest message, sleep `sleep` [s], publish
/// what was read, read again. GPS reaches the estimator at ~1/sleep Hz, each message ~sleep
/// older than when read.
struct GpsDriverParams {
  double sleep = 0.2;  ///< the driver loop's usleep [s]
};

class GpsDriverHold {
 public:
  explicit GpsDriverHold(const GpsDriverParams& params = {}, double t0 = 0.0)
      : params_(params), next_(t0) {}
  double next_event_time() const { return next_; }
  /// At the driver's wake-up t >= next_event_time(): returns the message read at the previous
  /// wake-up (if any) as published now, and reads `latest`.
  std::optional<GpsMessage> wake(double t, const std::optional<GpsMessage>& latest);

 private:
  GpsDriverParams params_;
  double next_;
  std::optional<GpsMessage> held_;
};

}  // namespace dobibs::sitl
