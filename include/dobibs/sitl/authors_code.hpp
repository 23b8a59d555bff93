// The controller stage of the SITL replica: one loop of the law on the estimate, at the measured
// dt. With every option off (AuthorsCodeParams{}) one call is exactly the simulator's sampled
// tick for any law (forward Euler on the measured dt, or the next state of a discrete law; the
// law sees the stored state; the output is its command).
//
// "The authors' code as flown" (docs/sitl-code-as-flown.md §4, params.enabled): what
// mc_dobibs_control did on every loop around the backstepping law, as named options. The law
// itself is untouched; the wrapper decides which state values it sees (integrate-then-use, the
// 2019 per-loop reset, clamps, the d^ clamp, the z stop, u from the previous loop), and what
// leaves the loop (the 2019 altitude PID and its /110 + 0.63 map, the 2019 extra torque terms,
// the authors' yaw law). It needs the backstepping law (DobibsController), whose state channels
// delta1, z and u it reads.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "dobibs/core/dobibs_controller.hpp"
#include "dobibs/core/trajectory.hpp"
#include "dobibs/sitl/params.hpp"

namespace dobibs::sitl {

/// What one loop returns (the pipeline's output path turns it into mixer inputs).
struct AuthorsCodeOutput {
  double u = 0.0;  ///< thrust the loop outputs [N] (law thrust)
  /// Body angular acceleration sent as J omega_dot; absent for a law that commands torque only
  /// (its torque is sent instead).
  std::optional<Vec3> omega_dot;
  std::optional<double> thrust_normalised;  ///< pid2019: normalised thrust before its clamp
  Vec3 torque_extra = Vec3::Zero();         ///< normalised, added to J omega_dot before clamps
  ControlCommand command;  ///< the law's own physical (u, tau) for ideal paths/logs
  ControllerStatus status = ControllerStatus::kOk;
};

/// The 2019 extra torque terms (§1.7) as a function of the loop's inputs and their state.
struct TorqueExtras2019 {
  // state
  Vec3 I = Vec3::Zero();       ///< I_0 (of eb_y), I_1 (of eb_x), I_psi (of psi)
  Vec3 W_prev = Vec3::Zero();  ///< previous W (integral freeze)
  Vec3 omega_prev = Vec3::Zero();
  bool has_prev = false;
  /// The normalised extra torque of one loop; resets the integrals first when `reset`.
  Vec3 step(double dt, const Mat3& R, const Vec3& e, const Vec3& e_v, const Vec3& omega,
            bool reset);
};

/// The authors' yaw law (§0): omega3' in the ZYX Euler form, with psi_d = 0.
double authors_yaw_acceleration(const Mat3& R, const Vec3& omega, double omega2_dot, double k_psi1,
                                double k_psi2);

class AuthorsCodeLaw {
 public:
  /// `k_df` and `mass` are the law's observer gain and model mass (for the d^ clamp: d^ = z +
  /// k_df m v is affine in z, so the clamped d^ is obtained by shifting the z the law sees).
  /// `record_log`: keep the law's log of the last loop (log()); off, the law runs without one.
  /// std::invalid_argument when params.enabled and the law is not the backstepping law.
  AuthorsCodeLaw(std::unique_ptr<Controller> law, std::unique_ptr<Trajectory> reference,
                 const AuthorsCodeParams& params, double k_df, double mass, bool record_log = true);

  /// The law's initial state (delta1 = 0, z = z_carry_over, u = u0): switch-on, or the start of
  /// a hover phase before it (then set_active(false) until switch-on).
  void init(double t, const Measurement& y);
  /// Active mode (after switch-on; the default) or not (hover before it): selects the loops
  /// that integrator_reset and observer_gate treat differently (docs/sitl-code-as-flown.md §4).
  void set_active(bool active) { active_ = active; }
  bool active() const { return active_; }
  /// One controller loop at time t with measured dt.
  AuthorsCodeOutput step(double t, double dt, const Measurement& y);
  /// One loop in hover mode, before switch-on (docs/sitl-code-as-flown.md §1.9, §2.5), on the
  /// fixed reference `ref`; the output is ignored by the caller. `every_loop_after_use` (2019):
  /// nothing is reset, delta1, u and I_z integrate (unclamped as configured); `before_switch_on`
  /// (2020): delta1, z, u are reset to the switch-on state before the updates; observer_gate
  /// `active_only` (2019's obs = 0): d^ = z and z' = 0. Defined in procedure.cpp.
  AuthorsCodeOutput hover_step(double t, double dt, const Measurement& y,
                               const ReferenceSample& ref);
  /// Set the u-state and the u the next loop sees [N] (the module's initial thrust state;
  /// backstepping law only).
  void set_thrust_state(double u);

  /// The law's log of the last loop (u and omega_dot as the loop output them); empty when
  /// made without record_log.
  std::span<const double> log() const;
  /// One 3-vector / scalar channel of log() by name (e.g. "delta1", "d_hat", "u_dot"); NaN
  /// when the law logs no such channel.
  Vec3 log_vec3(const std::string& channel) const;
  double log_scalar(const std::string& channel) const;
  const std::vector<double>& state() const { return x_; }
  double u_for_next_loop() const { return u_next_; }
  const Controller& law() const { return *law_; }
  const Trajectory& reference() const { return *ref_; }

 private:
  AuthorsCodeOutput paper_step(double t, double dt, const Measurement& y,
                               const ReferenceSample& ref);
  AuthorsCodeOutput flown_step(double t, double dt, const Measurement& y,
                               const ReferenceSample& ref);
  ControllerStatus eval(double t, const Measurement& y, const ReferenceSample& ref,
                        const std::vector<double>& x, ControlCommand& cmd, bool with_log);
  static double clamp_abs(double v, double c) { return c > 0 ? std::clamp(v, -c, c) : v; }

  std::unique_ptr<Controller> law_;
  const DobibsController* backstepping_ = nullptr;  ///< law_ when it is the backstepping law
  std::unique_ptr<Trajectory> ref_;
  AuthorsCodeParams p_;
  double k_df_, mass_;
  std::array<int, 3> i_delta1_{-1, -1, -1}, i_z_{-1, -1, -1};
  int i_u_ = -1;
  std::vector<double> x_, x_dot_;
  double u_next_ = 0.0;  ///< u the law sees in the next loop (2019: u_k; paper: the state)
  double u0_ = 0.0;      ///< u of the initial state (2020's u_switch_on)
  bool active_ = true;
  double I_z_ = 0.0;  ///< 2019 altitude-error integral
  TorqueExtras2019 extras_;
  std::optional<ChannelValues> log_;
};

}  // namespace dobibs::sitl
