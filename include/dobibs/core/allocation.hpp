// Control allocation derived from the rotor geometry: [T; tau] = B f, with f the rotor thrusts
// [N], T the collective thrust along -b3 [N] and tau the body torque [N m] (B, FRD).
//
// Column i of B is rotor i's wrench per newton of thrust (vehicle.hpp, RotorParams):
//   B(0, i)   = -a_i . b3                    (thrust along -b3)
//   B(1:3, i) = r_i x a_i - s_i c_i a_i      (moment of the force, reaction torque).
// For four rotors B is square and inverted exactly as the paper's Mixer does; for more, the
// allocation is the minimum-norm (Moore-Penrose) one, f = B^+ [T; tau].
#pragma once

#include <optional>
#include <vector>

#include "dobibs/core/mixer.hpp"
#include "dobibs/core/vehicle.hpp"

namespace dobibs {

/// What the vehicle can do at one collective thrust: the largest torque about each body axis,
/// either sign, with the other two torques zero and every rotor within its limits.
struct ControlAuthority {
  double thrust = 0.0;             ///< T [N]
  Vec3 torque_max = Vec3::Zero();  ///< largest +tau_x, +tau_y, +tau_z [N m]
  Vec3 torque_min = Vec3::Zero();  ///< most negative tau_x, tau_y, tau_z [N m] (<= 0)
  double min_margin() const;       ///< min over the six of |torque| [N m]
};

class Allocation {
 public:
  /// Builds B from the rotors (at least 4, at most kMaxRotors; see check_vehicle for the
  /// checks: this constructor throws VehicleError when B is rank-deficient or ill-conditioned,
  /// naming the torque the layout cannot produce).
  explicit Allocation(const std::vector<RotorParams>& rotors);

  int rotor_count() const { return n_; }
  /// B: 4 x n.
  const AllocationMatrix& matrix() const { return B_; }
  /// B^+ (n x 4; B^-1 for four rotors).
  const Eigen::Matrix<double, Eigen::Dynamic, 4, 0, kMaxRotors, 4>& pseudo_inverse() const {
    return B_pinv_;
  }
  /// For four rotors: the Mixer with this B (its products are the paper's, bit for bit).
  const Mixer* mixer() const { return mixer_ ? &*mixer_ : nullptr; }

  /// [T; tau] of rotor thrusts f.
  Vec4 wrench(const RotorVector& f) const;
  /// The exact allocation B^+ [T; tau] (may leave the limits).
  RotorVector allocate(double T, const Vec3& tau) const;
  /// The exact allocation, each rotor clipped to [T_min,i, T_max,i] (`clip`).
  RotorVector allocate_clip(double T, const Vec3& tau) const;
  /// Thrust-priority allocation (`thrust_priority`), a prioritised, direction-preserving
  /// allocation:
  ///  0. the exact allocation B^+ [T; tau] when it is within the limits;
  ///  1. T* = T clamped to the thrusts the rotors can give with zero torque [T_lo, T_hi];
  ///  2. the largest s in [0, 1] for which [T*, s tau_x, s tau_y, 0] is attainable;
  ///  3. if s = 1, the largest k in [0, 1] for which [T*, tau_x, tau_y, k tau_z] is;
  ///     otherwise yaw is dropped (k = 0);
  ///  4. of the rotor thrusts that give that wrench, the nearest to B^+ of it (Euclidean).
  /// Steps 2-3 are small linear programs (bounded-variable simplex, Bland's rule) over the
  /// rotor thrusts; step 4 a bounded least-squares problem (primal active set). With no null
  /// space (four rotors) each reduces to a ratio test along the demanded torque; for a quad
  /// whose hover allocation is uniform (quad_x, quad_plus) that is Mixer::
  /// allocate_thrust_priority, which is used, bit for bit.
  RotorVector allocate_thrust_priority(double T, const Vec3& tau) const;
  RotorVector allocate(double T, const Vec3& tau, AllocationMethod method) const {
    return method == AllocationMethod::kClip ? allocate_clip(T, tau)
                                             : allocate_thrust_priority(T, tau);
  }

  const RotorVector& min_thrust() const { return lo_; }
  const RotorVector& max_thrust() const { return hi_; }
  /// The collective thrusts attainable with zero torque, [T_lo, T_hi] [N].
  double zero_torque_thrust_min() const { return T_lo_; }
  double zero_torque_thrust_max() const { return T_hi_; }
  /// The torque each axis can get at collective thrust T (small LPs; for reports and checks).
  ControlAuthority authority(double T) const;
  /// Singular values of B with the torque rows divided by the rotors' largest moment arm
  /// (roll, pitch) and reaction ratio (yaw), so that all four rows are in newtons: their ratio
  /// min/max is the conditioning the constructor tests.
  double scaled_conditioning() const { return conditioning_; }

 private:
  /// Rotor thrusts in the limits achieving wrench w (attainable), nearest to B^+ w.
  RotorVector nearest_in_limits(const Vec4& w, const RotorVector& start) const;

  int n_ = 0;
  bool quad_ = false;          ///< four rotors: B square, the Mixer's products
  bool uniform_quad_ = false;  ///< ... and the Mixer's thrust-priority preconditions hold
  AllocationMatrix B_;
  Eigen::Matrix<double, Eigen::Dynamic, 4, 0, kMaxRotors, 4> B_pinv_;
  std::optional<Mixer> mixer_;
  RotorVector lo_, hi_;
  double T_lo_ = 0.0, T_hi_ = 0.0;
  double conditioning_ = 0.0;
};

/// Sizes of the small LPs: at most kLpMaxRows equality rows and kLpMaxVars variables
/// (fixed-capacity storage: no heap allocation while the allocation runs).
inline constexpr int kLpMaxRows = 8, kLpMaxVars = 2 * kMaxRotors;
using LpMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kLpMaxRows, kLpMaxVars>;
using LpVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kLpMaxVars, 1>;
using LpRows = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kLpMaxRows, 1>;

/// A small linear program: maximise c^T x subject to A x = b, lo <= x <= hi (finite bounds).
/// Dense bounded-variable primal simplex with a phase 1 on artificials and Bland's rule (no
/// cycling); for the allocation's sizes (4 equality rows, at most kMaxRotors + 1 variables).
struct SmallLpResult {
  bool feasible = false;
  LpVector x;
  double objective = 0.0;
  int iterations = 0;
};
SmallLpResult solve_small_lp(const LpVector& c, const LpMatrix& A, const LpRows& b,
                             const LpVector& lo, const LpVector& hi);

}  // namespace dobibs
