// Geometric tracking on SE(3) (T. Lee, M. Leok, N. H. McClamroch, "Geometric tracking control of
// a quadrotor UAV on SE(3)", CDC 2010, arXiv:1003.2005), in this plant's convention: NED, body
// FRD, thrust f along -b3, so m v' = m g e3 - f R e3 + d and J Omega' + Omega x J Omega = M.
//   e_x = x - x_d, e_v = v - x_d',  A = -k_x e_x - k_v e_v - m g e3 + m x_d'',  f = -A . (R e3)
//   b3c = -A/|A|, b2c = (b3c x b1d)/|b3c x b1d|, b1c = b2c x b3c, R_c = [b1c b2c b3c]
//   e_R = 1/2 (R_c^T R - R^T R_c)^v,  e_Omega = Omega - R^T R_c Omega_c
//   M = -k_R e_R - k_Omega e_Omega + Omega x J Omega - J (Omega^ R^T R_c Omega_c - R^T R_c
//   Omega_c')
// Omega_c = (R_c^T R_c')^v and Omega_c' = (R_c^T R_c'' - Omega_c^2)^v are computed exactly from
// A, A', A'': A' and A'' use the model-predicted acceleration error e_a = g e3 - (f/m) b3 - x_d''
// (no disturbance term: the law has no estimate of it), b3' = R Omega^ e3 with the measured
// Omega, and the reference's jerk and snap. The heading is constant (b1d' = b1d'' = 0): the
// references here carry no yaw. The law is stateless.
// Two additions for flying it on rotors (Se3Params): a floor on the collective,
// f = max(-A . R e3, min_collective) (then f' = 0 and e_a uses the floored f), so the rotors keep
// torque authority when the body is tilted past 90 deg from b3c; and, by default, its own
// allocation, so the command is a wrench its rotors can deliver: where roll/pitch would push a
// rotor past full thrust the collective is lowered by that excess (attitude first at the top,
// as PX4's mixer does; thrust priority alone kept a saturated collective and lost all torque
// while falling), then Mixer::allocate_thrust_priority keeps that collective, scales
// roll/pitch to fit and lets yaw give way.
#pragma once

#include "dobibs/core/controller.hpp"
#include "dobibs/core/plant.hpp"

namespace dobibs {

/// Everything one evaluation computes, in Lee's symbols.
struct Se3Terms {
  Vec3 e_x, e_v, e_a, e_a_dot, A, A_dot, A_ddot;
  double f = 0.0, f_dot = 0.0;
  Mat3 R_c, R_c_dot, R_c_ddot;
  Vec3 Omega_c, Omega_c_dot, e_R, e_Omega, M;
  bool floored = false;  ///< f was raised to min_collective (f' = 0)
};

/// The unit vector u = a/|a| and its first two time derivatives, given a, a', a''.
void unit_vector_derivatives(const Vec3& a, const Vec3& a_dot, const Vec3& a_ddot, Vec3& u,
                             Vec3& u_dot, Vec3& u_ddot);
/// vee of a 3x3 matrix: the vector of its skew-symmetric part's entries (S(x)^v = x).
Vec3 vee(const Mat3& S);

class Se3Controller final : public Controller {
 public:
  /// arm_length [m]: the x frame of the law's own allocation (Se3Params::allocation).
  Se3Controller(const Se3Params& p, const RigidBodyModel& model, double arm_length);

  std::string name() const override { return "SE3"; }
  void initial_state(double, const Measurement&, std::span<double>) const override {}
  ControllerStatus evaluate(double t, const Measurement& y, const ReferenceSample& ref,
                            std::span<const double> x, std::span<double> x_dot, ControlCommand& cmd,
                            ChannelValues* log) const override;

  /// The whole law at (y, ref); false where R_c is undefined (A = 0 or b3c parallel to b1d).
  bool terms(const Measurement& y, const ReferenceSample& ref, Se3Terms& t) const;

 private:
  /// Position loop: errors, A, f and A', A'' along the model (e_a without d_f).
  void translational(const Measurement& y, const ReferenceSample& ref, Se3Terms& t) const;
  /// R_c, R_c', R_c'' from b3c(A) and b1d; Omega_c, Omega_c'.
  bool commanded_attitude(Se3Terms& t) const;
  /// Attitude loop: e_R, e_Omega, M.
  void rotational(const Measurement& y, Se3Terms& t) const;
  /// The wrench (f, M) the law's rotors deliver (Se3Params::allocation), or (f, M) unchanged.
  void allocate(const Se3Terms& t, ControlCommand& cmd) const;

  Se3Params p_;
  RigidBodyModel model_;
  Vec3 b1d_;
  Mixer mixer_;
  ChannelId<3> e_x_, e_v_, e_R_, e_Omega_, Omega_c_, Omega_c_dot_;
  ChannelId<1> f_;
};

std::unique_ptr<Controller> make_se3_controller(const ControllerParams& p,
                                                const VehicleParams& plant);

}  // namespace dobibs
