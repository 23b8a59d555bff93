#include "dobibs/core/metrics.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace dobibs {

MetricsAccumulator::MetricsAccumulator(double window_start, double window_end,
                                       double max_rotor_thrust, bool estimate)
    : a_(window_start), b_(window_end), fmax_(max_rotor_thrust), estimate_(estimate) {
  // An empty window (start after end, e.g. a short test run) is allowed: no samples, NaN metrics.
  if (std::isnan(window_start) || std::isnan(window_end))
    throw std::invalid_argument("MetricsAccumulator: window [" + std::to_string(window_start) +
                                ", " + std::to_string(window_end) + "] is not a number");
  if (!(max_rotor_thrust >= 0.0))
    throw std::invalid_argument("MetricsAccumulator: max_rotor_thrust must be >= 0");
}

void MetricsAccumulator::on_sample(const TraceSample& s) {
  // Window is closed: [a, b], with a small slack for samples on the grid.
  if (s.t < a_ - 1e-9 || s.t > b_ + 1e-9) return;
  const Vec3 e = s.p - s.ref.d[0];
  ++n_;
  se_truth_ += e.squaredNorm();
  if (!estimate_) {
    se_ += e.squaredNorm();
    se_axis_ += e.cwiseProduct(e);
    emax_ = std::max(emax_, e.norm());
  }
  // What the law was fed against its reference, where the loop has an estimate.
  const Vec3& ee = s.estimate_error;
  if (ee.allFinite()) {
    ++n_est_;
    se_est_ += ee.squaredNorm();
    if (estimate_) {
      se_ += ee.squaredNorm();
      se_axis_ += ee.cwiseProduct(ee);
      emax_ = std::max(emax_, ee.norm());
    }
  }
  u2_ += s.command.thrust * s.command.thrust;
  tau2_ += s.command.torque.squaredNorm();
  const auto& f = s.plant.rotor_command;
  if (fmax_ > 0.0 && (f.minCoeff() <= 0.0 || f.maxCoeff() >= fmax_)) ++nsat_;
}

RunMetrics MetricsAccumulator::result() const {
  RunMetrics m;
  m.samples = n_;
  if (n_ == 0) return m;
  const double n = static_cast<double>(n_);
  m.rmse_truth = std::sqrt(se_truth_ / n);
  // Every window sample carries an estimate, or the estimate metric is undefined (NaN).
  if (n_est_ == n_) m.rmse_estimate = std::sqrt(se_est_ / n);
  const bool defined = !estimate_ || n_est_ == n_;
  m.rmse = defined ? std::sqrt(se_ / n) : std::numeric_limits<double>::quiet_NaN();
  m.rmse_axis = defined ? Vec3((se_axis_ / n).cwiseSqrt())
                        : Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  m.max_error = defined ? emax_ : std::numeric_limits<double>::quiet_NaN();
  m.thrust_rms = std::sqrt(u2_ / n);
  m.torque_rms = std::sqrt(tau2_ / n);
  m.saturation_fraction = nsat_ / n;
  return m;
}

}  // namespace dobibs
