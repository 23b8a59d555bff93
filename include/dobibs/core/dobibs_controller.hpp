// The paper's disturbance observer-based integral backstepping law (Section 3) and its three
// reductions (Section 4): BS, DOB-BS, IBS, DOB-IBS, selected by two flags:
//   iota = 1 with the integral state delta1, o = 1 with the disturbance observer (2).
// Printed errors of the paper are corrected as in docs/errata.md (errata 1-8);
// the arrangement follows the errata's appendix, one small function per backstepping step.
#pragma once

#include "dobibs/core/controller.hpp"

namespace dobibs {

/// The controller's model and gains, fully resolved.
struct DobibsModel {
  double m = 1.6;                  ///< mass [kg]
  Vec3 J{0.03, 0.03, 0.05};        ///< diag inertia [kg m^2]
  double g = 9.81;                 ///< gravity [m/s^2]
};

class DobibsController final : public Controller {
 public:
  DobibsController(bool integral, bool observer, const BacksteppingGains& gains,
                   const DobibsModel& model, const YawParams& yaw, const ControllerClamps& clamps,
                   double initial_thrust, double min_thrust);

  std::string name() const override;
  int state_size() const override { return n_; }
  std::vector<std::string> state_names() const override;
  void initial_state(double t, const Measurement& y, std::span<double> x0) const override;
  ControllerStatus evaluate(double t, const Measurement& y, const ReferenceSample& ref,
                            std::span<const double> x, std::span<double> x_dot,
                            ControlCommand& cmd, ControllerLog* log) const override;
  void project_state(std::span<double> x) const override;

  bool integral() const { return iota_; }
  bool observer() const { return obs_; }
  /// Corrected constants (errata): alpha3' = beta + c4 d~, beta' = beta'_hat + c_beta d~,
  /// alpha4' = alpha4'_hat + k P d~.
  double c4() const;
  double c_beta() const;
  double k_const() const;
  const BacksteppingGains& gains() const { return gains_; }
  const DobibsModel& model() const { return model_; }

  // Offsets into the state vector (-1 when absent).
  int delta1_offset() const { return iota_ ? 0 : -1; }
  int z_offset() const { return obs_ ? (iota_ ? 3 : 0) : -1; }
  int u_offset() const { return n_ - 1; }

 private:
  bool iota_, obs_;
  BacksteppingGains gains_;
  DobibsModel model_;
  YawParams yaw_;
  ControllerClamps clamps_;
  double u0_, u_min_;
  int n_;
};

}  // namespace dobibs
