#include "dobibs/core/plant.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace dobibs {

Mixer::Mixer(double L, double c) {
  // Rotor positions in B at 45 deg off the axes: r = L [cos phi, sin phi, 0].
  const double a = L / std::sqrt(2.0);
  const double rx[4] = {a, -a, a, -a};
  const double ry[4] = {a, -a, -a, a};
  const double spin[4] = {1.0, 1.0, -1.0, -1.0};
  for (int i = 0; i < 4; ++i) {
    // Force -f b3 at r gives torque r x (-f n3) = f [-r_y, r_x, 0].
    M_(0, i) = 1.0;
    M_(1, i) = -ry[i];
    M_(2, i) = rx[i];
    M_(3, i) = spin[i] * c;
  }
  M_inv_ = M_.inverse();
}

namespace {
/// The largest k in [0, 1] with base + k d in [0, f_max] per rotor, for base within the box.
double largest_fitting_step(const Vec4& base, const Vec4& d, double f_max) {
  double k = 1.0;
  for (int i = 0; i < 4; ++i) {
    if (d[i] > 0.0)
      k = std::min(k, (f_max - base[i]) / d[i]);
    else if (d[i] < 0.0)
      k = std::min(k, base[i] / -d[i]);
  }
  return std::max(k, 0.0);
}
}  // namespace

Vec4 Mixer::allocate_thrust_priority(double T, const Vec3& tau, double f_max) const {
  const Vec4 exact = allocate(T, tau);
  if ((exact.array() >= 0.0).all() && (exact.array() <= f_max).all()) return exact;
  // The columns of M^-1: the rotor thrusts of one unit of T, tau_x, tau_y, tau_z each.
  const double Tc = std::clamp(T, 0.0, 4.0 * f_max);
  const Vec4 f0 = M_inv_.col(0) * Tc;  // within [0, f_max]: T/4 each
  const Vec4 rp = M_inv_.col(1) * tau.x() + M_inv_.col(2) * tau.y();
  const Vec4 yaw = M_inv_.col(3) * tau.z();
  Vec4 f;
  const double s = largest_fitting_step(f0, rp, f_max);
  if (s >= 1.0) {
    const Vec4 f_rp = f0 + rp;
    f = f_rp + largest_fitting_step(f_rp, yaw, f_max) * yaw;  // yaw last
  } else {
    f = f0 + s * rp;  // yaw dropped, roll/pitch scaled
  }
  return f.cwiseMax(0.0).cwiseMin(f_max);  // rounding only
}

Plant::Plant(const VehicleParams& vehicle, const ActuatorParams& actuator,
             const DisturbanceParams& disturbance)
    : vehicle_(vehicle),
      actuator_(actuator),
      disturbance_(disturbance),
      mixer_(vehicle.arm_length, actuator.max_reaction_torque / actuator.max_rotor_thrust) {
  layout_.rotors = actuator.model == ActuatorParams::Model::kRotors;
  aero_ = disturbance.aero.enabled();
}

Vec3 Plant::disturbance(const Vec3& v, const Vec3& wind) const {
  return std::visit([&](const auto& m) { return m.d_f(v, wind); }, disturbance_.model);
}

Vec3 Plant::aero_force(const Mat3& R, double T, const Vec3& v, const Vec3& wind) const {
  const AeroParams& c = disturbance_.aero;
  const Vec3 a = wind - v;             // relative air velocity (N)
  const Vec3 a_B = R.transpose() * a;  // ... in B
  const Vec3 b3 = R.col(2);
  // Parasitic drag per body axis: R (c o a_B + k o a_B |a_B|).
  Vec3 F = R * (c.parasitic_linear.cwiseProduct(a_B) +
                c.parasitic_quadratic.cwiseProduct(a_B) * a_B.norm());
  // Rotor drag (H-force) in the rotor plane, proportional to the thrust.
  const double a_axial = b3.dot(a);
  const Vec3 a_plane = a - a_axial * b3;
  F += c.rotor_drag * T * a_plane;
  // Thrust change: translational lift (in-plane airspeed) and axial inflow; thrust acts along -b3.
  const double dT = c.translational_lift * a_plane.squaredNorm() - c.axial_inflow * T * a_axial;
  F -= dT * b3;
  return F;
}

Vec4 Plant::rotor_commands(const ActuatorInput& in) const {
  // Thrust-map error: the total thrust the vehicle makes is s u + b ("error in thrust scaling").
  const double T = actuator_.thrust_scale * in.thrust + actuator_.thrust_bias;
  if (actuator_.allocation == ActuatorParams::Allocation::kThrustPriority)
    return mixer_.allocate_thrust_priority(T, in.torque, actuator_.max_rotor_thrust);
  Vec4 f = mixer_.allocate(T, in.torque);
  for (int i = 0; i < 4; ++i) f[i] = std::clamp(f[i], 0.0, actuator_.max_rotor_thrust);
  return f;
}

void Plant::derivative(std::span<const double> x, const ActuatorInput& in, const Vec3& wind,
                       std::span<double> dx, PlantOutputs* out) const {
  if (!layout_.rotors) return derivative_impl(x, nullptr, in, wind, dx, out);
  const Vec4 f_cmd = rotor_commands(in);
  derivative_impl(x, &f_cmd, in, wind, dx, out);
}

void Plant::derivative_rotors(std::span<const double> x, const Vec4& f_cmd, const Vec3& wind,
                              std::span<double> dx, PlantOutputs* out) const {
  const Vec4 f_sat = f_cmd.cwiseMax(0.0).cwiseMin(actuator_.max_rotor_thrust);
  derivative_impl(x, &f_sat, ActuatorInput{0.0, Vec3::Zero()}, wind, dx, out);
}

void Plant::derivative_impl(std::span<const double> x, const Vec4* f_command,
                            const ActuatorInput& in, const Vec3& wind, std::span<double> dx,
                            PlantOutputs* out) const {
  using L = PlantLayout;
  assert(x.size() >= static_cast<std::size_t>(layout_.size()) && "plant state too short");
  assert(dx.size() >= static_cast<std::size_t>(layout_.size()) && "plant derivative too short");
  const Eigen::Map<const Vec3> v(x.data() + L::kV);
  const Eigen::Map<const Vec3> omega(x.data() + L::kW);
  const double* qp = x.data() + L::kQ;
  const double qn2 = qp[0] * qp[0] + qp[1] * qp[1] + qp[2] * qp[2] + qp[3] * qp[3];
  const Quat q(qp[0], qp[1], qp[2], qp[3]);
  const Mat3 R = q.normalized().toRotationMatrix();

  double T;
  Vec3 tau;
  Vec4 f_cmd = Vec4::Zero(), f = Vec4::Zero();
  if (layout_.rotors && f_command) {
    f_cmd = *f_command;
    f = Eigen::Map<const Vec4>(x.data() + L::kF);
    const Vec4 w = mixer_.wrench(f);
    T = w[0];
    tau = w.tail<3>();
    // jMAVSim: the reaction torque follows the command, not the lagged thrust.
    if (actuator_.reaction_from_command) tau.z() = mixer_.matrix().row(3).dot(f_cmd);
    // Rotor lag: f' = (f_cmd - f) / tau_m.
    Eigen::Map<Vec4>(dx.data() + L::kF) = (f_cmd - f) / actuator_.time_constant;
  } else {
    T = actuator_.thrust_scale * in.thrust + actuator_.thrust_bias;
    tau = in.torque;
  }
  Vec3 d_f = disturbance(v, wind);
  if (aero_) d_f += aero_force(R, T, v, wind);
  const double m = vehicle_.mass;
  const Vec3& J = vehicle_.inertia;

  // (1a) p' = v; (1b) m v' = m g n3 - T R n3 + d_f.
  Eigen::Map<Vec3>(dx.data() + L::kP) = v;
  Eigen::Map<Vec3>(dx.data() + L::kV) = vehicle_.gravity * kN3 + (d_f - T * R.col(2)) / m;
  // (1c) in quaternions: q' = 1/2 q (x) [0, omega], plus a drift correction towards |q| = 1.
  const double w0 = omega.x(), w1 = omega.y(), w2 = omega.z();
  const double lam = 0.5 * kQuatStabilisation * (1.0 - qn2);
  dx[L::kQ + 0] = 0.5 * (-qp[1] * w0 - qp[2] * w1 - qp[3] * w2) + lam * qp[0];
  dx[L::kQ + 1] = 0.5 * (qp[0] * w0 + qp[2] * w2 - qp[3] * w1) + lam * qp[1];
  dx[L::kQ + 2] = 0.5 * (qp[0] * w1 - qp[1] * w2 + qp[3] * w0) + lam * qp[2];
  dx[L::kQ + 3] = 0.5 * (qp[0] * w2 + qp[1] * w1 - qp[2] * w0) + lam * qp[3];
  // (1d) J omega' = -omega x J omega + tau.
  const Vec3 Jw = J.cwiseProduct(omega);
  Eigen::Map<Vec3>(dx.data() + L::kW) = (tau - omega.cross(Jw)).cwiseQuotient(J);

  if (out) {
    out->rotor_command = f_cmd;
    out->rotor_thrust = f;
    out->thrust = T;
    out->torque = tau;
    out->d_f = d_f;
  }
}

void Plant::make_state(const Vec3& p, const Vec3& v, const Mat3& R, const Vec3& omega,
                       const ActuatorInput& in, std::span<double> x) const {
  using L = PlantLayout;
  assert(x.size() >= static_cast<std::size_t>(layout_.size()) && "plant state too short");
  Eigen::Map<Vec3>(x.data() + L::kP) = p;
  Eigen::Map<Vec3>(x.data() + L::kV) = v;
  const Quat q(R);
  x[L::kQ] = q.w();
  x[L::kQ + 1] = q.x();
  x[L::kQ + 2] = q.y();
  x[L::kQ + 3] = q.z();
  Eigen::Map<Vec3>(x.data() + L::kW) = omega;
  if (layout_.rotors) Eigen::Map<Vec4>(x.data() + L::kF) = rotor_commands(in);
}

void Plant::project(std::span<double> x) const {
  assert(x.size() >= static_cast<std::size_t>(layout_.size()) && "plant state too short");
  Eigen::Map<Vec4> q(x.data() + PlantLayout::kQ);
  q.normalize();
}

}  // namespace dobibs
