// The plant of paper eq. (1) with the actuator and disturbance models of Section 4, for any
// rotor layout (vehicle.hpp). State x = [p (3, N), v (3, N), q (4, R_NB as [w x y z]),
// omega (3, B), rotor states (n: thrusts f [N] under the thrust lag, speeds Omega [rad/s]
// under the rotor-speed model; none with ideal actuators)].
#pragma once

#include <optional>
#include <span>

#include "dobibs/core/allocation.hpp"
#include "dobibs/core/mixer.hpp"
#include "dobibs/core/scenario.hpp"
#include "dobibs/core/vehicle.hpp"

namespace dobibs {

struct PlantLayout {
  static constexpr int kP = 0, kV = 3, kQ = 6, kW = 10, kF = 13;
  bool rotors = true;
  int n_rotors = 4;  ///< rotor states from kF (with `rotors`)
  /// What the rotor states are: thrusts [N] (thrust lag) or rotor speeds [rad/s].
  bool rotor_speed = false;
  int size() const { return rotors ? 13 + n_rotors : 13; }
};

/// What the actuators receive, held or continuous: the controller's (u, tau).
struct ActuatorInput {
  double thrust = 0.0;
  Vec3 torque = Vec3::Zero();
};

/// Quantities of the plant worth logging at one instant.
struct PlantOutputs {
  /// Saturated rotor thrust commands [N], one per rotor (4 zeros with ideal actuators).
  RotorVector rotor_command = RotorVector::Zero(4);
  RotorVector rotor_thrust = RotorVector::Zero(4);  ///< actual rotor thrusts [N]
  /// Rotor speeds [rad/s]: the state (rotor-speed model) or sqrt(f / k_f) (thrust lag with
  /// k_f known); empty otherwise.
  RotorVector rotor_speed;
  double thrust = 0.0;         ///< actual total thrust along -b3 [N]
  Vec3 torque = Vec3::Zero();  ///< actual body torque of the rotors (thrust and reaction) [N m]
  Vec3 d_f = Vec3::Zero();     ///< true disturbance force [N], N
  /// True disturbance torque [N m] in B: the moments of the rotor aerodynamics (RotorAeroParams).
  Vec3 d_tau = Vec3::Zero();
};

/// The paper's vehicle as a VehicleModel: quad_x_vehicle from VehicleParams (arm, diagonal J)
/// with ActuatorParams' motor model, allocation and thrust map (what a vehicle without geometry
/// flies; resolve_vehicle starts from it).
VehicleModel paper_vehicle(const VehicleParams& vehicle, const ActuatorParams& actuator);

class Plant {
 public:
  /// The paper's vehicle: quad_x from VehicleParams (arm, diagonal J) and ActuatorParams
  /// (quad_x_vehicle); bit-identical to the plant before vehicles had geometry.
  Plant(const VehicleParams& vehicle, const ActuatorParams& actuator,
        const DisturbanceParams& disturbance);
  /// Any vehicle (checked with check_vehicle: throws VehicleError).
  Plant(const VehicleModel& vehicle, const DisturbanceParams& disturbance);

  const PlantLayout& layout() const { return layout_; }
  /// Time derivative of the plant state for actuator input `in` and wind velocity `wind` (N).
  /// Writes the derivative into dx and, when out is non-null, the logged quantities.
  void derivative(std::span<const double> x, const ActuatorInput& in, const Vec3& wind,
                  std::span<double> dx, PlantOutputs* out = nullptr) const;
  /// The same with per-rotor thrust commands f_cmd [N] (plant rotor order) in place of the x
  /// allocation of (thrust, torque): the SITL replica's mixer output. Four-rotor vehicles with
  /// rotors only; each command is saturated to [T_min, T_max] and the rotor dynamics apply.
  void derivative_rotors(std::span<const double> x, const Vec4& f_cmd, const Vec3& wind,
                         std::span<double> dx, PlantOutputs* out = nullptr) const;
  /// derivative_rotors for any rotor count: f_cmd has one thrust command per rotor [N].
  void derivative_rotor_commands(std::span<const double> x, const RotorVector& f_cmd,
                                 const Vec3& wind, std::span<double> dx,
                                 PlantOutputs* out = nullptr) const;
  /// Saturated rotor thrust commands for an actuator input (four rotors).
  Vec4 rotor_commands(const ActuatorInput& in) const;
  /// Saturated rotor thrust commands for an actuator input, any rotor count: the thrust map
  /// s u + b, then the vehicle's allocation (clip or thrust_priority) [N].
  RotorVector rotor_thrust_commands(const ActuatorInput& in) const;
  /// Actual rotor thrusts [N] of a state (k_f Omega^2 under the rotor-speed model).
  RotorVector rotor_thrusts(std::span<const double> x) const;
  /// Writes the rotor states that make thrusts f [N] (f, or sqrt(f / k_f) for rotor speeds).
  void set_rotor_thrusts(const RotorVector& f, std::span<double> x) const;
  /// The rotor thrusts of a hover at rest: m g / n each, at most T_max, when the allocation's
  /// hover is uniform (quad_x: the simulator's initial rotors, bit for bit); otherwise the clip
  /// allocation of (m g, 0).
  RotorVector hover_rotor_thrusts() const;
  /// Rotor aerodynamics (RotorAeroParams) for attitude R, body rate omega, velocity v, wind w
  /// (N) and rotor speeds Omega [rad/s]: force F_N [N] in N and moment M_B [N m] in B.
  void rotor_aero(const Mat3& R, const Vec3& omega, const Vec3& v, const Vec3& wind,
                  const RotorVector& Omega, Vec3& F_N, Vec3& M_B) const;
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

  /// Mass, diag(J), gravity and the largest rotor arm (the paper's fields; for a vehicle with
  /// a full inertia tensor, its diagonal).
  const VehicleParams& vehicle() const { return vehicle_; }
  /// The resolved vehicle the plant integrates.
  const VehicleModel& model() const { return model_; }
  /// The four-rotor Mixer (asserts four rotors).
  const Mixer& mixer() const;
  /// The geometry-derived allocation (rotor models only; asserts).
  const Allocation& allocation() const;

  /// Gain of the quaternion drift correction q' += lambda (1 - |q|^2) q / 2 [1/s].
  static constexpr double kQuatStabilisation = 1.0;

 private:
  void init();
  /// The body of derivative(): f_cmd are the saturated rotor commands (rotor model) or null
  /// (ideal actuator: `in` acts directly). Vec is Vec4 for four rotors (the Mixer's products,
  /// the paper's arithmetic bit for bit) and RotorVector otherwise.
  template <class Vec>
  void derivative_impl(std::span<const double> x, const Vec* f_cmd, const ActuatorInput& in,
                       const Vec3& wind, std::span<double> dx, PlantOutputs* out) const;
  /// Saturated commands of a four-rotor vehicle without leaving Vec4.
  Vec4 quad_commands(const ActuatorInput& in) const;

  VehicleParams vehicle_;
  VehicleModel model_;
  DisturbanceParams disturbance_;
  PlantLayout layout_;
  std::optional<Allocation> allocation_;
  bool aero_ = false;          ///< disturbance.aero terms on
  bool vehicle_aero_ = false;  ///< the vehicle's rotor aerodynamics (RotorAeroParams) on
  bool rotor_aero_ = false;    ///< ... and its rotor-speed terms among them
  bool equal_lag_ = true;      ///< one time constant for every rotor, up and down
  bool quad_ = false;          ///< four rotors (the Mixer's Vec4 products)
  bool upright_ = true;        ///< every thrust axis exactly -b3: force -T b3
  bool diagonal_J_ = true;     ///< J diagonal: the paper's cwise form of (1d)
  bool uniform_hover_ = true;  ///< B^+ [1, 0, 0, 0] = 1/n per rotor
  Mat3 J_inv_ = Mat3::Identity();
  Vec3 J_diag_ = Vec3::Ones();
  RotorVector k_f_;  ///< thrust coefficients (rotor-speed model, aero)
  RotorVector tau_up_, tau_down_;
  Vec4 k_f4_ = Vec4::Zero(), lo4_ = Vec4::Zero(), hi4_ = Vec4::Zero();   ///< four-rotor copies
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxRotors> axes_;      ///< a_i (force per N)
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxRotors> moment_;    ///< r_i x a_i
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxRotors> reaction_;  ///< -s_i c_i a_i
};

/// The plant of a scenario: the paper's constructor without vehicle geometry keys (bit for bit
/// as before), else the resolved vehicle (resolve_vehicle; throws VehicleError).
Plant make_plant(const Scenario& s);

}  // namespace dobibs
