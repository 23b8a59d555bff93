// Parameters of the geometric SE(3) tracking law (Lee, Leok, McClamroch 2010), config section
// controller.se3. Defaults: Lee's numerical example scaled to this vehicle (docs/baselines.md).
#pragma once

#include "dobibs/core/math.hpp"
#include "dobibs/core/params.hpp"

namespace dobibs {

struct Se3Params {
  static constexpr const char* kFamily = "the SE(3) law";  ///< its name in messages
  Vec3 k_x = Vec3::Constant(25.6);                         ///< position gain [N/m], per N axis
  Vec3 k_v = Vec3::Constant(8.96);                         ///< velocity gain [N s/m], per N axis
  Vec3 k_R = Vec3::Constant(3.22);                         ///< attitude gain [N m], per B axis
  Vec3 k_Omega = Vec3::Constant(0.93);  ///< body-rate gain [N m s/rad], per B axis
  double psi_d = 0.0;                   ///< desired heading: b1d = [cos psi_d, sin psi_d, 0] [rad]
  /// Lowest collective the law commands, f = max(-A . R e3, min_collective) [N]. Lee's f goes
  /// to zero and negative once the body is tilted past 90 deg from b3c, and rotors that cannot
  /// push leave no torque to turn back; flown stacks keep a floor (PX4's MPC_THR_MIN = 0.12 of
  /// full thrust: 0.12 x 31 N = 3.72 N on this vehicle). 0 turns the floor off.
  double min_collective = 3.72;
  /// Who turns (f, M) into rotor thrusts. `thrust_priority` (default): the law allocates on its
  /// own rotor model (below) with Mixer::allocate_thrust_priority (collective first, then
  /// roll/pitch scaled to fit, yaw gives way) and commands the wrench those rotors deliver, as
  /// a flight stack's mixer does; `plant`: the law's (f, M) go to the plant's
  /// actuator.allocation unchanged (Lee's law as written).
  enum class Allocation { kThrustPriority, kPlant };
  Allocation allocation = Allocation::kThrustPriority;
  double rotor_thrust_max = 7.75;  ///< the law's rotor model: full thrust per rotor [N]
  double rotor_torque_max = 0.05;  ///< reaction torque at full thrust [N m]
};

inline const Names<Se3Params::Allocation> kSe3Allocations = {
    {"thrust_priority", Se3Params::Allocation::kThrustPriority},
    {"plant", Se3Params::Allocation::kPlant}};
/// Keys and checks of controller.se3.
template <class V>
void visit(V& v, Se3Params& p) {
  v("k_x", p.k_x, positive());
  v("k_v", p.k_v, positive());
  v("k_R", p.k_R, positive());
  v("k_Omega", p.k_Omega, positive());
  v("psi_d", p.psi_d, range(-M_PI, M_PI));
  v("min_collective", p.min_collective, nonneg());
  v.choice("allocation", p.allocation, kSe3Allocations);
  v("rotor_thrust_max", p.rotor_thrust_max, positive());
  v("rotor_torque_max", p.rotor_torque_max, positive());
}
/// Its keys sit in their own section, controller.se3 (controller.se3.k_x in configs and sweeps).
template <class V>
void visit_alternative(V& v, Se3Params& p) {
  v.section("se3", p);
}

}  // namespace dobibs
