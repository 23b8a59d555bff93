// The disturbance section (the external force d_f, paper eq. (13) and options):
// `disturbance.model` selects one force model, an alternative of DisturbanceModel with its keys
// beside it; the aerodynamic effects (`aero`) are common to every model.
#pragma once

#include <variant>

#include "dobibs/core/math.hpp"
#include "dobibs/core/params.hpp"

namespace dobibs {

/// `none`: d_f = 0.
struct NoDisturbance {
  Vec3 d_f(const Vec3&, const Vec3&) const { return Vec3::Zero(); }
};
template <class V>
void visit(V&, NoDisturbance&) {}

/// `constant`: d_f = force.
struct ConstantForce {
  Vec3 force = Vec3::Zero();  ///< d_f [N]
  Vec3 d_f(const Vec3&, const Vec3&) const { return force; }
};
template <class V>
void visit(V& v, ConstantForce& p) {
  v("force", p.force, finite());
}

/// `linear_drag`: d_f = c (w - v) (eq. (13)).
struct LinearDrag {
  double linear_coefficient = 0.03;  ///< c [N s/m]
  Vec3 d_f(const Vec3& v, const Vec3& wind) const { return linear_coefficient * (wind - v); }
};
template <class V>
void visit(V& v, LinearDrag& p) {
  v("linear_coefficient", p.linear_coefficient, nonneg());
}

/// `quadratic_drag`: d_f = k |w - v| (w - v) (jMAVSim's drag).
struct QuadraticDrag {
  double quadratic_coefficient = 0.01;  ///< k [N s^2/m^2]
  Vec3 d_f(const Vec3& v, const Vec3& wind) const {
    const Vec3 a = wind - v;
    return quadratic_coefficient * a.norm() * a;
  }
};
template <class V>
void visit(V& v, QuadraticDrag& p) {
  v("quadratic_coefficient", p.quadratic_coefficient, nonneg());
}

/// The force model: the alternative disturbance.model selects (kDisturbanceModels). Each has
/// d_f(v, w) [N] for the vehicle velocity v and the wind w in N.
using DisturbanceModel = std::variant<NoDisturbance, ConstantForce, LinearDrag, QuadraticDrag>;
/// disturbance.model's spellings, in the order of DisturbanceModel (the tag is the index).
inline const Choice<std::size_t> kDisturbanceModels =
    index_choice<DisturbanceModel>({"none", "constant", "linear_drag", "quadratic_drag"});

/// Optional aerodynamic effects added to d_f (docs/disturbances.md). All zero (off) by default.
/// a = w - v is the air velocity relative to the vehicle (N), a_B = R^T a, b3 = R n3.
struct AeroParams {
  Vec3 parasitic_linear = Vec3::Zero();     ///< c_i: body-axis drag R (c o a_B) [N s/m]
  Vec3 parasitic_quadratic = Vec3::Zero();  ///< k_i: body-axis drag R (k o a_B) |a_B| [N s^2/m^2]
  double rotor_drag = 0.0;                  ///< k_h: H-force k_h T (I - b3 b3^T) a [s/m]
  double translational_lift = 0.0;  ///< k_tl: thrust gain k_tl |(I - b3 b3^T) a|^2 [N s^2/m^2]
  double axial_inflow = 0.0;        ///< k_z: thrust change -k_z T (b3 . a) [s/m]
  bool enabled() const {
    return parasitic_linear != Vec3::Zero() || parasitic_quadratic != Vec3::Zero() ||
           rotor_drag != 0.0 || translational_lift != 0.0 || axial_inflow != 0.0;
  }
};
template <class V>
void visit(V& v, AeroParams& p) {
  v("parasitic_linear", p.parasitic_linear, range(0.0, 100.0));
  v("parasitic_quadratic", p.parasitic_quadratic, range(0.0, 100.0));
  v("rotor_drag", p.rotor_drag, range(0.0, 10.0));
  v("translational_lift", p.translational_lift, range(0.0, 100.0));
  v("axial_inflow", p.axial_inflow, range(0.0, 10.0));
}

/// External force d_f: the force model and the optional aerodynamic effects.
struct DisturbanceParams {
  DisturbanceModel model = LinearDrag{};
  AeroParams aero;  ///< optional aerodynamic effects (off)
};
template <class V>
void visit(V& v, DisturbanceParams& p) {
  std::size_t model = p.model.index();
  v.one_of("model", model, p.model, kDisturbanceModels);
  v.section("aero", p.aero);
}

}  // namespace dobibs
