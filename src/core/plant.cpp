#include "dobibs/core/plant.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <type_traits>

namespace dobibs {

Plant::Plant(const VehicleParams& vehicle, const ActuatorParams& actuator,
             const DisturbanceParams& disturbance)
    : vehicle_(vehicle), model_(paper_vehicle(vehicle, actuator)), disturbance_(disturbance) {
  init();
}

VehicleModel paper_vehicle(const VehicleParams& vp, const ActuatorParams& a) {
  VehicleModel v = quad_x_vehicle(vp.mass, vp.inertia, vp.gravity, vp.arm_length,
                                  a.max_rotor_thrust, a.max_reaction_torque, a.time_constant);
  v.motor = a.model == ActuatorParams::Model::kRotors ? MotorModel::kThrustLag : MotorModel::kIdeal;
  v.allocation = a.allocation == ActuatorParams::Allocation::kThrustPriority
                     ? AllocationMethod::kThrustPriority
                     : AllocationMethod::kClip;
  v.thrust_scale = a.thrust_scale;
  v.thrust_bias = a.thrust_bias;
  v.reaction_from_command = a.reaction_from_command;
  return v;
}

Plant::Plant(const VehicleModel& vehicle, const DisturbanceParams& disturbance)
    : model_(vehicle), disturbance_(disturbance) {
  check_vehicle(model_);
  vehicle_.mass = model_.mass;
  vehicle_.inertia = model_.inertia.diagonal();
  vehicle_.gravity = model_.gravity;
  double arm = 0.0;
  for (const auto& r : model_.rotors) arm = std::max(arm, r.position.head<2>().norm());
  vehicle_.arm_length = arm;
  init();
}

void Plant::init() {
  const int n = model_.rotor_count();
  layout_.rotors = model_.motor != MotorModel::kIdeal;
  layout_.rotor_speed = model_.motor == MotorModel::kRotorSpeed;
  layout_.n_rotors = layout_.rotors ? n : 4;
  aero_ = disturbance_.aero.enabled();
  const Mat3& J = model_.inertia;
  diagonal_J_ = J(0, 1) == 0.0 && J(0, 2) == 0.0 && J(1, 0) == 0.0 && J(1, 2) == 0.0 &&
                J(2, 0) == 0.0 && J(2, 1) == 0.0;
  J_diag_ = J.diagonal();
  J_inv_ = J.inverse();
  if (n == 0) return;
  allocation_.emplace(model_.rotors);
  quad_ = n == 4;
  k_f_.resize(n);
  tau_up_.resize(n);
  tau_down_.resize(n);
  axes_.resize(3, n);
  moment_.resize(3, n);
  reaction_.resize(3, n);
  upright_ = true;
  for (int i = 0; i < n; ++i) {
    const RotorParams& r = model_.rotors[static_cast<std::size_t>(i)];
    k_f_[i] = r.thrust_coefficient;
    tau_up_[i] = r.time_constant;
    tau_down_[i] = r.tau_down();
    axes_.col(i) = r.axis;
    moment_.col(i) = r.position.cross(r.axis);
    reaction_.col(i) = -(r.spin * r.torque_ratio) * r.axis;
    upright_ = upright_ && r.axis == Vec3(0.0, 0.0, -1.0);
  }
  vehicle_aero_ = model_.aero.enabled();
  rotor_aero_ = model_.aero.rotor_terms();
  equal_lag_ = (tau_up_.array() == tau_up_[0]).all() && (tau_down_.array() == tau_up_[0]).all();
  if (quad_) {
    k_f4_ = Vec4(k_f_);
    lo4_ = Vec4(allocation_->min_thrust());
    hi4_ = Vec4(allocation_->max_thrust());
  }
  const auto col0 = allocation_->pseudo_inverse().col(0);
  const RotorVector& hi = allocation_->max_thrust();
  uniform_hover_ =
      (col0.array() - 1.0 / n).abs().maxCoeff() <= 1e-12 / n && (hi.array() == hi[0]).all();
}

const Mixer& Plant::mixer() const {
  assert(allocation_ && allocation_->mixer() && "Plant::mixer: not a four-rotor vehicle");
  return *allocation_->mixer();
}

const Allocation& Plant::allocation() const {
  assert(allocation_ && "Plant::allocation: a vehicle without rotors");
  return *allocation_;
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

void Plant::rotor_aero(const Mat3& R, const Vec3& omega, const Vec3& v, const Vec3& wind,
                       const RotorVector& Omega, Vec3& F_N, Vec3& M_B) const {
  const RotorAeroParams& c = model_.aero;
  const Vec3 u = R.transpose() * (v - wind);  // the vehicle's velocity through the air, B
  // Parasitic drag at the centre of mass: c_D o a_B |a_B| with a_B = -u.
  Vec3 F = -(c.frame_drag.cwiseProduct(u) * u.norm());
  Vec3 M = Vec3::Zero();
  if (c.rotor_terms()) {
    for (int i = 0; i < model_.rotor_count(); ++i) {
      const RotorParams& r = model_.rotors[static_cast<std::size_t>(i)];
      const Vec3 ui = u + omega.cross(r.position);  // hub velocity through the air
      const Vec3 u_par = ui.dot(r.axis) * r.axis;
      const Vec3 u_perp = ui - u_par;
      // H-force (rotor drag, induced inflow) and translational lift, both at the hub.
      const Vec3 Fi = -Omega[i] * (c.rotor_drag * u_perp + c.induced_inflow * u_par) +
                      c.translational_lift * u_perp.squaredNorm() * r.axis;
      F += Fi;
      M += r.position.cross(Fi) - c.flapping * Omega[i] * ui.cross(r.axis);
    }
  }
  F_N = R * F;
  M_B = M;
}

RotorVector Plant::rotor_thrust_commands(const ActuatorInput& in) const {
  if (quad_) return quad_commands(in);
  // Thrust-map error: the total thrust the vehicle makes is s u + b ("error in thrust scaling").
  const double T = model_.thrust_scale * in.thrust + model_.thrust_bias;
  return allocation_->allocate(T, in.torque, model_.allocation);
}

Vec4 Plant::quad_commands(const ActuatorInput& in) const {
  const double T = model_.thrust_scale * in.thrust + model_.thrust_bias;
  if (model_.allocation == AllocationMethod::kThrustPriority)
    return Vec4(allocation_->allocate_thrust_priority(T, in.torque));
  Vec4 f = allocation_->mixer()->allocate(T, in.torque);
  for (int i = 0; i < 4; ++i) f[i] = std::clamp(f[i], lo4_[i], hi4_[i]);
  return f;
}

Vec4 Plant::rotor_commands(const ActuatorInput& in) const {
  assert(quad_ && "Plant::rotor_commands: four rotors only (rotor_thrust_commands)");
  return quad_commands(in);
}

RotorVector Plant::rotor_thrusts(std::span<const double> x) const {
  const int n = layout_.n_rotors;
  const Eigen::Map<const RotorVector> xr(x.data() + PlantLayout::kF, n);
  if (!layout_.rotor_speed) return xr;
  return k_f_.cwiseProduct(xr.cwiseProduct(xr));
}

void Plant::set_rotor_thrusts(const RotorVector& f, std::span<double> x) const {
  assert(layout_.rotors && f.size() == layout_.n_rotors);
  Eigen::Map<RotorVector> xr(x.data() + PlantLayout::kF, layout_.n_rotors);
  if (layout_.rotor_speed)
    xr = f.cwiseQuotient(k_f_).cwiseSqrt();
  else
    xr = f;
}

RotorVector Plant::hover_rotor_thrusts() const {
  const int n = model_.rotor_count();
  const RotorVector& hi = allocation_->max_thrust();
  if (uniform_hover_) {
    RotorVector f(n);
    for (int i = 0; i < n; ++i) f[i] = std::min(model_.mass * model_.gravity / n, hi[i]);
    return f;
  }
  return allocation_->allocate_clip(model_.mass * model_.gravity, Vec3::Zero());
}

void Plant::derivative(std::span<const double> x, const ActuatorInput& in, const Vec3& wind,
                       std::span<double> dx, PlantOutputs* out) const {
  if (!layout_.rotors) return derivative_impl<Vec4>(x, nullptr, in, wind, dx, out);
  if (quad_) {
    const Vec4 f_cmd = quad_commands(in);
    return derivative_impl(x, &f_cmd, in, wind, dx, out);
  }
  const RotorVector f_cmd = rotor_thrust_commands(in);
  derivative_impl(x, &f_cmd, in, wind, dx, out);
}

void Plant::derivative_rotors(std::span<const double> x, const Vec4& f_cmd, const Vec3& wind,
                              std::span<double> dx, PlantOutputs* out) const {
  assert(quad_ && layout_.rotors && "Plant::derivative_rotors: four rotors only");
  const Vec4 f_sat = f_cmd.cwiseMax(lo4_).cwiseMin(hi4_);
  derivative_impl(x, &f_sat, ActuatorInput{0.0, Vec3::Zero()}, wind, dx, out);
}

void Plant::derivative_rotor_commands(std::span<const double> x, const RotorVector& f_cmd,
                                      const Vec3& wind, std::span<double> dx,
                                      PlantOutputs* out) const {
  assert(layout_.rotors && f_cmd.size() == layout_.n_rotors);
  if (quad_) return derivative_rotors(x, Vec4(f_cmd), wind, dx, out);
  const RotorVector f_sat =
      f_cmd.cwiseMax(allocation_->min_thrust()).cwiseMin(allocation_->max_thrust());
  derivative_impl(x, &f_sat, ActuatorInput{0.0, Vec3::Zero()}, wind, dx, out);
}

template <class Vec>
void Plant::derivative_impl(std::span<const double> x, const Vec* f_command,
                            const ActuatorInput& in, const Vec3& wind, std::span<double> dx,
                            PlantOutputs* out) const {
  using L = PlantLayout;
  constexpr bool kQuad = std::is_same_v<Vec, Vec4>;
  assert(x.size() >= static_cast<std::size_t>(layout_.size()) && "plant state too short");
  assert(dx.size() >= static_cast<std::size_t>(layout_.size()) && "plant derivative too short");
  const Eigen::Map<const Vec3> v(x.data() + L::kV);
  const Eigen::Map<const Vec3> omega(x.data() + L::kW);
  const double* qp = x.data() + L::kQ;
  const double qn2 = qp[0] * qp[0] + qp[1] * qp[1] + qp[2] * qp[2] + qp[3] * qp[3];
  const Quat q(qp[0], qp[1], qp[2], qp[3]);
  const Mat3 R = q.normalized().toRotationMatrix();

  const bool rotors = layout_.rotors && f_command;
  const int n = layout_.n_rotors;
  double T;
  Vec3 tau;
  Vec3 F_B = Vec3::Zero();  // body-frame rotor force when some axis is tilted
  Vec f_cmd, f, Omega;
  if (rotors) {
    f_cmd = *f_command;
    const double* xr = x.data() + L::kF;
    const Eigen::Map<const Vec> xs(xr, n);
    if (!layout_.rotor_speed) {
      f = xs;
    } else {
      Omega = xs;
      if constexpr (kQuad)
        f = k_f4_.cwiseProduct(xs.cwiseProduct(xs));
      else
        f = k_f_.cwiseProduct(xs.cwiseProduct(xs));
    }
    Vec4 w;
    if constexpr (kQuad)
      w = allocation_->mixer()->wrench(f);  // the paper's M f
    else
      w = allocation_->matrix().lazyProduct(f);
    T = w[0];
    tau = w.tail<3>();
    // jMAVSim: the reaction torque follows the command, not the lagged thrust.
    if (model_.reaction_from_command) {
      if (kQuad && upright_)
        tau.z() = allocation_->mixer()->matrix().row(3).dot(Vec4(f_cmd));
      else
        tau = moment_.lazyProduct(f) + reaction_.lazyProduct(f_cmd);
    }
    if (!upright_) F_B = axes_.lazyProduct(f);
    double* xr_dot = dx.data() + L::kF;
    if (!layout_.rotor_speed) {
      // Thrust lag: f' = (f_cmd - f) / tau_m.
      if (equal_lag_)
        Eigen::Map<Vec>(xr_dot, n) = (f_cmd - f) / tau_up_[0];
      else
        for (int i = 0; i < n; ++i)
          xr_dot[i] = (f_cmd[i] - xr[i]) / (f_cmd[i] >= xr[i] ? tau_up_[i] : tau_down_[i]);
    } else {
      // Rotor speed: Omega' = (Omega_cmd - Omega) / tau, Omega_cmd = sqrt(f_cmd / k_f).
      for (int i = 0; i < n; ++i) {
        const double w_cmd = std::sqrt(f_cmd[i] / k_f_[i]);
        xr_dot[i] = (w_cmd - xr[i]) / (w_cmd >= xr[i] ? tau_up_[i] : tau_down_[i]);
      }
    }
  } else {
    T = model_.thrust_scale * in.thrust + model_.thrust_bias;
    tau = in.torque;
  }
  Vec3 d_f = disturbance(v, wind);
  if (aero_) d_f += aero_force(R, T, v, wind);
  Vec3 d_tau = Vec3::Zero();
  if (vehicle_aero_) {
    // The rotor-speed terms use the state's speeds, or those of the lagged thrusts.
    RotorVector speeds = RotorVector::Zero(model_.rotor_count());
    if (rotors && rotor_aero_)
      speeds = layout_.rotor_speed ? RotorVector(Omega)
                                   : RotorVector(RotorVector(f).cwiseQuotient(k_f_).cwiseSqrt());
    Vec3 F_aero;
    rotor_aero(R, omega, v, wind, speeds, F_aero, d_tau);
    d_f += F_aero;
  }
  const Vec3 tau_total = vehicle_aero_ ? Vec3(tau + d_tau) : tau;
  const double m = model_.mass;

  // (1a) p' = v; (1b) m v' = m g n3 - T R n3 + d_f (tilted rotors: R F_B for -T R n3).
  Eigen::Map<Vec3>(dx.data() + L::kP) = v;
  if (!rotors || upright_)
    Eigen::Map<Vec3>(dx.data() + L::kV) = model_.gravity * kN3 + (d_f - T * R.col(2)) / m;
  else
    Eigen::Map<Vec3>(dx.data() + L::kV) = model_.gravity * kN3 + (d_f + R * F_B) / m;
  // (1c) in quaternions: q' = 1/2 q (x) [0, omega], plus a drift correction towards |q| = 1.
  const double w0 = omega.x(), w1 = omega.y(), w2 = omega.z();
  const double lam = 0.5 * kQuatStabilisation * (1.0 - qn2);
  dx[L::kQ + 0] = 0.5 * (-qp[1] * w0 - qp[2] * w1 - qp[3] * w2) + lam * qp[0];
  dx[L::kQ + 1] = 0.5 * (qp[0] * w0 + qp[2] * w2 - qp[3] * w1) + lam * qp[1];
  dx[L::kQ + 2] = 0.5 * (qp[0] * w1 - qp[1] * w2 + qp[3] * w0) + lam * qp[2];
  dx[L::kQ + 3] = 0.5 * (qp[0] * w2 + qp[1] * w1 - qp[2] * w0) + lam * qp[3];
  // (1d) J omega' = -omega x J omega + tau (+ the aerodynamic moments).
  if (diagonal_J_) {
    const Vec3 Jw = J_diag_.cwiseProduct(omega);
    Eigen::Map<Vec3>(dx.data() + L::kW) = (tau_total - omega.cross(Jw)).cwiseQuotient(J_diag_);
  } else {
    const Vec3 Jw = model_.inertia * omega;
    Eigen::Map<Vec3>(dx.data() + L::kW) = J_inv_ * (tau_total - omega.cross(Jw));
  }

  if (out) {
    if (rotors) {
      out->rotor_command = f_cmd;
      out->rotor_thrust = f;
      if (layout_.rotor_speed)
        out->rotor_speed = Omega;
      else if ((k_f_.array() > 0.0).all())
        out->rotor_speed = RotorVector(f).cwiseQuotient(k_f_).cwiseSqrt();
      else
        out->rotor_speed.resize(0);
    } else {
      out->rotor_command = RotorVector::Zero(4);
      out->rotor_thrust = RotorVector::Zero(4);
      out->rotor_speed.resize(0);
    }
    out->thrust = T;
    out->torque = tau;
    out->d_f = d_f;
    out->d_tau = d_tau;
  }
}

template void Plant::derivative_impl<Vec4>(std::span<const double>, const Vec4*,
                                           const ActuatorInput&, const Vec3&, std::span<double>,
                                           PlantOutputs*) const;
template void Plant::derivative_impl<RotorVector>(std::span<const double>, const RotorVector*,
                                                  const ActuatorInput&, const Vec3&,
                                                  std::span<double>, PlantOutputs*) const;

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
  if (layout_.rotors) set_rotor_thrusts(rotor_thrust_commands(in), x);
}

void Plant::project(std::span<double> x) const {
  assert(x.size() >= static_cast<std::size_t>(layout_.size()) && "plant state too short");
  Eigen::Map<Vec4> q(x.data() + PlantLayout::kQ);
  q.normalize();
}

}  // namespace dobibs
