// A multirotor from its geometry: mass, a full inertia tensor and a list of rotors, each with
// its position, thrust axis, spin direction, coefficients and limits (body frame B, FRD: b1
// forward, b2 right, b3 down). The allocation between (collective thrust, body torque) and the
// rotor thrusts is derived from this list (allocation.hpp); the plant integrates it (plant.hpp).
// Units are SI; frames are named where they matter.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "dobibs/core/math.hpp"

namespace dobibs {

/// The largest rotor count the plant and the allocation handle (fixed-capacity vectors, no heap
/// allocation on the right-hand side).
inline constexpr int kMaxRotors = 12;

/// Per-rotor quantities (thrusts, commands, rotor speeds): at most kMaxRotors entries, no heap.
using RotorVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxRotors, 1>;
/// The allocation matrix [T; tau] = B f: 4 rows (collective thrust, roll, pitch, yaw torque).
using AllocationMatrix = Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, kMaxRotors>;

/// One rotor. Its thrust T_i >= 0 acts along the unit axis a_i at r_i; its reaction torque on the
/// body is -s_i Q_i a_i with Q_i = c_i T_i (c_i = k_m / k_f), where s_i = +1 for a rotor turning
/// right-handed about a_i ("ccw": counter-clockwise seen from the side the thrust points to,
/// i.e. from above for an upright rotor) and -1 for "cw". An upright "ccw" rotor (a = -b3)
/// therefore yaws the body about +b3 (nose right): PX4's convention.
struct RotorParams {
  Vec3 position = Vec3::Zero();  ///< r_i: hub relative to the centre of mass, in B [m]
  Vec3 axis{0.0, 0.0, -1.0};     ///< a_i: unit direction of the thrust force in B
  int spin = 1;                  ///< s_i: +1 "ccw", -1 "cw" (see above)
  double max_thrust = 7.75;      ///< T_max,i [N]
  double min_thrust = 0.0;       ///< T_min,i [N], >= 0 (idle)
  /// c_i = Q_i / T_i = k_m / k_f [m]: reaction torque per unit thrust (the paper's vehicle:
  /// 0.05 N m at T_max = 7.75 N).
  double torque_ratio = 0.05 / 7.75;
  /// k_f in T = k_f omega^2 [N s^2/rad^2]; 0 when unknown (the thrust-lag model does not need
  /// it; the rotor-speed model and the rotor-speed aerodynamic terms do).
  double thrust_coefficient = 0.0;
  double time_constant = 0.005;  ///< tau_i [s] of the thrust lag or of the rotor speed
  /// tau when the rotor slows down [s] (Gazebo's motor model has separate up/down constants);
  /// 0: the same as time_constant.
  double time_constant_down = 0.0;

  /// omega_max = sqrt(T_max / k_f) [rad/s] (needs thrust_coefficient > 0).
  double max_speed() const;
  double tau_down() const { return time_constant_down > 0.0 ? time_constant_down : time_constant; }
};

/// How the rotors respond to their commands.
enum class MotorModel {
  kIdeal,      ///< no rotors: the commanded (T, tau) act exactly (paper's `ideal` actuator)
  kThrustLag,  ///< f' = (f_cmd - f) / tau per rotor, state f [N] (the paper's rotor model)
  /// omega' = (omega_cmd - omega) / tau per rotor, state omega [rad/s], T = k_f omega^2,
  /// Q = k_m omega^2, omega_cmd = sqrt(f_cmd / k_f) (RotorPy's and jMAVSim's form).
  kRotorSpeed,
};

/// How the allocation turns a (T, tau) demand into rotor thrusts within the limits.
enum class AllocationMethod {
  kClip,            ///< the exact (pseudo-inverse) allocation, each rotor clipped to its limits
  kThrustPriority,  ///< thrust, then roll/pitch, then yaw (allocation.hpp)
};

/// Rotor aerodynamics that scale with the rotor speed (RotorPy's multirotor model, Gazebo's
/// motor model; Martin & Salaün 2010), per rotor i at its local air velocity
/// u_i = R^T (v - w) + omega x r_i (B), split along the rotor axis, u_par = (u_i . a_i) a_i,
/// and across it, u_perp = u_i - u_par:
///   H-force   H_i = -Omega_i (k_d u_perp + k_z u_par), at the hub,
///   lift      dT_i = k_h |u_perp|^2 along a_i, at the hub,
///   flapping  M_i = -k_flap Omega_i (u_i x a_i),
/// with Omega_i the rotor speed [rad/s] (the state of the rotor-speed model; sqrt(T_i / k_f)
/// under the thrust lag). The body-axis parasitic drag D = c_D o a_B |a_B| (a_B = R^T (w - v))
/// acts at the centre of mass. All zero: off (the paper's vehicle).
struct RotorAeroParams {
  double rotor_drag = 0.0;          ///< k_d [N s/(rad m)]
  double induced_inflow = 0.0;      ///< k_z [N s/(rad m)]
  double translational_lift = 0.0;  ///< k_h [N s^2/m^2] per rotor
  double flapping = 0.0;            ///< k_flap [N s/rad]
  Vec3 frame_drag = Vec3::Zero();   ///< c_D per body axis [N s^2/m^2]
  bool rotor_terms() const {
    return rotor_drag != 0.0 || induced_inflow != 0.0 || translational_lift != 0.0 ||
           flapping != 0.0;
  }
  bool enabled() const { return rotor_terms() || frame_drag != Vec3::Zero(); }
};

/// A resolved vehicle: what the plant integrates and the allocation is derived from.
struct VehicleModel {
  double mass = 1.6;                                   ///< m [kg]
  double gravity = 9.81;                               ///< g [m/s^2]
  Mat3 inertia = Vec3(0.03, 0.03, 0.05).asDiagonal();  ///< J about the centre of mass, in B
  std::vector<RotorParams> rotors;                     ///< rotor i is state / column i
  MotorModel motor = MotorModel::kThrustLag;
  AllocationMethod allocation = AllocationMethod::kClip;
  double thrust_scale = 1.0;  ///< s in the actual collective thrust s u + b
  double thrust_bias = 0.0;   ///< b [N]
  /// The reaction (yaw) torque from the rotor commands before the lag (jMAVSim).
  bool reaction_from_command = false;
  RotorAeroParams aero;

  int rotor_count() const { return static_cast<int>(rotors.size()); }
};

/// The named layouts: rotor angles and spins as PX4's multirotor geometry tables have them
/// (PX4-Autopilot src/lib/mixer/multi_tables.py): angle phi from b1 towards b2, rotor i at
/// L [cos phi_i, sin phi_i, 0], upright, in the table's order.
enum class RotorLayout { kQuadX, kQuadPlus, kHexaX, kHexaPlus, kOctoX };

/// The rotors of a named layout with arm length L [m]; every other field from `rotor`. quad_x
/// is the paper's order (0 front-right ccw, 1 rear-left ccw, 2 front-left cw, 3 rear-right cw)
/// with positions (L / sqrt 2) [+-1, +-1, 0], exactly as Mixer builds them.
std::vector<RotorParams> layout_rotors(RotorLayout layout, double arm_length,
                                       const RotorParams& rotor = {});
/// "quad_x", "quad_plus", "hexa_x", "hexa_plus", "octo_x".
const char* to_string(RotorLayout layout);

/// The paper's vehicle and actuator fields as a VehicleModel: quad_x with arm L, every rotor
/// with T_max, c = Q_max / T_max, tau_m; J = diag(J). Bit-identical to the Mixer the plant
/// used before vehicles had geometry.
VehicleModel quad_x_vehicle(double mass, const Vec3& inertia_diagonal, double gravity,
                            double arm_length, double max_rotor_thrust, double max_reaction_torque,
                            double time_constant);

/// A vehicle that cannot be flown as given (bad inertia, degenerate rotors, not controllable).
/// The message names the field (e.g. "rotors[2].axis") and says what was expected; the loader
/// prefixes the file and key.
class VehicleError : public std::invalid_argument {
 public:
  explicit VehicleError(const std::string& what) : std::invalid_argument(what) {}
};

/// Checks a vehicle: mass, gravity > 0; J symmetric positive definite (and its principal
/// moments obeying the triangle inequality of a physical body); at least 4 and at most
/// kMaxRotors rotors, each with a unit axis, spin +-1, 0 <= T_min < T_max, c >= 0, tau > 0,
/// k_f > 0 where the motor model or the rotor aerodynamics need it; and the rotors able to
/// produce independent collective thrust, roll, pitch and yaw torque (the allocation's rank
/// and conditioning, allocation.hpp) and to hold zero torque at a positive thrust. Throws
/// VehicleError.
void check_vehicle(const VehicleModel& v);

/// Inertia checks alone (also for a controller's model): symmetric to 1e-12 relative, positive
/// definite, the triangle inequality J1 + J2 >= J3 of the principal moments (1e-9 relative).
void check_inertia(const Mat3& J, const std::string& name = "inertia");

}  // namespace dobibs
