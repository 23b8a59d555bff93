// The paper's "x" quadrotor allocation (Section 4): a 4 x 4 matrix and its inverse. The general
// geometry-derived allocation (allocation.hpp) uses this class for every four-rotor layout, so
// that the paper's vehicle keeps its products bit for bit.
#pragma once

#include "dobibs/core/math.hpp"

namespace dobibs {

/// "x" quadrotor allocation: [T; tau] = M f with f the four rotor thrusts [N].
/// Rotors (FRD body frame): 0 front-right, 1 rear-left, 2 front-left, 3 rear-right; rotors 0, 1
/// spin so that their reaction torque about b3 is +c f, rotors 2, 3 give -c f.
class Mixer {
 public:
  Mixer(double arm_length, double reaction_coefficient);
  /// Any four-rotor allocation matrix M (invertible; Allocation checks that first).
  explicit Mixer(const Mat4& M);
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
  /// largest s in [0, 1] that fits. f = M^-1 [T, s tau_x, s tau_y, k tau_z]. Valid when the
  /// zero-torque allocation of T is T/4 per rotor (quad_x, quad_plus); Allocation uses the
  /// general algorithm otherwise.
  Vec4 allocate_thrust_priority(double T, const Vec3& tau, double f_max) const;
  const Mat4& matrix() const { return M_; }
  const Mat4& inverse() const { return M_inv_; }

 private:
  Mat4 M_, M_inv_;
};

}  // namespace dobibs
