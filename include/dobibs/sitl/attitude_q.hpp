// An attitude estimator like PX4 v1.5.5's attitude_estimator_q, as the authors' SITL ran it
// (docs/implementation-facts.md §3): a quaternion complementary filter on gyro, accelerometer
// and magnetometer, behind a 2nd-order Butterworth low-pass on gyro and accelerometer. Facts
// from that module; the implementation is dobibs' own.
#pragma once

#include <array>

#include "dobibs/core/math.hpp"

namespace dobibs::sitl {

/// 2nd-order Butterworth low-pass, bilinear transform with the cut-off pre-warped, direct
/// form II (as PX4's LowPassFilter2p): w_k = x_k - a1 w_{k-1} - a2 w_{k-2},
/// y_k = b0 w_k + b1 w_{k-1} + b2 w_{k-2}.
class Butterworth2 {
 public:
  struct Coefficients {
    double b0, b1, b2, a1, a2;
  };
  /// Design for sample rate fs [Hz] and cut-off fc [Hz] (0 < fc < fs/2).
  static Coefficients design(double fs, double fc);

  Butterworth2(double fs, double fc) : c_(design(fs, fc)) {}
  double apply(double x);
  /// Put the filter at rest at output value y (its DC gain is 1).
  void reset(double y);
  const Coefficients& coefficients() const { return c_; }

 private:
  Coefficients c_;
  double w1_ = 0.0, w2_ = 0.0;
};

struct AttitudeQParams {
  double w_acc = 0.2;             ///< ATT_W_ACC, accelerometer correction weight [1/s]
  double w_mag = 0.1;             ///< ATT_W_MAG, magnetometer correction weight [1/s]
  double w_gyro_bias = 0.1;       ///< ATT_W_GYRO_BIAS, gyro-bias learning weight [1/s]
  double bias_max = 0.05;         ///< ATT_BIAS_MAX, clamp of each bias component [rad/s]
  double mag_decl = 0.0;          ///< ATT_MAG_DECL, declination [rad]
  double mag_fast_rate = 0.873;   ///< "fifty_dps": above it the mag weight is multiplied
  double mag_gain_max = 10.0;     ///<   by min(|omega| / 0.873, 10)
  double bias_rate_max = 0.175;   ///< bias learned only while |omega_filtered| < this [rad/s]
  double dt_max = 0.02;           ///< _dt_max, the integration step is capped here [s]
  double lp_sample_rate = 250.0;  ///< Butterworth design sample rate [Hz]
  double lp_cutoff = 30.0;        ///< Butterworth cut-off [Hz] on gyro and accelerometer
  bool acc_comp = true;           ///< ATT_ACC_COMP, subtract the acceleration of the velocity
};

class AttitudeEstimatorQ {
 public:
  explicit AttitudeEstimatorQ(const AttitudeQParams& params = {});

  /// Start at attitude R_NB with zero bias; filters at rest at the given samples.
  void init(const Mat3& R_NB, const Vec3& gyro_B, const Vec3& accel_B);
  /// Feed one IMU sample (raw gyro [rad/s], raw specific force [m/s^2], mag, all in B) through
  /// the low-passes; then step the filter by dt (capped at dt_max).
  void update(double dt, const Vec3& gyro_B, const Vec3& accel_B, const Vec3& mag_B);
  /// A new velocity estimate (N) at time t: its difference quotient, rotated into B, is the
  /// acceleration subtracted from the accelerometer (acceleration compensation).
  void set_velocity(double t, const Vec3& v_N);

  Mat3 rotation() const { return q_.toRotationMatrix(); }
  const Quat& quaternion() const { return q_; }
  /// Published body rates: filtered gyro + bias.
  const Vec3& rates() const { return rates_; }
  const Vec3& gyro_bias() const { return bias_; }
  const Vec3& filtered_gyro() const { return gyro_; }
  const Vec3& filtered_accel() const { return accel_; }
  void set_gyro_bias(const Vec3& b) { bias_ = b; }
  const AttitudeQParams& params() const { return params_; }

 private:
  /// The correction rate (B) of the magnetometer and the accelerometer.
  Vec3 correction(const Vec3& mag_B, double spin_rate) const;

  AttitudeQParams params_;
  std::array<Butterworth2, 3> lp_gyro_, lp_accel_;
  Quat q_ = Quat::Identity();
  Vec3 gyro_ = Vec3::Zero(), accel_ = Vec3::Zero();
  Vec3 bias_ = Vec3::Zero(), rates_ = Vec3::Zero();
  Vec3 pos_acc_B_ = Vec3::Zero();
  Vec3 vel_prev_ = Vec3::Zero();
  double vel_prev_t_ = 0.0;
  bool has_vel_ = false;
};

}  // namespace dobibs::sitl
