// What the controller sees. Each channel (position, velocity, attitude, body rate) is either
// exact (rate 0, read continuously from the truth) or sampled at `rate` with white Gaussian
// noise, an optional first-order low-pass on the samples, and a transport delay. A sample taken
// at t_k becomes visible at t_k + delay; before the first sample is visible the channel reads its
// first sample (the estimator is assumed initialised at switch-on).
#pragma once

#include <array>
#include <deque>

#include "dobibs/core/controller.hpp"
#include "dobibs/core/random.hpp"

namespace dobibs {

class SensorSuite {
 public:
  enum Channel { kPosition = 0, kVelocity = 1, kAttitude = 2, kBodyRate = 3 };
  static constexpr int kChannels = 4;

  SensorSuite(const SensorParams& params, std::uint64_t seed);
  /// True when every channel is exact: the measurement is the truth.
  bool exact() const { return exact_; }
  bool sampled(int c) const { return params_[c].rate > 0.0; }
  double period(int c) const { return 1.0 / params_[c].rate; }
  double delay(int c) const { return params_[c].delay; }
  /// Take a sample of channel c at time t from the true state.
  void sample(int c, double t, const Measurement& truth);
  /// The measurement visible at time t (exact channels copy `truth`).
  Measurement read(double t, const Measurement& truth) const;

 private:
  struct Entry {
    double visible_at;
    Vec3 a;  // vector channels
    Mat3 R;  // attitude channel
  };
  std::array<SensorChannel, kChannels> params_;
  std::array<RandomStream, kChannels> rng_;
  std::array<std::deque<Entry>, kChannels> history_;
  std::array<Entry, kChannels> filtered_{};
  std::array<bool, kChannels> has_filtered_{};
  bool exact_ = true;
};

}  // namespace dobibs
