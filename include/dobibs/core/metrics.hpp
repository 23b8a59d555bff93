// Per-run performance metrics, accumulated from output samples.
#pragma once

#include <limits>

#include "dobibs/core/trace.hpp"

namespace dobibs {

struct RunMetrics {
  double rmse =
      std::numeric_limits<double>::quiet_NaN();  ///< RMSE of ||p - p_d|| in the window [m]
  Vec3 rmse_axis = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());  ///< per axis [m]
  double max_error =
      std::numeric_limits<double>::quiet_NaN();  ///< max ||p - p_d|| in the window [m]
  double thrust_rms = std::numeric_limits<double>::quiet_NaN();  ///< RMS of u in the window [N]
  double torque_rms =
      std::numeric_limits<double>::quiet_NaN();  ///< RMS of ||tau|| in the window [N m]
  double saturation_fraction =
      std::numeric_limits<double>::quiet_NaN();  ///< share of window samples with a rotor at 0 or
                                                 ///< T_max
  long samples = 0;                              ///< samples in the window
  /// RMSE of ||p - p_d|| (truth) and of ||p^ - p_d|| (what the law was fed; NaN where the loop
  /// has no estimate) over the window [m]; rmse is one of them (metrics.error).
  double rmse_truth = std::numeric_limits<double>::quiet_NaN();
  double rmse_estimate = std::numeric_limits<double>::quiet_NaN();
};

class MetricsAccumulator final : public SampleSink {
 public:
  /// Throws std::invalid_argument for a NaN window bound or a negative rotor thrust limit
  /// (0: no saturation count). A window with start > end collects nothing (NaN metrics).
  /// `estimate`: rmse, rmse_axis and max_error are of p^ - p_d (metrics.error: estimate).
  MetricsAccumulator(double window_start, double window_end, double max_rotor_thrust,
                     bool estimate = false);
  void on_sample(const TraceSample& s) override;
  RunMetrics result() const;

 private:
  double a_, b_, fmax_;
  bool estimate_;
  long n_ = 0, nsat_ = 0, n_est_ = 0;
  double se_truth_ = 0.0, se_est_ = 0.0, emax_est_ = 0.0;
  Vec3 se_axis_est_ = Vec3::Zero();
  double se_ = 0.0, u2_ = 0.0, tau2_ = 0.0, emax_ = 0.0;
  Vec3 se_axis_ = Vec3::Zero();
};

}  // namespace dobibs
