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
};

/// Keys and checks of controller.se3.
template <class V>
void visit(V& v, Se3Params& p) {
  v("k_x", p.k_x, positive());
  v("k_v", p.k_v, positive());
  v("k_R", p.k_R, positive());
  v("k_Omega", p.k_Omega, positive());
  v("psi_d", p.psi_d, range(-M_PI, M_PI));
}
/// Its keys sit in their own section, controller.se3 (controller.se3.k_x in configs and sweeps).
template <class V>
void visit_alternative(V& v, Se3Params& p) {
  v.section("se3", p);
}

}  // namespace dobibs
