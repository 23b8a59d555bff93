// Theorem 1 checked numerically: along a continuous-time closed loop with a constant d_f, the
// error coordinates x1 = [delta1..delta5] must obey the corrected error system (errata)
//   x1' = A x1 + B(R) d~ + E,  d~' = -o k_df d~,
// and with d_f = 0 the Lyapunov function V5 must be non-increasing, V5' = -sum k_i ||delta_i||^2.
// x1' is the directional derivative of x1(t, y) along the closed-loop vector field, taken by a
// central difference at each output sample, so the check does not depend on output spacing.
#pragma once

#include <string>
#include <vector>

#include "dobibs/core/closed_loop.hpp"
#include "dobibs/core/dobibs_controller.hpp"
#include "dobibs/sim/simulator.hpp"

namespace dobibs {

struct VerifyReport {
  std::string variant;
  std::string status;  ///< run status of the disturbed run
  long samples = 0;
  double max_rel_residual = 0.0;          ///< max_t |x1' - (A x1 + B d~ + E)| / |x1'|
  double max_rel_residual_printed = 0.0;  ///< the same with the paper's printed B and k, no E
  double max_abs_residual = 0.0;          ///< max_t |x1' - (A x1 + B d~ + E)|
  double max_abs_residual_printed = 0.0;
  double k_df = 0.0;                     ///< expected decay rate of d~ (o k_df)
  double observed_decay_rate = 0.0;      ///< least-squares slope of -ln |d~(t)|
  double max_decay_error = 0.0;          ///< max_t |d~(t) - d~(0) e^{-o k_df t}| / |d~(0)|
  double max_V5_dot_nominal = 0.0;       ///< max_t V5' / max_t |V5'| with d_f = 0 (must be <= 0)
  double max_V5_increase_nominal = 0.0;  ///< max_k (V5(t_k+1) - V5(t_k)) / V5(0) with d_f = 0
  double max_rel_V5_identity = 0.0;      ///< max_t |V5' + sum k_i ||delta_i||^2| / max_t |V5'|
  double V5_jump_at_breakpoints = 0.0;  ///< V5 increase across a reference breakpoint (p_d'' jumps)
  bool V5_nonincreasing = false;        ///< between breakpoints
};

/// Error coordinates and d^ at (t, y) of a closed loop (x1 of size 15 with the integral, 12
/// without), and the residual of the corrected and printed error systems given x1'.
struct ErrorSystem {
  const ClosedLoop& loop;
  const DobibsController& ctrl;
  /// x1 and d^ at (t, y).
  void coordinates(double t, std::span<const double> y, Eigen::VectorXd& x1, Vec3& d_hat) const;
  /// x1' along the vector field by a central difference of step h [s].
  Eigen::VectorXd x1_dot(double t, std::span<const double> y, double h = 1e-4) const;
  /// A x1 + B d~ + E (corrected) or A x1 + B_printed d~ (printed) at (t, y).
  Eigen::VectorXd predicted(double t, std::span<const double> y, const Vec3& d_tilde,
                            bool printed) const;
};

/// Run the check for the four variants on `base` (its controller type is replaced; the caller
/// sets ideal actuators, exact sensors, continuous mode and a constant disturbance).
std::vector<VerifyReport> verify_error_dynamics(const Scenario& base);

/// The verification scenario: the paper's vehicle, gains, figure-8 and start, ideal actuators,
/// no wind or noise, continuous control, d_f = [0, -0.45, -5] N, tight tolerances, 10 s.
Scenario verification_scenario();

/// Markdown table of the reports.
std::string format_verify_reports(const std::vector<VerifyReport>& r);

}  // namespace dobibs
