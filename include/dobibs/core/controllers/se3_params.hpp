// Parameters of the geometric SE(3) tracking law (Lee, Leok, McClamroch 2010), config section
// controller.se3. Defaults: Lee's numerical example scaled to this vehicle (docs/baselines.md).
#pragma once

#include "dobibs/core/math.hpp"

namespace dobibs {

struct Se3Params {
  Vec3 k_x = Vec3::Constant(25.6);      ///< position gain [N/m], per N axis
  Vec3 k_v = Vec3::Constant(8.96);      ///< velocity gain [N s/m], per N axis
  Vec3 k_R = Vec3::Constant(3.22);      ///< attitude gain [N m], per B axis
  Vec3 k_Omega = Vec3::Constant(0.93);  ///< body-rate gain [N m s/rad], per B axis
  double psi_d = 0.0;                   ///< desired heading: b1d = [cos psi_d, sin psi_d, 0] [rad]
};

}  // namespace dobibs
