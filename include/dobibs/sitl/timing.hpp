// Multi-rate timing of the SITL replica (docs/implementation-facts.md §1): a periodic task
// whose periods jitter (jMAVSim's wall-clock timer stepping in whole milliseconds; PX4 tasks
// woken by publications), uORB's subscription-interval semantics, and the measured dt that the
// controllers' integrators use.
#pragma once

#include <cstdint>

#include "dobibs/core/random.hpp"

namespace dobibs::sitl {

/// Periods T_k = quantise(mean + spread * sqrt(3) * U(-1, 1)): uniform jitter of standard
/// deviation `spread`, then, when quantum > 0, rounded to a multiple of quantum *stochastically*
/// (down with probability 1 - frac, up with probability frac), which keeps the mean exactly and
/// adds variance E[frac (1 - frac)] quantum^2. Every period is at least `min_period` (jMAVSim's
/// step = max(dt, 1 ms)).
struct JitterParams {
  double mean = 0.004;       ///< mean period [s]
  double spread = 0.0;       ///< std of the continuous jitter [s]
  double quantum = 0.0;      ///< period grid [s] (0.001: whole milliseconds); 0 = none
  double min_period = 0.0;   ///< lower bound of a period [s]
};

class JitteredClock {
 public:
  JitteredClock(const JitterParams& params, std::uint64_t seed, double t0 = 0.0);
  /// Time of the next tick.
  double next_event_time() const { return next_; }
  /// Consume the tick at next_event_time(); returns its time and schedules the next one.
  double advance();
  /// Draw one period (used by advance; public for tests).
  double draw_period();

 private:
  JitterParams params_;
  RandomStream rng_;
  double next_;
};

/// uORB orb_set_interval semantics: a subscriber with interval I is woken by the first
/// publication at least I after its previous wake-up (I = 0: every publication).
class IntervalSubscription {
 public:
  explicit IntervalSubscription(double interval) : interval_(interval) {}
  /// A publication at time t: true when it wakes the subscriber.
  bool on_publication(double t);
  double last_wake() const { return last_; }

 private:
  double interval_;
  double last_ = 0.0;
  bool woken_ = false;
};

/// The first time in a strictly periodic publication train (phase, period) at or after
/// t_prev + interval: when a subscriber with that interval next wakes.
double first_publication_after_interval(double t_prev, double interval, double pub_phase,
                                        double pub_period);

/// The measured dt of a task woken at irregular times: t - t_previous, `first_dt` at the first
/// wake-up (PX4 modules start their integrators with a small fixed dt).
class MeasuredDt {
 public:
  explicit MeasuredDt(double first_dt) : first_dt_(first_dt) {}
  double tick(double t);

 private:
  double first_dt_;
  double last_ = 0.0;
  bool started_ = false;
};

}  // namespace dobibs::sitl
