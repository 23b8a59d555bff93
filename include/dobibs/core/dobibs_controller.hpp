// The paper's disturbance observer-based integral backstepping law (Section 3) and its three
// reductions (Section 4): BS, DOB-BS, IBS, DOB-IBS, selected by two flags:
//   iota = 1 with the integral state delta1, o = 1 with the disturbance observer (2).
// Printed errors of the paper are corrected as in docs/errata.md (errata 1-8);
// the arrangement follows the errata's appendix, one small function per backstepping step.
#pragma once

#include "dobibs/core/controller.hpp"

namespace dobibs {

/// The controller's model, fully resolved.
using DobibsModel = RigidBodyModel;

/// Intermediates of the backstepping law, typed (the generic log is these, flattened).
struct BacksteppingLog {
  Vec3 d_hat = Vec3::Zero();  ///< disturbance estimate d_f^ [N], eq. (2a)
  Vec3 z = Vec3::Zero();      ///< observer state z_df [N], eq. (2b)
  std::array<Vec3, 5>
      delta{};  ///< delta1 [m s], delta2 [m], delta3 [N s], delta4 [N], delta5 [N/s]
  std::array<Vec3, 4> alpha{};         ///< alpha1 [m], alpha2 [m/s], alpha3 [N], alpha4 [N/s]
  Vec3 beta = Vec3::Zero();            ///< beta [N/s], estimate of alpha3'
  Vec3 beta_dot_hat = Vec3::Zero();    ///< beta'_hat [N/s^2] (errata appendix)
  Vec3 alpha4_dot_hat = Vec3::Zero();  ///< alpha4'_hat [N/s^2], eq. (8)
  Vec3 omega_dot = Vec3::Zero();       ///< assigned body angular acceleration [rad/s^2], eq. (10)
  double u = 0.0;                      ///< thrust state [N]
  double u_dot = 0.0;                  ///< eq. (7) [N/s]
  double V5 = 0.0;                     ///< Lyapunov function 0.5 sum ||delta_i||^2
};

/// Everything one evaluation computes, in the paper's symbols. "_h" marks a hat derivative:
/// the time derivative along the model with d_f replaced by d^ and d^' treated as 0. Filled in
/// order by the step functions of namespace backstepping (each testable on its own).
struct BacksteppingTerms {
  // measured state and reference
  Vec3 p, v, omega;
  Mat3 R;
  Vec3 b1, b2, b3, b3_dot;
  Mat3 P;  // I - b3 b3^T = R (I - n3 n3^T) R^T
  std::array<Vec3, 5> pd;
  // controller state
  Vec3 delta1 = Vec3::Zero(), z = Vec3::Zero();
  double u = 0.0;
  // errors and backstepping quantities
  Vec3 e, e_v, F, d_hat, z_dot, a_hat, delta1_dot;
  Vec3 alpha1, delta2, delta2_dot, alpha2, delta3, h, alpha3, delta4, delta3_dot_h, beta;
  Vec3 q, alpha4, delta5, T_dot, beta_dot_h, q_dot_h, alpha4_dot_h, r;
  double u_dot = 0.0;
  Vec3 omega_dot;
};

/// The law's flags and constants as the step functions need them.
struct BacksteppingLaw {
  double iota, o;  ///< 1 with the integral / the observer, else 0
  BacksteppingGains k;
  DobibsModel model;
};

namespace backstepping {
/// Frame quantities b_i, b3' = R S(omega) n3 (1c), P = I - b3 b3^T.
void frame(BacksteppingTerms& t);
/// Observer, eq. (2): d^ = z + k_df m v, z' = -k_df d^ - k_df F, F = m g n3 - u b3.
void observer(const BacksteppingLaw& L, BacksteppingTerms& t);
/// Steps 1-2: alpha1, delta2 (and delta2'), alpha2, delta3.
void steps_1_2(const BacksteppingLaw& L, BacksteppingTerms& t);
/// Step 3: h = -m alpha2', alpha3, delta4 and beta (eq. (5), errata 1).
void step_3(const BacksteppingLaw& L, BacksteppingTerms& t);
/// Step 4, eq. (7): u', alpha4, delta5.
void step_4(const BacksteppingLaw& L, BacksteppingTerms& t);
/// Hat derivatives (errata appendix) and alpha4'_hat, eq. (8).
void hat_derivatives(const BacksteppingLaw& L, BacksteppingTerms& t);
/// Step 5, eqs. (9)-(10): omega1', omega2' (omega3' = 0 here; the yaw law is applied apart).
void step_5(const BacksteppingLaw& L, BacksteppingTerms& t);
}  // namespace backstepping

class DobibsController final : public Controller {
 public:
  DobibsController(bool integral, bool observer, const BacksteppingGains& gains,
                   const DobibsModel& model, const YawParams& yaw, const ControllerClamps& clamps,
                   double initial_thrust, double min_thrust);

  std::string name() const override;
  std::vector<std::pair<std::string, double>> constants() const override;
  void initial_state(double t, const Measurement& y, std::span<double> x0) const override;
  ControllerStatus evaluate(double t, const Measurement& y, const ReferenceSample& ref,
                            std::span<const double> x, std::span<double> x_dot, ControlCommand& cmd,
                            ChannelValues* log) const override;
  void project_state(std::span<double> x) const override;
  std::vector<RunGuard> guards() const override;
  void guard_values(std::span<const double> x, std::span<double> g) const override;

  /// evaluate() with the typed intermediates (tests, verify).
  ControllerStatus evaluate_terms(const Measurement& y, const ReferenceSample& ref,
                                  std::span<const double> x, std::span<double> x_dot,
                                  ControlCommand& cmd, BacksteppingLog* log) const;

  bool integral() const { return iota_; }
  bool observer() const { return obs_; }
  /// Corrected constants (errata): alpha3' = beta + c4 d~, beta' = beta'_hat + c_beta d~,
  /// alpha4' = alpha4'_hat + k P d~.
  double c4() const;
  double c_beta() const;
  double k_const() const;
  const BacksteppingGains& gains() const { return gains_; }
  const DobibsModel& model() const { return model_; }

  /// The state's channels: delta1 [m s] (with the integral), z [N] (with the observer), u [N].
  /// An absent channel has offset -1.
  ChannelId<3> delta1_channel() const { return delta1_; }
  ChannelId<3> z_channel() const { return z_; }
  ChannelId<1> u_channel() const { return u_; }
  int delta1_offset() const { return delta1_.offset; }
  int z_offset() const { return z_.offset; }
  int u_offset() const { return u_.offset; }

  /// The log's channels (the same for the four variants; zero where a variant has no such term).
  struct LogIds {
    ChannelId<3> d_hat, z;
    std::array<ChannelId<3>, 5> delta;
    std::array<ChannelId<3>, 4> alpha;
    ChannelId<3> beta, omega_dot;
    ChannelId<1> u, u_dot, V5;
  };
  const LogIds& log_ids() const { return ids_; }

 private:
  bool iota_, obs_;
  BacksteppingGains gains_;
  DobibsModel model_;
  YawParams yaw_;
  ControllerClamps clamps_;
  double u0_, u_min_;
  int n_;
  ChannelId<3> delta1_, z_;
  ChannelId<1> u_;
  LogIds ids_;
};

/// The backstepping law of a config (one of the paper's four types), built concretely: for the
/// tools that check this law's own theorem (verify).
std::unique_ptr<DobibsController> make_dobibs_controller(const ControllerParams& p,
                                                         const VehicleParams& plant);

}  // namespace dobibs
