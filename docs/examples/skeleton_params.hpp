// The skeleton law's parameters (docs/adding-a-controller.md): the struct, its defaults and
// units, and its schema beside the fields. Included by core/scenario.hpp once registered, so it
// must not include the controller interface.
#pragma once

#include "dobibs/core/params.hpp"

namespace dobibs {

/// Parameters (config section controller.skeleton once registered). Gains per unit mass and
/// inertia, so they do not depend on the vehicle.
struct SkeletonParams {
  static constexpr const char* kFamily = "the skeleton PD law";  ///< its name in messages
  double k_p = 4.0;                                              ///< position gain [1/s^2]
  double k_v = 3.0;                                              ///< velocity gain [1/s]
  double k_i = 0.5;                                              ///< integral gain [1/s^3]
  double k_R = 60.0;                                             ///< attitude gain [1/s^2]
  double k_w = 12.0;                                             ///< body-rate gain [1/s]
};

/// Keys and checks, beside the fields (core/params.hpp: finite, positive, nonneg, range).
template <class V>
void visit(V& v, SkeletonParams& p) {
  v("k_p", p.k_p, positive());
  v("k_v", p.k_v, positive());
  v("k_i", p.k_i, nonneg());
  v("k_R", p.k_R, positive());
  v("k_w", p.k_w, positive());
}
/// Where the keys sit: controller.skeleton.k_p, ...
template <class V>
void visit_alternative(V& v, SkeletonParams& p) {
  v.section("skeleton", p);
}

}  // namespace dobibs
