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
};

class MetricsAccumulator final : public SampleSink {
 public:
  /// Throws std::invalid_argument for a NaN window bound or a negative rotor thrust limit
  /// (0: no saturation count). A window with start > end collects nothing (NaN metrics).
  MetricsAccumulator(double window_start, double window_end, double max_rotor_thrust);
  void on_sample(const TraceSample& s) override;
  RunMetrics result() const;

 private:
  double a_, b_, fmax_;
  long n_ = 0, nsat_ = 0;
  double se_ = 0.0, u2_ = 0.0, tau2_ = 0.0, emax_ = 0.0;
  Vec3 se_axis_ = Vec3::Zero();
};

}  // namespace dobibs
