// The plant of paper eq. (1) with the actuator and disturbance models of Section 4.
// State x = [p (3, N), v (3, N), q (4, R_NB as [w x y z]), omega (3, B), f (4 rotor thrusts,
// only with the rotor actuator model)].
#pragma once

#include <span>

#include "dobibs/core/scenario.hpp"

namespace dobibs {

/// "x" quadrotor allocation: [T; tau] = M f with f the four rotor thrusts [N].
/// Rotors (FRD body frame): 0 front-right, 1 rear-left, 2 front-left, 3 rear-right; rotors 0, 1
/// spin so that their reaction torque about b3 is +c f, rotors 2, 3 give -c f.
class Mixer {
 public:
  Mixer(double arm_length, double reaction_coefficient);
  /// Total thrust [N] and body torque [N m] produced by rotor thrusts f.
  Vec4 wrench(const Vec4& f) const { return M_ * f; }
  /// Rotor thrusts that produce (T, tau), before saturation.
  Vec4 allocate(double T, const Vec3& tau) const {
    return M_inv_ * Vec4(T, tau.x(), tau.y(), tau.z());
  }
  /// Rotor thrusts in [0, f_max] by priority (actuator.allocation: thrust_priority): the exact
  /// allocation when it fits; otherwise the collective thrust T (clamped to [0, 4 f_max]) is
  /// kept, then the roll/pitch torque, and the yaw torque is scaled by the largest k in [0, 1]
  /// that fits; when roll/pitch alone do not fit, yaw is dropped and roll/pitch are scaled by the
  /// largest s in [0, 1] that fits. f = M^-1 [T, s tau_x, s tau_y, k tau_z].
  Vec4 allocate_thrust_priority(double T, const Vec3& tau, double f_max) const;
  const Mat4& matrix() const { return M_; }

 private:
  Mat4 M_, M_inv_;
};

struct PlantLayout {
  static constexpr int kP = 0, kV = 3, kQ = 6, kW = 10, kF = 13;
  bool rotors = true;
  int size() const { return rotors ? 17 : 13; }
};

/// What the actuators receive, held or continuous: the controller's (u, tau).
struct ActuatorInput {
  double thrust = 0.0;
  Vec3 torque = Vec3::Zero();
};

/// Quantities of the plant worth logging at one instant.
struct PlantOutputs {
  Vec4 rotor_command = Vec4::Zero();  ///< saturated rotor thrust commands [N]
  Vec4 rotor_thrust = Vec4::Zero();   ///< actual rotor thrusts [N]
  double thrust = 0.0;                ///< actual total thrust [N]
  Vec3 torque = Vec3::Zero();         ///< actual body torque [N m]
  Vec3 d_f = Vec3::Zero();            ///< true disturbance force [N]
};

class Plant {
 public:
  Plant(const VehicleParams& vehicle, const ActuatorParams& actuator,
        const DisturbanceParams& disturbance);

  const PlantLayout& layout() const { return layout_; }
  /// Time derivative of the plant state for actuator input `in` and wind velocity `wind` (N).
  /// Writes the derivative into dx and, when out is non-null, the logged quantities.
  void derivative(std::span<const double> x, const ActuatorInput& in, const Vec3& wind,
                  std::span<double> dx, PlantOutputs* out = nullptr) const;
  /// The same with per-rotor thrust commands f_cmd [N] (plant rotor order) in place of the x
  /// allocation of (thrust, torque): the SITL replica's mixer output. Rotor model only; each
  /// command is saturated to [0, T_max] and the rotor lag applies as usual.
  void derivative_rotors(std::span<const double> x, const Vec4& f_cmd, const Vec3& wind,
                         std::span<double> dx, PlantOutputs* out = nullptr) const;
  /// Saturated rotor thrust commands for an actuator input (rotor model).
  Vec4 rotor_commands(const ActuatorInput& in) const;
  /// Disturbance force d_f for velocity v and wind w (eq. (13) and options).
  Vec3 disturbance(const Vec3& v, const Vec3& wind) const;
  /// The optional aerodynamic forces (AeroParams) in N for attitude R, actual total thrust T,
  /// velocity v and wind w; part of the true d_f (docs/disturbances.md).
  Vec3 aero_force(const Mat3& R, double T, const Vec3& v, const Vec3& wind) const;
  /// A plant state from position, velocity, attitude and rate; rotors at the thrusts that the
  /// input `in` commands (steady state of the lag).
  void make_state(const Vec3& p, const Vec3& v, const Mat3& R, const Vec3& omega,
                  const ActuatorInput& in, std::span<double> x) const;
  /// Renormalise the quaternion (called at every integrator restart).
  void project(std::span<double> x) const;

  const VehicleParams& vehicle() const { return vehicle_; }
  const Mixer& mixer() const { return mixer_; }

  /// Gain of the quaternion drift correction q' += lambda (1 - |q|^2) q / 2 [1/s].
  static constexpr double kQuatStabilisation = 1.0;

 private:
  /// The body of derivative(): f_cmd are the saturated rotor commands (rotor model) or null
  /// (ideal actuator: `in` acts directly).
  void derivative_impl(std::span<const double> x, const Vec4* f_cmd, const ActuatorInput& in,
                       const Vec3& wind, std::span<double> dx, PlantOutputs* out) const;

  VehicleParams vehicle_;
  ActuatorParams actuator_;
  DisturbanceParams disturbance_;
  PlantLayout layout_;
  Mixer mixer_;
  bool aero_ = false;
};

}  // namespace dobibs
