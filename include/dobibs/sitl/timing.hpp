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
  double mean = 0.004;      ///< mean period [s]
  double spread = 0.0;      ///< std of the continuous jitter [s]
  double quantum = 0.0;     ///< period grid [s] (0.001: whole milliseconds); 0 = none
  double min_period = 0.0;  ///< lower bound of a period [s]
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

/// jMAVSim's simulation step (docs/implementation-facts.md, "The vehicle and the simulator"): a
/// `scheduleAtFixedRate` task of the Java executor (Simulator.java of the authors' fork, both
/// histories; not lock-step), so the k-th step runs at t0 + k T + eps_k with a wake-up latency
/// eps_k >= 0 that does not accumulate. eps_k ~ U(0, L) i.i.d., L = sqrt(6) `spread`: the periods
/// T_k = T + eps_k - eps_{k-1} then have mean T (exactly, telescoping) and standard deviation
/// `spread` (var = 2 L^2 / 12), neighbouring periods correlated -1/2. Requires L < T (times
/// strictly increasing). spread = 0: t_k = t_{k-1} + T summed exactly as a plain step counter,
/// and no random draws.
class FixedRateClock {
 public:
  FixedRateClock(double period, double spread, std::uint64_t seed, double t0 = 0.0);
  double next_event_time() const { return next_; }
  /// Consume the step at next_event_time(); returns its time and schedules the next one.
  double advance();
  /// L = sqrt(6) spread: the largest latency [s].
  static double max_latency(double spread);

 private:
  double period_, latency_max_;
  RandomStream rng_;
  double grid_, next_;  ///< t0 + k T (summed), and that plus eps_k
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
