// jMAVSim's sensor messages and the PX4 gpssim hold (sitl/jmavsim_sensors.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dobibs/sitl/jmavsim_sensors.hpp"

using namespace dobibs;
using namespace dobibs::sitl;

namespace {

struct Moments {
  double mean = 0.0, std = 0.0;
};
Moments moments(const std::vector<double>& x) {
  Moments m;
  for (double v : x) m.mean += v;
  m.mean /= x.size();
  for (double v : x) m.std += (v - m.mean) * (v - m.mean);
  m.std = std::sqrt(m.std / (x.size() - 1));
  return m;
}

SensorTruth tilted_truth() {
  SensorTruth s;
  s.p_N = Vec3(0.5, 0.5, -1.0);
  s.v_N = Vec3(0.3, -0.2, 0.1);
  s.a_N = Vec3(0.4, 0.1, -0.2);
  s.R_NB = Eigen::AngleAxisd(0.3, Vec3(1, 1, 0).normalized()).toRotationMatrix();
  s.omega_B = Vec3(0.1, -0.2, 0.05);
  return s;
}

}  // namespace

TEST(SitlSensors, PresetsAreTheTwoHistories) {
  const auto m = JmavsimSensorParams::master(), h = JmavsimSensorParams::history2019();
  EXPECT_EQ(m.noise_acc, 0.05);
  EXPECT_EQ(m.noise_gyo, 0.001);
  EXPECT_EQ(m.noise_mag, 0.001);
  EXPECT_EQ(m.noise_prs, 0.01);
  EXPECT_EQ(m.gps_interval, 0.02);
  EXPECT_EQ(m.gps_delay, 0.03);
  EXPECT_EQ(h.noise_gyo, 0.01);
  EXPECT_EQ(h.noise_mag, 0.005);
  EXPECT_EQ(h.noise_prs, 0.1);
  EXPECT_EQ(h.gps_interval, 0.05);
  EXPECT_EQ(h.gps_delay, 0.2);
}

// Fresh white noise in every message, with the configured std, around the true values.
// N = 40000: the sample std has a relative standard error 1/sqrt(2N) = 0.35 %, the mean an
// error sigma/sqrt(N) = 0.5 % of sigma; tolerances are 5 standard errors.
TEST(SitlSensors, ImuNoisePerMessage) {
  for (const auto& params : {JmavsimSensorParams::master(), JmavsimSensorParams::history2019()}) {
    JmavsimSensors sensors(params, 7);
    const SensorTruth s = tilted_truth();
    const Vec3 f = s.R_NB.transpose() * (s.a_N - params.gravity * kN3);
    const Vec3 m = s.R_NB.transpose() * params.mag_field_N;
    const int N = 40000;
    std::vector<double> ax(N), gy(N), mz(N), baro(N);
    for (int k = 0; k < N; ++k) {
      const ImuMessage msg = sensors.imu(s);
      ax[k] = msg.accel_B.x();
      gy[k] = msg.gyro_B.y();
      mz[k] = msg.mag_B.z();
      baro[k] = msg.baro_alt;
    }
    const double tol = 5.0 / std::sqrt(2.0 * N);
    struct Case {
      const std::vector<double>& x;
      double truth, sigma;
    } cases[] = {{ax, f.x(), params.noise_acc},
                 {gy, s.omega_B.y(), params.noise_gyo},
                 {mz, m.z(), params.noise_mag},
                 {baro, params.origin_alt - s.p_N.z(), params.noise_prs}};
    for (const auto& c : cases) {
      const Moments mo = moments(c.x);
      EXPECT_NEAR(mo.std, c.sigma, tol * c.sigma);
      EXPECT_NEAR(mo.mean, c.truth, 5.0 * c.sigma / std::sqrt(N));
    }
  }
}

// w_{k+1} = (1 - 1/30) w_k + 10 dt^1.5 xi: stationary std 10 dt^1.5 / sqrt(1 - (29/30)^2)
// = 0.988 cm at 4 ms, lag-one correlation 29/30 (tau = 0.118 s). 400000 steps hold ~6800
// correlation times (2 tau / dt = 59 steps each): the std has a relative standard error
// ~ 1/sqrt(2 * 6800) = 0.9 %; tolerance 5 %.
TEST(SitlSensors, GpsRandomWalkStatistics) {
  JmavsimSensors sensors(JmavsimSensorParams::master(), 11);
  const SensorTruth s;
  const double dt = 0.004;
  const int N = 400000;
  std::vector<double> w(N);
  for (int k = 0; k < N; ++k) {
    sensors.step(k * dt, s);
    w[k] = sensors.random_walk().x();
  }
  const double phi = 29.0 / 30.0;
  const double expected_std = 10.0 * std::pow(dt, 1.5) / std::sqrt(1.0 - phi * phi);
  EXPECT_NEAR(expected_std, 0.00988, 1e-5);
  const Moments mo = moments(w);
  EXPECT_NEAR(mo.std, expected_std, 0.05 * expected_std);
  double c1 = 0.0;
  for (int k = 1; k < N; ++k) c1 += (w[k] - mo.mean) * (w[k - 1] - mo.mean);
  c1 /= (N - 1) * mo.std * mo.std;
  EXPECT_NEAR(c1, phi, 0.005);
}

// GPS ticks when a simulator step reaches the previous tick + gps_interval, so at 4 ms steps
// the period is the interval rounded up to whole steps; the delay line passes the newest sample
// at least gps_delay old, examined at ticks only. Master (20 ms, 30 ms): period 20 ms, each
// output 40 ms old. 2019 (50 ms, 200 ms): period 52 ms (19.2 Hz), output 208 ms old.
TEST(SitlSensors, GpsRateAndDelayLine) {
  struct Case {
    JmavsimSensorParams p;
    double period, age;
  } cases[] = {{JmavsimSensorParams::master(), 0.020, 0.040},
               {JmavsimSensorParams::history2019(), 0.052, 0.208}};
  for (const auto& c : cases) {
    JmavsimSensors sensors(c.p, 3);
    int ticks = 0;
    double last_tick = -1.0;
    for (int k = 0; k <= 1000; ++k) {  // 4 s at 4 ms steps (whole milliseconds)
      const double t = 0.004 * k;
      sensors.step(t, SensorTruth{});
      if (!sensors.take_gps_updated()) continue;
      ++ticks;
      if (last_tick >= 0) {
        EXPECT_NEAR(t - last_tick, c.period, 1e-9);
      }
      last_tick = t;
      if (t < c.age - 1e-9) {
        EXPECT_FALSE(sensors.gps().has_value()) << t;
      } else {
        ASSERT_TRUE(sensors.gps().has_value()) << t;
        EXPECT_NEAR(t - sensors.gps()->time, c.age, 1e-9) << t;
      }
    }
    EXPECT_EQ(ticks, static_cast<int>(std::floor(4.0 / c.period + 1e-9)) + 1);
  }
}

// Latitude/longitude as truncated integers of 1e-7 deg (1.112 cm north; 0.753 cm east at the
// origin's 47.4 deg), altitude in mm, velocity truncated toward zero to whole cm/s.
TEST(SitlSensors, GpsQuantisationAndVelocityTruncation) {
  JmavsimSensors sensors(JmavsimSensorParams::master(), 5);
  const auto& p = sensors.params();
  const double q_n = 1e-7 * M_PI / 180.0 * p.earth_radius;
  const double q_e = q_n * std::cos(p.origin_lat * M_PI / 180.0);
  EXPECT_NEAR(q_n, 0.01112, 1e-5);
  EXPECT_NEAR(q_e, 0.00753, 1e-5);
  double max_dn = 0.0, max_de = 0.0;
  for (int k = 0; k < 2000; ++k) {
    SensorTruth s;
    s.p_N = Vec3(0.0137 * k - 7.0, 0.0093 * k - 9.0, -1.0 - 0.0011 * k);
    s.v_N = Vec3(0.129, -0.129, 0.0199 * (k % 7) - 0.06);
    const GpsMessage m = sensors.make_message(0.0, s);
    const Vec3 back = sensors.message_position(m);
    const Vec3 d = sensors.noisy_position(s.p_N) - back;
    // Positive latitude and longitude: truncation rounds down, so the antenna is north/east of
    // its reading by less than one quantum (up to round-off in the degree conversion).
    EXPECT_GE(d.x(), -1e-9);
    EXPECT_LT(d.x(), q_n + 1e-9);
    EXPECT_GE(d.y(), -1e-9);
    EXPECT_LT(d.y(), q_e + 1e-9);
    EXPECT_LT(std::abs(d.z()), 1e-3 + 1e-9);
    max_dn = std::max(max_dn, d.x());
    max_de = std::max(max_de, d.y());
    const Vec3 v = JmavsimSensors::message_velocity(m);
    EXPECT_NEAR(v.x(), 0.12, 1e-12);
    EXPECT_NEAR(v.y(), -0.12, 1e-12);
    EXPECT_NEAR(v.z(), std::trunc(s.v_N.z() * 100.0) / 100.0, 1e-12);
  }
  EXPECT_GT(max_dn, 0.9 * q_n);  // the quantisation is really there
  EXPECT_GT(max_de, 0.9 * q_e);
}

// gpssim reads the newest message, sleeps 200 ms and publishes it: with jMAVSim's master
// settings each published message is 0.2 + 0.04 s old, at 5 Hz.
TEST(SitlSensors, GpsDriverHoldAddsItsSleep) {
  JmavsimSensors sensors(JmavsimSensorParams::master(), 9);
  GpsDriverHold driver;
  int published = 0;
  double last_pub = -1.0;
  for (int k = 0; k <= 2500; ++k) {  // 10 s
    const double t = 0.004 * k;
    sensors.step(t, SensorTruth{});
    if (t + 1e-12 < driver.next_event_time()) continue;
    const auto msg = driver.wake(t, sensors.gps());
    if (!msg) continue;
    ++published;
    EXPECT_NEAR(t - msg->time, 0.24, 0.004 + 1e-9) << t;  // wake-ups land on 4 ms steps
    if (last_pub >= 0) {
      EXPECT_NEAR(t - last_pub, 0.2, 0.004 + 1e-9);
    }
    last_pub = t;
  }
  EXPECT_NEAR(published, 49, 1);
}
