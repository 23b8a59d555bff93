#include "dobibs/sitl/lpe.hpp"

#include <Eigen/Dense>
#include <cmath>

namespace dobibs::sitl {

namespace {
constexpr int kP = LocalPositionEstimator::kP, kV = LocalPositionEstimator::kV,
              kB = LocalPositionEstimator::kB, kT = LocalPositionEstimator::kT;

Eigen::Matrix<double, 10, 3> input_matrix() {
  Eigen::Matrix<double, 10, 3> B = Eigen::Matrix<double, 10, 3>::Zero();
  B.block<3, 3>(kV, 0).setIdentity();
  return B;
}
}  // namespace

LocalPositionEstimator::LocalPositionEstimator(const LpeParams& params) : params_(params) {}

void LocalPositionEstimator::init(double t, const Vec3& p, const Vec3& v) {
  x_.setZero();
  x_.segment<3>(kP) = p;
  x_.segment<3>(kV) = v;
  x_lp_ = x_;
  last_gps_ = {};
  P_.setZero();
  const double var_valid = 2.0 * 2.0 * 2.0;
  const double var_v = 2.0 * 0.3 * 0.3;
  for (int i = 0; i < 3; ++i) {
    P_(kP + i, kP + i) = var_valid;
    P_(kV + i, kV + i) = var_v;
    P_(kB + i, kB + i) = 1e-6;
  }
  P_(kT, kT) = var_valid;
  history_.clear();
  saved_once_ = false;
  save_history(t);
}

LpeMat LocalPositionEstimator::dynamics_matrix(const Mat3& R) {
  LpeMat A = LpeMat::Zero();
  A.block<3, 3>(kP, kV).setIdentity();  // p' = v
  A.block<3, 3>(kV, kB) = -R;           // v' = u - R b
  return A;
}

Eigen::Matrix3d LocalPositionEstimator::input_noise() const {
  return Eigen::Vector3d(params_.acc_xy * params_.acc_xy, params_.acc_xy * params_.acc_xy,
                         params_.acc_z * params_.acc_z)
      .asDiagonal();
}

LpeMat LocalPositionEstimator::process_noise(const LpeVec& x) const {
  LpeMat Q = LpeMat::Zero();
  for (int i = 0; i < 3; ++i) {
    Q(kP + i, kP + i) = params_.pn_p * params_.pn_p;
    Q(kV + i, kV + i) = params_.pn_v * params_.pn_v;
    Q(kB + i, kB + i) = params_.pn_b * params_.pn_b;
  }
  // Terrain random walk, growing with horizontal speed (LPE_T_MAX_GRADE in percent).
  const double pn_t = params_.pn_t + params_.t_max_grade / 100.0 * x.segment<2>(kV).norm();
  Q(kT, kT) = pn_t * pn_t;
  return Q;
}

Eigen::Matrix<double, 6, 6> LocalPositionEstimator::gps_noise() const {
  Eigen::Matrix<double, 6, 1> r;
  r << params_.gps_xy, params_.gps_xy, params_.gps_z, params_.gps_vxy, params_.gps_vxy,
      params_.gps_vz;
  return r.cwiseAbs2().asDiagonal();
}

void LocalPositionEstimator::limit_correction(LpeVec& dx, const Vec3& omega_B) const {
  if (omega_B.norm() > params_.bias_rate_max) dx.segment<3>(kB).setZero();
  for (int i = 0; i < 3; ++i) {
    const double b = x_(kB + i) + dx(kB + i);
    if (std::abs(b) > params_.bias_max)
      dx(kB + i) = std::copysign(params_.bias_max, b) - x_(kB + i);
  }
}

void LocalPositionEstimator::predict(double dt, const Mat3& R, const Vec3& a_B,
                                     const Vec3& omega_B) {
  // u = R(q_hat) a_meas + (0, 0, g): the kinematic acceleration in N when b = 0.
  const Vec3 u = R * a_B + Vec3(0.0, 0.0, params_.gravity);
  const LpeMat A = dynamics_matrix(R);
  const Eigen::Matrix<double, 10, 3> B = input_matrix();
  const LpeVec Bu = B * u;
  auto f = [&](const LpeVec& x) -> LpeVec { return A * x + Bu; };
  // One classical RK4 step over dt (u held).
  const LpeVec k1 = f(x_);
  const LpeVec k2 = f(x_ + 0.5 * dt * k1);
  const LpeVec k3 = f(x_ + 0.5 * dt * k2);
  const LpeVec k4 = f(x_ + dt * k3);
  LpeVec dx = dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  limit_correction(dx, omega_B);
  const LpeMat Q = process_noise(x_);  // Q from the state before the step, as LPE's parameters
  x_ += dx;

  const LpeMat BRB = B * input_noise() * B.transpose();
  LpeMat dP;
  if (params_.covariance_phi_form) {
    const LpeMat Phi = LpeMat::Identity() + A * dt;
    dP = Phi * P_ * Phi.transpose() - P_ + (BRB + Q) * dt;
  } else {
    dP = (A * P_ + P_ * A.transpose() + BRB + Q) * dt;
  }
  for (int i = 0; i < kN; ++i)
    if (P_(i, i) > params_.p_max) dP(i, i) = 0.0;
  P_ += dP;

  // Output low-pass (LPE_X_LP): alpha = b / (1 + b), b = 2 pi f_c dt.
  const double b = 2.0 * M_PI * params_.x_lp * dt;
  const double alpha = b / (1.0 + b);
  x_lp_ = alpha * x_ + (1.0 - alpha) * x_lp_;
}

LpeCorrection LocalPositionEstimator::correct_baro(double h, const Vec3& omega_B) {
  Eigen::Matrix<double, 1, 10> C = Eigen::Matrix<double, 1, 10>::Zero();
  C(0, kP + 2) = -1.0;  // altitude is -p_z
  const double R = params_.bar_z * params_.bar_z;
  const double S = (C * P_ * C.transpose())(0, 0) + R;
  const double r = h - (C * x_)(0, 0);
  LpeCorrection out;
  out.beta = r * r / S;
  out.chi2_flag = out.beta > params_.beta_baro;
  const LpeVec K = P_ * C.transpose() / S;
  LpeVec dx = K * r;
  limit_correction(dx, omega_B);
  x_ += dx;
  P_ -= K * C * P_;
  out.applied = true;
  return out;
}

LpeCorrection LocalPositionEstimator::correct_gps(double t, const LpeGps& gps,
                                                  const Vec3& omega_B) {
  LpeCorrection out;
  // LPE: the newest saved state older than the assumed delay; the oldest one if none is.
  // The ablations: the saved state whose age is nearest the assumed delay or the fix's age.
  const Saved* old = history_.empty() ? nullptr : &history_.back();
  if (params_.history_pick != LpeParams::HistoryPick::kNewestOlderThanDelay) {
    const double age =
        params_.history_pick == LpeParams::HistoryPick::kNearestDelay ? params_.gps_delay : gps.age;
    for (const Saved& s : history_)
      if (std::abs(t - s.t - age) < std::abs(t - old->t - age)) old = &s;
  } else {
    for (const Saved& s : history_) {
      if (t - s.t > params_.gps_delay) {
        old = &s;
        break;
      }
    }
  }
  if (old == nullptr || t - old->t > params_.delay_max) return out;  // too old: LPE skips
  out.delay_used = t - old->t;

  Eigen::Matrix<double, 6, 10> C = Eigen::Matrix<double, 6, 10>::Zero();
  C.block<3, 3>(0, kP).setIdentity();
  C.block<3, 3>(3, kV).setIdentity();
  Eigen::Matrix<double, 6, 1> y;
  y << gps.p, gps.v;
  const Eigen::Matrix<double, 6, 1> r = y - C * old->x;  // residual against the old state
  const Eigen::Matrix<double, 6, 6> S = C * P_ * C.transpose() + gps_noise();
  const Eigen::Matrix<double, 6, 6> S_inv = S.inverse();
  out.beta = r.dot(S_inv * r);
  out.chi2_flag = out.beta > params_.beta_gps;                        // flagged, still applied
  const Eigen::Matrix<double, 10, 6> K = P_ * C.transpose() * S_inv;  // current P
  LpeVec dx = K * r;
  limit_correction(dx, omega_B);
  x_ += dx;  // added to the current state, no re-propagation
  P_ -= K * C * P_;
  out.applied = true;
  return out;
}

void LocalPositionEstimator::save_history(double t) {
  if (saved_once_ && !(t - t_last_save_ > params_.hist_step)) return;
  history_.push_front({t, x_});
  while (static_cast<int>(history_.size()) > params_.hist_len) history_.pop_back();
  t_last_save_ = t;
  saved_once_ = true;
}

void LocalPositionEstimator::update(double t, double dt, const Mat3& R_NB_hat, const Vec3& a_B,
                                    const Vec3& omega_B, const double* baro_alt,
                                    const LpeGps* gps) {
  predict(dt, R_NB_hat, a_B, omega_B);
  if (gps) last_gps_ = correct_gps(t, *gps, omega_B);
  if (baro_alt) correct_baro(*baro_alt, omega_B);
  save_history(t);
}

}  // namespace dobibs::sitl
