#include "dobibs/core/controllers/se3_controller.hpp"

#include <algorithm>
#include <cmath>

namespace dobibs {

void unit_vector_derivatives(const Vec3& a, const Vec3& a_dot, const Vec3& a_ddot, Vec3& u,
                             Vec3& u_dot, Vec3& u_ddot) {
  // n = |a|, u = a/n: n' = u.a', u' = (a' - u n')/n, n'' = u'.a' + u.a'',
  // u'' = (a'' - 2 u' n' - u n'')/n.
  const double n = a.norm();
  u = a / n;
  const double n_dot = u.dot(a_dot);
  u_dot = (a_dot - u * n_dot) / n;
  const double n_ddot = u_dot.dot(a_dot) + u.dot(a_ddot);
  u_ddot = (a_ddot - 2.0 * u_dot * n_dot - u * n_ddot) / n;
}

Vec3 vee(const Mat3& S) { return Vec3(S(2, 1), S(0, 2), S(1, 0)); }

Se3Controller::Se3Controller(const Se3Params& p, const RigidBodyModel& model, double arm_length)
    : p_(p),
      model_(model),
      b1d_(std::cos(p.psi_d), std::sin(p.psi_d), 0.0),
      mixer_(arm_length, p.rotor_torque_max / p.rotor_thrust_max) {
  e_x_ = log_.add<3>("e_x", "m", "position error x - x_d in N");
  e_v_ = log_.add<3>("e_v", "m/s", "velocity error v - x_d' in N");
  e_R_ = log_.add<3>("e_R", "1", "attitude error 1/2 (R_c^T R - R^T R_c)^v");
  e_Omega_ = log_.add<3>("e_Omega", "rad/s", "body-rate error Omega - R^T R_c Omega_c in B");
  Omega_c_ = log_.add<3>("Omega_c", "rad/s", "commanded body rate (R_c^T R_c')^v, exact from jerk");
  Omega_c_dot_ =
      log_.add<3>("Omega_c_dot", "rad/s^2", "commanded body acceleration, exact from snap");
  f_ = log_.add<1>("f", "N", "thrust f = -A . R e3 along -b3");
}

void Se3Controller::translational(const Measurement& y, const ReferenceSample& ref,
                                  Se3Terms& t) const {
  const double m = model_.m, g = model_.g;
  const Vec3& kx = p_.k_x;
  const Vec3& kv = p_.k_v;
  const Vec3 b3 = y.R.col(2);
  const Vec3 b3_dot = y.R * Vec3(y.omega.y(), -y.omega.x(), 0.0);  // R Omega^ e3
  t.e_x = y.p - ref.d[0];
  t.e_v = y.v - ref.d[1];
  t.A = -kx.cwiseProduct(t.e_x) - kv.cwiseProduct(t.e_v) - m * g * kN3 + m * ref.d[2];
  t.f = -t.A.dot(b3);
  // The collective floor: past it f is held, so f' = 0 (and e_a below sees the floored f).
  t.floored = p_.min_collective > 0.0 && t.f < p_.min_collective;  // 0: no floor
  if (t.floored) t.f = p_.min_collective;
  // Along the model (no disturbance): e_v' = e_a = g e3 - (f/m) b3 - x_d''.
  t.e_a = g * kN3 - (t.f / m) * b3 - ref.d[2];
  t.A_dot = -kx.cwiseProduct(t.e_v) - kv.cwiseProduct(t.e_a) + m * ref.d[3];
  t.f_dot = t.floored ? 0.0 : -t.A_dot.dot(b3) - t.A.dot(b3_dot);
  t.e_a_dot = -(t.f_dot / m) * b3 - (t.f / m) * b3_dot - ref.d[3];
  t.A_ddot = -kx.cwiseProduct(t.e_a) - kv.cwiseProduct(t.e_a_dot) + m * ref.d[4];
}

bool Se3Controller::commanded_attitude(Se3Terms& t) const {
  const Vec3 C = (-t.A).normalized().cross(b1d_);
  if (!(t.A.norm() > 1e-9) || !(C.norm() > 1e-9)) return false;
  Vec3 b3c, b3c_dot, b3c_ddot;
  unit_vector_derivatives(-t.A, -t.A_dot, -t.A_ddot, b3c, b3c_dot, b3c_ddot);
  // b1d is constant: (b3c x b1d)' = b3c' x b1d, (b3c x b1d)'' = b3c'' x b1d.
  Vec3 b2c, b2c_dot, b2c_ddot;
  unit_vector_derivatives(b3c.cross(b1d_), b3c_dot.cross(b1d_), b3c_ddot.cross(b1d_), b2c, b2c_dot,
                          b2c_ddot);
  const Vec3 b1c = b2c.cross(b3c);
  const Vec3 b1c_dot = b2c_dot.cross(b3c) + b2c.cross(b3c_dot);
  const Vec3 b1c_ddot = b2c_ddot.cross(b3c) + 2.0 * b2c_dot.cross(b3c_dot) + b2c.cross(b3c_ddot);
  t.R_c << b1c, b2c, b3c;
  t.R_c_dot << b1c_dot, b2c_dot, b3c_dot;
  t.R_c_ddot << b1c_ddot, b2c_ddot, b3c_ddot;
  // R_c' = R_c Omega_c^ and R_c'' = R_c (Omega_c^2 + Omega_c'^).
  t.Omega_c = vee(t.R_c.transpose() * t.R_c_dot);
  const Mat3 W = skew(t.Omega_c);
  t.Omega_c_dot = vee(t.R_c.transpose() * t.R_c_ddot - W * W);
  return true;
}

void Se3Controller::rotational(const Measurement& y, Se3Terms& t) const {
  const Mat3& R = y.R;
  const Vec3& W = y.omega;
  const Mat3 RtRc = R.transpose() * t.R_c;
  t.e_R = 0.5 * vee(t.R_c.transpose() * R - R.transpose() * t.R_c);
  t.e_Omega = W - RtRc * t.Omega_c;
  const Vec3& J = model_.J;
  t.M = -p_.k_R.cwiseProduct(t.e_R) - p_.k_Omega.cwiseProduct(t.e_Omega) +
        W.cross(J.cwiseProduct(W)) -
        J.cwiseProduct(skew(W) * RtRc * t.Omega_c - RtRc * t.Omega_c_dot);
}

void Se3Controller::allocate(const Se3Terms& t, ControlCommand& cmd) const {
  if (p_.allocation == Se3Params::Allocation::kPlant) {
    cmd.thrust = t.f;
    cmd.torque = t.M;
    return;
  }
  // At the top the collective gives way to roll/pitch (as PX4's mixer lowers it): a rotor that
  // roll/pitch would push past full thrust lowers the collective by its excess. Then thrust
  // priority: the (lowered) collective is kept, roll/pitch are scaled to fit, yaw gives way.
  // Where that leaves the lowest rotor below zero too, the collective stops where the roll/pitch
  // spread is centred in [0, f_max] (PX4's half-step), and never rises above f.
  const double f_max = p_.rotor_thrust_max;
  const Vec4 d = mixer_.allocate(0.0, Vec3(t.M.x(), t.M.y(), 0.0));  // roll/pitch per rotor
  double per_rotor = t.f / 4.0;
  const double excess = per_rotor + d.maxCoeff() - f_max;
  if (excess > 0.0) {
    const double lowered = per_rotor - excess;
    const double centred = 0.5 * (f_max - d.maxCoeff() - d.minCoeff());
    per_rotor =
        lowered + d.minCoeff() < 0.0 ? std::min(per_rotor, std::max(lowered, centred)) : lowered;
  }
  const Vec4 w = mixer_.wrench(mixer_.allocate_thrust_priority(4.0 * per_rotor, t.M, f_max));
  cmd.thrust = w[0];
  cmd.torque = w.tail<3>();
}

bool Se3Controller::terms(const Measurement& y, const ReferenceSample& ref, Se3Terms& t) const {
  translational(y, ref, t);
  if (!commanded_attitude(t)) return false;
  rotational(y, t);
  return true;
}

ControllerStatus Se3Controller::evaluate(double, const Measurement& y, const ReferenceSample& ref,
                                         std::span<const double>, std::span<double>,
                                         ControlCommand& cmd, ChannelValues* log) const {
  cmd = ControlCommand{};
  bool finite = y.p.allFinite() && y.v.allFinite() && y.R.allFinite() && y.omega.allFinite();
  for (const auto& d : ref.d) finite = finite && d.allFinite();
  Se3Terms t;
  const bool defined = finite && terms(y, ref, t);
  if (!defined) {
    if (log) log->set_all_zero();
    return finite ? ControllerStatus::kGuardViolated : ControllerStatus::kNonFiniteInput;
  }
  allocate(t, cmd);
  if (log) {
    log->set(e_x_, t.e_x);
    log->set(e_v_, t.e_v);
    log->set(e_R_, t.e_R);
    log->set(e_Omega_, t.e_Omega);
    log->set(Omega_c_, t.Omega_c);
    log->set(Omega_c_dot_, t.Omega_c_dot);
    log->set(f_, t.f);
  }
  return ControllerStatus::kOk;
}

std::unique_ptr<Controller> make_se3_controller(const ControllerParams& p,
                                                const VehicleParams& plant) {
  return std::make_unique<Se3Controller>(p.se3(), resolve_model(p, plant), plant.arm_length);
}

}  // namespace dobibs
