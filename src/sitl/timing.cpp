#include "dobibs/sitl/timing.hpp"

#include <algorithm>
#include <cmath>

namespace dobibs::sitl {

JitteredClock::JitteredClock(const JitterParams& params, std::uint64_t seed, double t0)
    : params_(params), rng_(derive_seed(seed, "jittered_clock")), next_(t0) {}

double JitteredClock::draw_period() {
  double T = params_.mean;
  if (params_.spread > 0.0) T += params_.spread * std::sqrt(3.0) * (2.0 * rng_.uniform() - 1.0);
  if (params_.quantum > 0.0) {
    const double k = T / params_.quantum;
    const double lo = std::floor(k);
    T = params_.quantum * (lo + (rng_.uniform() < k - lo ? 1.0 : 0.0));
  }
  return std::max(T, params_.min_period);
}

double JitteredClock::advance() {
  const double t = next_;
  next_ = t + draw_period();
  return t;
}

FixedRateClock::FixedRateClock(double period, double spread, std::uint64_t seed, double t0)
    : period_(period),
      latency_max_(max_latency(spread)),
      rng_(derive_seed(seed, "fixed_rate_clock")),
      grid_(t0),
      next_(t0) {}

double FixedRateClock::max_latency(double spread) { return std::sqrt(6.0) * spread; }

double FixedRateClock::advance() {
  const double t = next_;
  grid_ += period_;
  next_ = latency_max_ > 0.0 ? grid_ + latency_max_ * rng_.uniform() : grid_;
  return t;
}

bool IntervalSubscription::on_publication(double t) {
  if (woken_ && t - last_ < interval_) return false;
  last_ = t;
  woken_ = true;
  return true;
}

double first_publication_after_interval(double t_prev, double interval, double pub_phase,
                                        double pub_period) {
  const double earliest = t_prev + interval;
  const double k = std::ceil((earliest - pub_phase) / pub_period - 1e-9);
  return pub_phase + std::max(k, 0.0) * pub_period;
}

double MeasuredDt::tick(double t) {
  const double dt = started_ ? t - last_ : first_dt_;
  last_ = t;
  started_ = true;
  return dt;
}

}  // namespace dobibs::sitl
