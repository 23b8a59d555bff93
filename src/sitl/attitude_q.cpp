#include "dobibs/sitl/attitude_q.hpp"

#include <cmath>

namespace dobibs::sitl {

Butterworth2::Coefficients Butterworth2::design(double fs, double fc) {
  // Analog prototype s^2 + sqrt2 s + 1 at the pre-warped cut-off Omega = tan(pi fc / fs),
  // bilinear transform s = (1 - z^-1) / (1 + z^-1).
  const double W = std::tan(M_PI * fc / fs);
  const double W2 = W * W;
  const double k = std::sqrt(2.0) * W;
  const double norm = 1.0 + k + W2;
  Coefficients c;
  c.b0 = W2 / norm;
  c.b1 = 2.0 * c.b0;
  c.b2 = c.b0;
  c.a1 = 2.0 * (W2 - 1.0) / norm;
  c.a2 = (1.0 - k + W2) / norm;
  return c;
}

double Butterworth2::apply(double x) {
  const double w0 = x - c_.a1 * w1_ - c_.a2 * w2_;
  const double y = c_.b0 * w0 + c_.b1 * w1_ + c_.b2 * w2_;
  w2_ = w1_;
  w1_ = w0;
  return y;
}

void Butterworth2::reset(double y) {
  // At rest w is constant: w (1 + a1 + a2) = x and y = w (b0 + b1 + b2) = x.
  w1_ = w2_ = y / (1.0 + c_.a1 + c_.a2);
}

namespace {
std::array<Butterworth2, 3> make_filters(const AttitudeQParams& p) {
  const Butterworth2 f(p.lp_sample_rate, p.lp_cutoff);
  return {f, f, f};
}
}  // namespace

AttitudeEstimatorQ::AttitudeEstimatorQ(const AttitudeQParams& params)
    : params_(params), lp_gyro_(make_filters(params)), lp_accel_(make_filters(params)) {}

void AttitudeEstimatorQ::init(const Mat3& R_NB, const Vec3& gyro_B, const Vec3& accel_B) {
  q_ = Quat(R_NB).normalized();
  for (int i = 0; i < 3; ++i) {
    lp_gyro_[i].reset(gyro_B[i]);
    lp_accel_[i].reset(accel_B[i]);
  }
  gyro_ = gyro_B;
  accel_ = accel_B;
  bias_.setZero();
  rates_ = gyro_;
  pos_acc_B_.setZero();
  has_vel_ = false;
}

void AttitudeEstimatorQ::set_velocity(double t, const Vec3& v_N) {
  if (!params_.acc_comp) return;
  if (has_vel_ && t != vel_prev_t_)
    pos_acc_B_ = q_.conjugate() * ((v_N - vel_prev_) / (t - vel_prev_t_));
  vel_prev_ = v_N;
  vel_prev_t_ = t;
  has_vel_ = true;
}

Vec3 AttitudeEstimatorQ::correction(const Vec3& mag_B, double spin_rate) const {
  // Magnetometer: heading error of the field's horizontal projection in N, applied about n3
  // and expressed in B; stronger while spinning fast.
  const Vec3 mag_N = q_ * mag_B;
  const double mag_err = wrap_pi(std::atan2(mag_N.y(), mag_N.x()) - params_.mag_decl);
  double gain = 1.0;
  if (spin_rate > params_.mag_fast_rate)
    gain = std::min(spin_rate / params_.mag_fast_rate, params_.mag_gain_max);
  Vec3 corr = q_.conjugate() * Vec3(0.0, 0.0, -mag_err) * (params_.w_mag * gain);
  // Accelerometer: k = R^T n3 (down, in B) against the measured direction of -g.
  const Vec3 k = q_.conjugate() * kN3;
  const Vec3 a = accel_ - pos_acc_B_;
  if (a.norm() > 0.0) corr += k.cross(a.normalized()) * params_.w_acc;
  return corr;
}

void AttitudeEstimatorQ::update(double dt, const Vec3& gyro_B, const Vec3& accel_B,
                                const Vec3& mag_B) {
  for (int i = 0; i < 3; ++i) {
    gyro_[i] = lp_gyro_[i].apply(gyro_B[i]);
    accel_[i] = lp_accel_[i].apply(accel_B[i]);
  }
  dt = std::min(dt, params_.dt_max);
  const double spin_rate = gyro_.norm();
  Vec3 corr = correction(mag_B, spin_rate);
  if (spin_rate < params_.bias_rate_max) {
    bias_ += corr * (params_.w_gyro_bias * dt);
    bias_ = bias_.cwiseMax(-params_.bias_max).cwiseMin(params_.bias_max);
  }
  rates_ = gyro_ + bias_;
  corr += rates_;
  // Euler step of q' = 1/2 q (x) [0, corr], then normalise.
  const Quat dq(0.0, corr.x(), corr.y(), corr.z());
  const Quat qd = q_ * dq;
  q_.coeffs() += 0.5 * dt * qd.coeffs();
  q_.normalize();
}

}  // namespace dobibs::sitl
