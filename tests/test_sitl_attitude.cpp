// The attitude_estimator_q-like complementary filter and its Butterworth low-pass.
#include <gtest/gtest.h>

#include <complex>
#include <cstdlib>
#include <fstream>

#include "dobibs/sitl/attitude_q.hpp"

using namespace dobibs;
using namespace dobibs::sitl;

namespace {

constexpr double kG = 9.80665;

std::complex<double> response(const Butterworth2::Coefficients& c, double f, double fs) {
  const std::complex<double> z = std::polar(1.0, 2.0 * M_PI * f / fs);
  const std::complex<double> zi = 1.0 / z;
  return (c.b0 + c.b1 * zi + c.b2 * zi * zi) / (1.0 + c.a1 * zi + c.a2 * zi * zi);
}

/// Tilt of the estimate against the level truth: angle between R_hat n3 and n3.
double tilt(const AttitudeEstimatorQ& est) {
  return std::acos(std::clamp(est.rotation().col(2).dot(kN3), -1.0, 1.0));
}

/// A static level vehicle, field pointing north: accelerometer (0, 0, -g), mag (1, 0, 0).
void run_static(AttitudeEstimatorQ& est, double seconds, double dt, const Vec3& gyro) {
  const int n = static_cast<int>(std::lround(seconds / dt));
  for (int k = 0; k < n; ++k) est.update(dt, gyro, Vec3(0, 0, -kG), Vec3(1, 0, 0));
}

AttitudeEstimatorQ rolled_estimator(const AttitudeQParams& p, double roll) {
  AttitudeEstimatorQ est(p);
  est.init(Eigen::AngleAxisd(roll, kN1).toRotationMatrix(), Vec3::Zero(), Vec3(0, 0, -kG));
  return est;
}

}  // namespace

// Independent check of the design: DC gain 1, |H| = 1/sqrt2 exactly at the pre-warped cut-off,
// and the poles are the bilinear images z = (1 + s/2fs)/(1 - s/2fs) of the analog Butterworth
// poles s = Omega (-1 +- j)/sqrt2, Omega = 2 fs tan(pi fc / fs).
TEST(SitlButterworth, DesignMatchesTheBilinearPrewarpedPrototype) {
  const double fs = 250.0, fc = 30.0;
  const auto c = Butterworth2::design(fs, fc);
  EXPECT_NEAR(std::abs(response(c, 0.0, fs)), 1.0, 1e-14);
  EXPECT_NEAR(std::abs(response(c, fc, fs)), 1.0 / std::sqrt(2.0), 1e-14);
  EXPECT_NEAR(std::abs(response(c, fs / 2, fs)), 0.0, 1e-14);
  const double Omega = 2.0 * fs * std::tan(M_PI * fc / fs);
  const std::complex<double> s = Omega * std::complex<double>(-1.0, 1.0) / std::sqrt(2.0);
  const std::complex<double> z = (1.0 + s / (2.0 * fs)) / (1.0 - s / (2.0 * fs));
  // z^2 + a1 z + a2 = (z - p)(z - conj p): a1 = -2 Re p, a2 = |p|^2.
  EXPECT_NEAR(c.a1, -2.0 * z.real(), 1e-14);
  EXPECT_NEAR(c.a2, std::norm(z), 1e-14);
  EXPECT_NEAR(c.b1, 2.0 * c.b0, 1e-16);
  EXPECT_NEAR(c.b2, c.b0, 1e-16);

  if (const char* path = std::getenv("DOBIBS_SITL_BUTTER_OUT")) {
    std::ofstream out(path);
    out.precision(17);
    out << c.b0 << ' ' << c.b1 << ' ' << c.b2 << ' ' << c.a1 << ' ' << c.a2 << '\n';
  }
}

TEST(SitlButterworth, RestStateAndStepResponse) {
  Butterworth2 f(250.0, 30.0);
  f.reset(2.5);
  for (int k = 0; k < 10; ++k) EXPECT_NEAR(f.apply(2.5), 2.5, 1e-14);
  // From rest at 0, a unit step: the first output is b0, then it settles at 1.
  Butterworth2 g(250.0, 30.0);
  EXPECT_NEAR(g.apply(1.0), g.coefficients().b0, 1e-16);
  double y = 0.0;
  for (int k = 0; k < 200; ++k) y = g.apply(1.0);
  EXPECT_NEAR(y, 1.0, 1e-12);
}

// Without bias learning the roll error obeys theta' = -w_acc sin(theta) (the correction is
// k_hat x a_hat = -sin(theta) about b1), so tan(theta/2) = tan(theta0/2) exp(-w_acc t): time
// constant 1/w_acc = 5 s. The filter's Euler step plus normalisation is exactly the map
// theta <- theta + 2 atan(-w dt sin(theta) / 2) (checked to round-off); it differs from the
// continuous solution by a relative n (w dt)^2 / 2 after n steps (1.6e-3 at 20 s).
TEST(SitlAttitudeQ, StaticTiltConvergesWithTheAccelerometerTimeConstant) {
  AttitudeQParams p;
  p.w_gyro_bias = 0.0;
  const double theta0 = 0.3, dt = 0.004, w = p.w_acc;
  AttitudeEstimatorQ est = rolled_estimator(p, theta0);
  double theta_map = theta0;
  int n = 0;
  for (int seconds = 5; seconds <= 20; seconds += 5) {
    for (; n < seconds * 250; ++n) {
      est.update(dt, Vec3::Zero(), Vec3(0, 0, -kG), Vec3(1, 0, 0));
      theta_map += 2.0 * std::atan(-0.5 * w * dt * std::sin(theta_map));
    }
    const double t = n * dt;
    const double expected = 2.0 * std::atan(std::tan(theta0 / 2) * std::exp(-w * t));
    EXPECT_NEAR(tilt(est), theta_map, 1e-12) << "t = " << t;
    EXPECT_NEAR(tilt(est), expected, 1.5 * n * (w * dt) * (w * dt) / 2 * expected) << "t = " << t;
    // One time constant (5 s): down to 0.3703 of the start (e^-1 = 0.368 for small angles).
    if (seconds == 5) {
      EXPECT_NEAR(tilt(est) / theta0, 0.3703, 1e-3);
    }
  }
}

// With bias learning (weight 0.1) the small-angle loop is theta' = -0.2 theta + b,
// b' = -0.1 * 0.2 theta: s^2 + 0.2 s + 0.02 = 0, so theta = theta0 e^{-0.1 t}(cos 0.1t - sin 0.1t).
TEST(SitlAttitudeQ, StaticTiltWithBiasLearningFollowsTheSecondOrderLoop) {
  const AttitudeQParams p;
  const double theta0 = 0.01, dt = 0.004;
  AttitudeEstimatorQ est = rolled_estimator(p, theta0);
  double t = 0.0;
  for (double t_next : {5.0, 10.0, 20.0, 30.0}) {
    run_static(est, t_next - t, dt, Vec3::Zero());
    t = t_next;
    const double expected = theta0 * std::exp(-0.1 * t) * (std::cos(0.1 * t) - std::sin(0.1 * t));
    // tilt() is unsigned; roll of the estimate about b1 keeps the sign.
    const double roll = std::atan2(est.rotation()(2, 1), est.rotation()(2, 2));
    EXPECT_NEAR(roll, expected, 2e-3 * theta0) << "t = " << t;
  }
}

// Bias is learned only while the filtered rate is below 0.175 rad/s; learned biases converge
// to minus the gyro offset and are clamped to 0.05 rad/s; rates = filtered gyro + bias.
TEST(SitlAttitudeQ, GyroBiasLearningThresholdAndClamp) {
  const AttitudeQParams p;
  const double dt = 0.004;
  auto learned = [&](const Vec3& offset, double seconds) {
    AttitudeEstimatorQ est(p);
    est.init(Mat3::Identity(), offset, Vec3(0, 0, -kG));
    run_static(est, seconds, dt, offset);
    EXPECT_EQ(est.rates(), est.filtered_gyro() + est.gyro_bias());
    return est.gyro_bias();
  };
  // 0.02 rad/s offset about b1: the loop has time constant 10 s; after 150 s it has converged.
  EXPECT_NEAR(learned(Vec3(0.02, 0, 0), 150.0).x(), -0.02, 1e-5);
  // Below the threshold the bias moves (towards the clamp) ...
  const Vec3 below = learned(Vec3(0.17, 0, 0), 150.0);
  EXPECT_EQ(below.x(), -0.05);
  // ... above it, it never does.
  EXPECT_EQ(learned(Vec3(0.18, 0, 0), 150.0), Vec3::Zero());
}

TEST(SitlAttitudeQ, StepIsCappedAtTwentyMilliseconds) {
  const AttitudeQParams p;
  AttitudeEstimatorQ a = rolled_estimator(p, 0.2), b = rolled_estimator(p, 0.2);
  for (int k = 0; k < 50; ++k) {
    a.update(0.1, Vec3(0.01, 0, 0), Vec3(0, 0, -kG), Vec3(1, 0, 0));
    b.update(0.02, Vec3(0.01, 0, 0), Vec3(0, 0, -kG), Vec3(1, 0, 0));
  }
  EXPECT_EQ(a.quaternion().coeffs(), b.quaternion().coeffs());
}

// Constant acceleration 1 m/s^2 north, level: the accelerometer reads (1, 0, -g). Without
// compensation the estimate tilts to atan(1/g); with the differenced velocity it stays level
// (what is left is the transient of the first 20 ms, before the first velocity difference,
// decaying as e^{-0.1 t} through the bias loop: ~3e-8 rad after 100 s).
TEST(SitlAttitudeQ, AccelerationCompensation) {
  const double dt = 0.004;
  auto final_tilt = [&](bool comp) {
    AttitudeQParams p;
    p.acc_comp = comp;
    AttitudeEstimatorQ est(p);
    est.init(Mat3::Identity(), Vec3::Zero(), Vec3(1, 0, -kG));
    for (int k = 1; k <= 25000; ++k) {  // 100 s, velocity at 50 Hz
      const double t = k * dt;
      if (k % 5 == 0) est.set_velocity(t, Vec3(1.0 * t, 0, 0));
      est.update(dt, Vec3::Zero(), Vec3(1, 0, -kG), Vec3(1, 0, 0));
    }
    return tilt(est);
  };
  EXPECT_NEAR(final_tilt(false), std::atan(1.0 / kG), 1e-4);
  EXPECT_LT(final_tilt(true), 1e-6);
}
