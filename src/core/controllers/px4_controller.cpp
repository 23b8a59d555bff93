#include "dobibs/core/controllers/px4_controller.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <tuple>

#include "dobibs/core/plant.hpp"

namespace dobibs {

namespace {

constexpr double kDeg = M_PI / 180.0;
/// How far above full thrust PX4 lets yaw push a rotor before yaw is reduced (the rotors are
/// then brought back by lowering the collective): 15 % of the output range, PX4's
/// MultirotorMixer::mix_yaw and ControlAllocationSequentialDesaturation::mixYaw.
constexpr double kYawMargin = 0.15;

/// First-order low-pass coefficient for a sample period h and a cutoff f_c [Hz] (0: no filter).
double lowpass_alpha(double h, double f_c) {
  return f_c > 0.0 ? h / (h + 1.0 / (2.0 * M_PI * f_c)) : 1.0;
}

Vec3 get3(std::span<const double> x, int i) { return Vec3(x[i], x[i + 1], x[i + 2]); }
void put3(std::span<double> x, int i, const Vec3& v) {
  for (int k = 0; k < 3; ++k) x[i + k] = v[k];
}

/// Horizontal speed limit with priority: v0 (the P term) first, then as much of v1 (the
/// feed-forward) as fits in |v| <= v_max.
Eigen::Vector2d constrain_xy(const Eigen::Vector2d& v0, const Eigen::Vector2d& v1, double v_max) {
  if ((v0 + v1).norm() <= v_max) return v0 + v1;
  if (v0.norm() >= v_max) return v0.normalized() * v_max;
  // |v0 + s v1| = v_max, s in [0, 1]: s^2 |v1|^2 + 2 s v0.v1 + |v0|^2 - v_max^2 = 0.
  const double a = v1.squaredNorm(), b = 2.0 * v0.dot(v1), c = v0.squaredNorm() - v_max * v_max;
  const double s = (-b + std::sqrt(b * b - 4.0 * a * c)) / (2.0 * a);
  return v0 + s * v1;
}

/// Limit the angle between the unit vector z and n3 to `tilt` [rad].
Vec3 limit_tilt(const Vec3& z, double tilt) {
  if (std::acos(std::clamp(z.z(), -1.0, 1.0)) <= tilt) return z;
  const Eigen::Vector2d h = z.head<2>();
  if (h.norm() < 1e-12) return kN3;
  const Eigen::Vector2d u = h.normalized();
  return Vec3(std::sin(tilt) * u.x(), std::sin(tilt) * u.y(), std::cos(tilt));
}

/// The shift k along the column v that brings the rotors m back into [lo, hi] as far as one
/// shift can: the sum of the most negative and the most positive per-rotor correction (PX4's
/// desaturation gain; a rotor v does not move is skipped).
double desaturation_gain(const Vec4& v, const Vec4& m, double lo, double hi) {
  double k_min = 0.0, k_max = 0.0;
  for (int i = 0; i < 4; ++i) {
    if (std::abs(v[i]) < 1e-9) continue;
    double k = 0.0;
    if (m[i] < lo)
      k = (lo - m[i]) / v[i];
    else if (m[i] > hi)
      k = (hi - m[i]) / v[i];
    else
      continue;
    k_min = std::min(k_min, k);
    k_max = std::max(k_max, k);
  }
  return k_min + k_max;
}

/// Shift m along v to desaturate into [lo, hi], as PX4's sequential desaturation does: the full
/// shift, then half the shift that remains (non-zero only when the rotors span more than
/// hi - lo, where it centres the violation). With `reduce_only` a first shift that would raise
/// along v is skipped together with the second; the second half-shift itself is not guarded.
void desaturate_along(const Vec4& v, bool reduce_only, Vec4& m, double lo = 0.0, double hi = 1.0) {
  const double k1 = desaturation_gain(v, m, lo, hi);
  if (reduce_only && k1 > 0.0) return;
  m += k1 * v;
  m += 0.5 * desaturation_gain(v, m, lo, hi) * v;
}

}  // namespace

Px4Controller::Px4Controller(const Px4Params& p, const RigidBodyModel& model, double arm_length,
                             double tick_rate, double position_rate, double attitude_rate)
    : p_(p),
      model_(model),
      h_(1.0 / tick_rate),
      n_pos_(std::max(1, static_cast<int>(std::lround(tick_rate / position_rate)))),
      n_att_(std::max(1, static_cast<int>(std::lround(tick_rate / attitude_rate)))) {
  const double T_max = p.rotor_thrust_max;
  hover_ = p.MPC_THR_HOVER.value_or(model.m * model.g / (4.0 * T_max));
  // Normalised controls (T, roll, pitch, yaw) to physical (T [N], tau [N m]): thrust 1 = 4 T_max;
  // roll/pitch 1 = +-T_max/sqrt(2) per rotor at L/sqrt(2) = 2 T_max L; yaw 1 = 4 rotor torques.
  const Vec4 scale(4.0 * T_max, 2.0 * T_max * arm_length, 2.0 * T_max * arm_length,
                   4.0 * p.rotor_torque_max);
  const Mixer mixer(arm_length, p.rotor_torque_max / T_max);
  mixer_ = mixer.matrix();
  mix_ = mixer_.inverse() * scale.asDiagonal() / T_max;
  effect_ = mix_.inverse();
  rate_p_ = Vec3(p.MC_ROLLRATE_P * p.MC_ROLLRATE_K, p.MC_PITCHRATE_P * p.MC_PITCHRATE_K,
                 p.MC_YAWRATE_P * p.MC_YAWRATE_K);
  rate_i_ = Vec3(p.MC_ROLLRATE_I * p.MC_ROLLRATE_K, p.MC_PITCHRATE_I * p.MC_PITCHRATE_K,
                 p.MC_YAWRATE_I * p.MC_YAWRATE_K);
  rate_d_ = Vec3(p.MC_ROLLRATE_D * p.MC_ROLLRATE_K, p.MC_PITCHRATE_D * p.MC_PITCHRATE_K,
                 p.MC_YAWRATE_D * p.MC_YAWRATE_K);
  rate_ff_ = Vec3(p.MC_ROLLRATE_FF, p.MC_PITCHRATE_FF, p.MC_YAWRATE_FF);
  rate_int_lim_ = Vec3(p.MC_RR_INT_LIM, p.MC_PR_INT_LIM, p.MC_YR_INT_LIM);
  rate_max_ = Vec3(p.MC_ROLLRATE_MAX, p.MC_PITCHRATE_MAX, p.MC_YAWRATE_MAX) * kDeg;
  // The yaw gain is pre-divided by the yaw weight (the yaw error it sees is scaled by it).
  att_p_ = Vec3(p.MC_ROLL_P, p.MC_PITCH_P,
                p.MC_YAW_WEIGHT > 1e-4 ? p.MC_YAW_P / p.MC_YAW_WEIGHT : p.MC_YAW_P);
  // The state in the order of Px4State's offsets.
  for (auto [name, unit, text] :
       {std::tuple{"vel_int", "m/s^2", "velocity integrator (normalised thrust in v1.5 mode)"},
        {"vel_prev", "m/s", "velocity the last position loop saw (D term)"},
        {"vel_dot", "m/s^2", "low-passed velocity derivative (MPC_VELD_LP)"},
        {"thr_sp", "1", "held normalised thrust vector set-point in N (up is -z)"},
        {"rate_sp", "rad/s", "held body-rate set-point in B"},
        {"rate_int", "1", "body-rate integrator (normalised torque)"},
        {"rate_prev", "rad/s", "body rate the last tick saw (D term)"},
        {"rate_dot", "rad/s^2", "low-passed body-rate derivative (IMU_DGYRO_CUTOFF)"}})
    state_.add<3>(name, unit, text);
  state_.add<1>("yaw_torque", "1", "low-passed normalised yaw torque (MC_YAW_TQ_CUTOFF)");
  assert(state_.find("rate_dot")->offset == Px4State::kRateDot && state_.size() == Px4State::kSize);
  ids_.thr_sp =
      log_.add<3>("thr_sp", "1", "held normalised thrust vector set-point in N (up is -z)");
  ids_.vel_int =
      log_.add<3>("vel_int", "m/s^2", "velocity integrator (normalised thrust in v1.5 mode)");
  ids_.rate_sp = log_.add<3>("rate_sp", "rad/s", "held body-rate set-point in B");
  ids_.rate_int = log_.add<3>("rate_int", "1", "body-rate integrator (normalised torque)");
  ids_.torque_sp =
      log_.add<3>("torque_sp", "1", "normalised torque demanded by the rate loop (yaw low-passed)");
  ids_.motors = log_.add<4>("motors", "1", "normalised rotor thrusts after allocation, in [0, 1]");
  ids_.saturation =
      log_.add<3>("saturation", "1", "allocation saturation per axis: +1 upper, -1 lower, 0 none");
  // The rest of the state after the tick (with thr_sp, vel_int, rate_sp, rate_int above: all of
  // it), so that eval-controller --trace restores the law's state at a sample.
  ids_.vel_prev = log_.add<3>("vel_prev", "m/s", "velocity the last position loop saw (D term)");
  ids_.vel_dot = log_.add<3>("vel_dot", "m/s^2", "low-passed velocity derivative (MPC_VELD_LP)");
  ids_.rate_prev = log_.add<3>("rate_prev", "rad/s", "body rate the last tick saw (D term)");
  ids_.rate_dot =
      log_.add<3>("rate_dot", "rad/s^2", "low-passed body-rate derivative (IMU_DGYRO_CUTOFF)");
  ids_.yaw_torque =
      log_.add<1>("yaw_torque", "1", "low-passed normalised yaw torque (MC_YAW_TQ_CUTOFF)");
}

std::vector<std::pair<std::string, double>> Px4Controller::constants() const {
  return {{"hover_thrust", hover_},
          {"thrust_unit_N", 4.0 * p_.rotor_thrust_max},
          {"roll_pitch_unit_Nm", (mixer_ * mix_)(1, 1) * p_.rotor_thrust_max},
          {"yaw_unit_Nm", (mixer_ * mix_)(3, 3) * p_.rotor_thrust_max},
          {"position_loop_ticks", n_pos_},
          {"attitude_loop_ticks", n_att_}};
}

void Px4Controller::initial_state(double, const Measurement& y, std::span<double> x0) const {
  std::fill(x0.begin(), x0.end(), 0.0);
  put3(x0, Px4State::kVelPrev, y.v);
  put3(x0, Px4State::kThrSp, Vec3(0.0, 0.0, -hover_));
  put3(x0, Px4State::kRatePrev, y.omega);
}

void Px4Controller::velocity_to_acceleration_thrust(const Vec3& vel_sp, const Vec3& acc_ff,
                                                    const Measurement& y, const Vec3& vel_dot,
                                                    const Vec3& vel_int, Px4PositionOut& o) const {
  const double g = model_.g, T_h = hover_, T_min = p_.MPC_THR_MIN, T_max = p_.MPC_THR_MAX;
  const double h_pos = n_pos_ * h_;
  const Vec3 kp(p_.MPC_XY_VEL_P_ACC, p_.MPC_XY_VEL_P_ACC, p_.MPC_Z_VEL_P_ACC);
  const Vec3 ki(p_.MPC_XY_VEL_I_ACC, p_.MPC_XY_VEL_I_ACC, p_.MPC_Z_VEL_I_ACC);
  const Vec3 kd(p_.MPC_XY_VEL_D_ACC, p_.MPC_XY_VEL_D_ACC, p_.MPC_Z_VEL_D_ACC);
  Vec3 e_v = vel_sp - y.v;
  o.acc_sp = acc_ff + kp.cwiseProduct(e_v) + vel_int - kd.cwiseProduct(vel_dot);
  // Acceleration -> thrust: the tilt from the horizontal acceleration only (decoupled), the
  // collective from the vertical one, normalised by the hover thrust.
  const Vec3 body_z =
      limit_tilt(Vec3(-o.acc_sp.x(), -o.acc_sp.y(), g).normalized(), p_.MPC_TILTMAX_AIR * kDeg);
  const double T_z = o.acc_sp.z() * T_h / g - T_h;
  const double collective = std::min(T_z / body_z.z(), -T_min);
  Vec3 thr = body_z * collective;
  // Vertical anti-windup: no integration into a saturated collective.
  if (p_.anti_windup &&
      ((thr.z() >= -T_min && e_v.z() >= 0.0) || (thr.z() <= -T_max && e_v.z() <= 0.0)))
    e_v.z() = 0.0;
  // Vertical first, keeping a horizontal margin; then what is left horizontally.
  const double thr_xy_norm = thr.head<2>().norm();
  const double xy_reserved = std::min(thr_xy_norm, p_.MPC_THR_XY_MARG);
  thr.z() = std::max(thr.z(), -std::sqrt(T_max * T_max - xy_reserved * xy_reserved));
  const double xy_max = std::sqrt(std::max(0.0, T_max * T_max - thr.z() * thr.z()));
  if (thr_xy_norm > xy_max) thr.head<2>() *= xy_max / thr_xy_norm;
  // Horizontal tracking anti-windup: feed back what the saturation removed.
  if (p_.anti_windup) {
    const Eigen::Vector2d a_sp = o.acc_sp.head<2>();
    const Eigen::Vector2d a_prod = thr.head<2>() * (g / T_h);
    const Eigen::Vector2d a_lim = a_sp.squaredNorm() > a_prod.squaredNorm() ? a_prod : a_sp;
    e_v.head<2>() -= (2.0 / p_.MPC_XY_VEL_P_ACC) * (a_sp - a_lim);
  }
  o.vel_int = vel_int + ki.cwiseProduct(e_v) * h_pos;
  o.vel_int.z() = std::clamp(o.vel_int.z(), -g, g);
  o.thr_sp = thr;
}

void Px4Controller::velocity_to_thrust_v15(const Vec3& vel_sp, const Measurement& y,
                                           const Vec3& vel_dot, const Vec3& vel_int,
                                           Px4PositionOut& o) const {
  const double T_min = p_.MPC_THR_MIN, T_max = p_.MPC_THR_MAX, h_pos = n_pos_ * h_;
  const Vec3 kp(p_.MPC_XY_VEL_P_ACC, p_.MPC_XY_VEL_P_ACC, p_.MPC_Z_VEL_P_ACC);
  const Vec3 ki(p_.MPC_XY_VEL_I_ACC, p_.MPC_XY_VEL_I_ACC, p_.MPC_Z_VEL_I_ACC);
  const Vec3 kd(p_.MPC_XY_VEL_D_ACC, p_.MPC_XY_VEL_D_ACC, p_.MPC_Z_VEL_D_ACC);
  const Vec3 e_v = vel_sp - y.v;
  // The PID's output is the thrust vector; the hover thrust is its vertical offset (v1.5 started
  // its z integrator at -MPC_THR_HOVER instead; the same sum).
  Vec3 thr = Vec3(0.0, 0.0, -hover_) + kp.cwiseProduct(e_v) + vel_int - kd.cwiseProduct(vel_dot);
  bool sat_xy = false, sat_z = false;
  if (-thr.z() < T_min) {
    thr.z() = -T_min;
    sat_z = true;
  }
  const double xy_tilt_max = -thr.z() * std::tan(p_.MPC_TILTMAX_AIR * kDeg);
  const double thr_xy_norm = thr.head<2>().norm();
  if (thr_xy_norm > xy_tilt_max) {
    thr.head<2>() *= xy_tilt_max / thr_xy_norm;
    sat_xy = true;
  }
  if (thr.norm() > T_max) {
    if (-thr.z() >= T_max) {  // z priority: all of T_max vertical
      thr = Vec3(0.0, 0.0, -T_max);
      sat_xy = sat_z = true;
    } else {
      const double xy_max = std::sqrt(T_max * T_max - thr.z() * thr.z());
      thr.head<2>() *= xy_max / thr.head<2>().norm();
      sat_xy = true;
    }
  }
  o.acc_sp.setZero();  // no acceleration stage in this structure
  o.vel_int = vel_int;
  const Vec3 step = ki.cwiseProduct(e_v) * h_pos;
  if (!(p_.anti_windup && sat_xy)) o.vel_int.head<2>() += step.head<2>();
  if (!(p_.anti_windup && sat_z)) o.vel_int.z() += step.z();
  o.thr_sp = thr;
}

Px4PositionOut Px4Controller::position_loop(const Measurement& y, const ReferenceSample& ref,
                                            std::span<const double> x) const {
  const double h_pos = n_pos_ * h_;
  Px4PositionOut o;
  // Position P with the reference's velocity fed forward; speed limits (P term first).
  const Vec3 e_p = ref.d[0] - y.p;
  const Vec3 v_p(p_.MPC_XY_P * e_p.x(), p_.MPC_XY_P * e_p.y(), p_.MPC_Z_P * e_p.z());
  o.vel_sp.head<2>() = constrain_xy(v_p.head<2>(), ref.d[1].head<2>(), p_.MPC_XY_VEL_MAX);
  o.vel_sp.z() = std::clamp(v_p.z() + ref.d[1].z(), -p_.MPC_Z_VEL_MAX_UP, p_.MPC_Z_VEL_MAX_DN);
  // D term: the measured velocity's derivative, low-passed.
  const Vec3 dv = (y.v - get3(x, Px4State::kVelPrev)) / h_pos;
  const Vec3 vel_dot_prev = get3(x, Px4State::kVelDot);
  o.vel_dot = vel_dot_prev + lowpass_alpha(h_pos, p_.MPC_VELD_LP) * (dv - vel_dot_prev);
  const Vec3 vel_int = get3(x, Px4State::kVelInt);
  if (p_.velocity_output == Px4Params::VelocityOutput::kAcceleration)
    velocity_to_acceleration_thrust(o.vel_sp, ref.d[2], y, o.vel_dot, vel_int, o);
  else
    velocity_to_thrust_v15(o.vel_sp, y, o.vel_dot, vel_int, o);
  return o;
}

Mat3 Px4Controller::attitude_setpoint(const Vec3& thr_sp) const {
  const double n = thr_sp.norm();
  const Vec3 z_B = n > 1e-9 ? Vec3(-thr_sp / n) : kN3;
  const Vec3 y_C(-std::sin(p_.yaw_sp), std::cos(p_.yaw_sp), 0.0);
  const Vec3 x_B = y_C.cross(z_B).normalized();
  const Vec3 y_B = z_B.cross(x_B);
  Mat3 R;
  R << x_B, y_B, z_B;
  return R;
}

Vec3 Px4Controller::attitude_loop(const Mat3& R, const Mat3& R_sp) const {
  const Quat q(R);
  const Quat qd(R_sp);
  // Reduced attitude: the shortest rotation taking the current body z onto the desired one.
  const Vec3 e_z = R.col(2), e_z_d = R_sp.col(2);
  Quat qd_red = e_z.dot(e_z_d) < -1.0 + 1e-10 ? qd : Quat::FromTwoVectors(e_z, e_z_d) * q;
  // The remaining rotation about body z, scaled by the yaw weight.
  Quat q_mix = qd_red.conjugate() * qd;
  if (q_mix.w() < 0.0) q_mix.coeffs() = -q_mix.coeffs();
  const double w = std::clamp(q_mix.w(), -1.0, 1.0), z = std::clamp(q_mix.z(), -1.0, 1.0);
  const double yw = std::clamp(p_.MC_YAW_WEIGHT, 0.0, 1.0);
  const Quat yaw_part(std::cos(yw * std::acos(w)), 0.0, 0.0, std::sin(yw * std::asin(z)));
  const Quat qd_weighted = qd_red * yaw_part;
  Quat qe = q.conjugate() * qd_weighted;
  if (qe.w() < 0.0) qe.coeffs() = -qe.coeffs();
  const Vec3 e = 2.0 * qe.vec();
  Vec3 rate_sp = att_p_.cwiseProduct(e);
  for (int i = 0; i < 3; ++i) rate_sp[i] = std::clamp(rate_sp[i], -rate_max_[i], rate_max_[i]);
  return rate_sp;
}

Px4Allocation Px4Controller::allocate(double thrust, const Vec3& torque) const {
  Px4Allocation a;
  Vec4 m;
  if (p_.desaturate) {
    // Airmode off, in PX4's order: mix without yaw; the collective may only be lowered to make
    // room, then roll and pitch are reduced; yaw is mixed last and reduced until the rotors fit
    // [0, 1 + kYawMargin] (yaw keeps some authority at full thrust), and the collective is then
    // lowered to bring the rotors back into [0, 1].
    m = mix_ * Vec4(thrust, torque.x(), torque.y(), 0.0);
    desaturate_along(mix_.col(0), true, m);
    desaturate_along(mix_.col(1), false, m);
    desaturate_along(mix_.col(2), false, m);
    m += mix_.col(3) * torque.z();
    desaturate_along(mix_.col(3), false, m, 0.0, 1.0 + kYawMargin);
    desaturate_along(mix_.col(0), true, m);
  } else {
    m = mix_ * Vec4(thrust, torque.x(), torque.y(), torque.z());
  }
  a.motors = m.cwiseMax(0.0).cwiseMin(1.0);
  const Vec4 delivered = effect_ * a.motors;
  a.thrust = delivered[0];
  a.torque = delivered.tail<3>();
  for (int k = 0; k < 3; ++k) {
    const double unallocated = torque[k] - a.torque[k];
    a.saturation[k] = unallocated > 1e-6 ? 1 : (unallocated < -1e-6 ? -1 : 0);
  }
  return a;
}

ControlCommand Px4Controller::wrench(const Vec4& motors) const {
  const Vec4 w = mixer_ * (motors * p_.rotor_thrust_max);
  ControlCommand c;
  c.thrust = w[0];
  c.torque = w.tail<3>();
  return c;
}

Vec3 Px4Controller::rate_torque(const Vec3& rate_sp, const Vec3& omega, const Vec3& omega_dot,
                                const Vec3& rate_int) const {
  const Vec3 e = rate_sp - omega;
  return rate_p_.cwiseProduct(e) + rate_int - rate_d_.cwiseProduct(omega_dot) +
         rate_ff_.cwiseProduct(rate_sp);
}

Vec3 Px4Controller::next_rate_integral(const Vec3& rate_sp, const Vec3& omega, const Vec3& rate_int,
                                       const std::array<int, 3>& saturation) const {
  Vec3 next = rate_int;
  for (int k = 0; k < 3; ++k) {
    double e = rate_sp[k] - omega[k];
    // Frozen in the direction the allocation cannot follow.
    if (p_.anti_windup && saturation[k] > 0) e = std::min(e, 0.0);
    if (p_.anti_windup && saturation[k] < 0) e = std::max(e, 0.0);
    // Less integration at large errors: gain scaled by max(0, 1 - (e / 400 deg/s)^2).
    const double r = e / (400.0 * kDeg);
    const double factor = std::max(0.0, 1.0 - r * r);
    next[k] =
        std::clamp(rate_int[k] + factor * rate_i_[k] * e * h_, -rate_int_lim_[k], rate_int_lim_[k]);
  }
  return next;
}

ControllerStatus Px4Controller::evaluate(double t, const Measurement& y, const ReferenceSample& ref,
                                         std::span<const double> x, std::span<double> x_next,
                                         ControlCommand& cmd, ChannelValues* log) const {
  std::copy(x.begin(), x.end(), x_next.begin());
  cmd = ControlCommand{};
  bool finite = y.p.allFinite() && y.v.allFinite() && y.R.allFinite() && y.omega.allFinite() &&
                std::isfinite(t);
  for (const auto& d : ref.d) finite = finite && d.allFinite();
  for (double xi : x) finite = finite && std::isfinite(xi);
  if (!finite) {
    if (log) log->set_all_zero();
    return ControllerStatus::kNonFiniteInput;
  }

  const long long k = std::llround(t / h_);
  if (k % n_pos_ == 0) {
    const Px4PositionOut o = position_loop(y, ref, x);
    put3(x_next, Px4State::kVelInt, o.vel_int);
    put3(x_next, Px4State::kVelPrev, y.v);
    put3(x_next, Px4State::kVelDot, o.vel_dot);
    put3(x_next, Px4State::kThrSp, o.thr_sp);
  }
  const Vec3 thr_sp = get3(x_next, Px4State::kThrSp);
  if (k % n_att_ == 0)
    put3(x_next, Px4State::kRateSp, attitude_loop(y.R, attitude_setpoint(thr_sp)));
  const Vec3 rate_sp = get3(x_next, Px4State::kRateSp);

  // Body-rate PID; D on the low-passed derivative of the measured rate.
  const Vec3 d_omega = (y.omega - get3(x, Px4State::kRatePrev)) / h_;
  const Vec3 omega_dot_prev = get3(x, Px4State::kRateDot);
  const Vec3 omega_dot =
      omega_dot_prev + lowpass_alpha(h_, p_.IMU_DGYRO_CUTOFF) * (d_omega - omega_dot_prev);
  const Vec3 rate_int = get3(x, Px4State::kRateInt);
  Vec3 torque = rate_torque(rate_sp, y.omega, omega_dot, rate_int);
  const double yaw_prev = x[Px4State::kYawTorque];
  torque.z() = yaw_prev + lowpass_alpha(h_, p_.MC_YAW_TQ_CUTOFF) * (torque.z() - yaw_prev);
  const Px4Allocation a = allocate(thr_sp.norm(), torque);
  put3(x_next, Px4State::kRateInt, next_rate_integral(rate_sp, y.omega, rate_int, a.saturation));
  put3(x_next, Px4State::kRatePrev, y.omega);
  put3(x_next, Px4State::kRateDot, omega_dot);
  x_next[Px4State::kYawTorque] = torque.z();
  cmd = wrench(a.motors);
  cmd.rotors.count = 4;
  for (int j = 0; j < 4; ++j) cmd.rotors.value[static_cast<std::size_t>(j)] = a.motors[j];

  if (log) {
    const std::span<const double> xn(x_next);
    log->set(ids_.thr_sp, get3(xn, Px4State::kThrSp));
    log->set(ids_.vel_int, get3(xn, Px4State::kVelInt));
    log->set(ids_.rate_sp, get3(xn, Px4State::kRateSp));
    log->set(ids_.rate_int, get3(xn, Px4State::kRateInt));
    log->set(ids_.torque_sp, torque);
    log->set(ids_.motors, a.motors);
    log->set(ids_.saturation, Vec3(a.saturation[0], a.saturation[1], a.saturation[2]));
    log->set(ids_.vel_prev, get3(xn, Px4State::kVelPrev));
    log->set(ids_.vel_dot, get3(xn, Px4State::kVelDot));
    log->set(ids_.rate_prev, get3(xn, Px4State::kRatePrev));
    log->set(ids_.rate_dot, get3(xn, Px4State::kRateDot));
    log->set(ids_.yaw_torque, x_next[Px4State::kYawTorque]);
  }
  return ControllerStatus::kOk;
}

std::unique_ptr<Controller> make_px4_controller(const ControllerParams& p,
                                                const VehicleParams& plant) {
  return std::make_unique<Px4Controller>(p.px4(), resolve_model(p, plant), plant.arm_length, p.rate,
                                         p.loop_rates.position, p.loop_rates.attitude);
}

}  // namespace dobibs
