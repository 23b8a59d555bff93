#include "dobibs/core/sensors.hpp"

#include <cassert>
#include <cmath>

namespace dobibs {

namespace {
constexpr const char* kStreamNames[SensorSuite::kChannels] = {
    "sensor.position", "sensor.velocity", "sensor.attitude", "sensor.body_rate"};
// Visibility times are compared with this slack so that a sample with delay d taken on the
// grid is visible at exactly t_k + d despite rounding.
constexpr double kTimeSlack = 1e-9;
}  // namespace

SensorSuite::SensorSuite(const SensorParams& p, std::uint64_t seed)
    : params_{p.position, p.velocity, p.attitude, p.body_rate},
      rng_{RandomStream(derive_seed(seed, kStreamNames[0])),
           RandomStream(derive_seed(seed, kStreamNames[1])),
           RandomStream(derive_seed(seed, kStreamNames[2])),
           RandomStream(derive_seed(seed, kStreamNames[3]))} {
  for (const auto& c : params_) exact_ = exact_ && c.rate <= 0.0;
}

void SensorSuite::sample(int c, double t, const Measurement& truth) {
  assert(c >= 0 && c < static_cast<int>(params_.size()) && "sensor channel out of range");
  const auto& cp = params_[c];
  Entry e;
  e.visible_at = t + cp.delay;
  Vec3 n;
  for (int i = 0; i < 3; ++i)
    n[i] = cp.noise_std[i] > 0.0 ? cp.noise_std[i] * rng_[c].normal() : 0.0;
  switch (c) {
    case kPosition:
      e.a = truth.p + n;
      break;
    case kVelocity:
      e.a = truth.v + n;
      break;
    case kBodyRate:
      e.a = truth.omega + n;
      break;
    case kAttitude:
      // Small-angle attitude noise in the body frame: R_meas = R exp(S(n)).
      e.R =
          truth.R *
          Eigen::AngleAxisd(n.norm(), n.norm() > 0 ? Vec3(n.normalized()) : kN3).toRotationMatrix();
      break;
  }
  if (cp.lowpass_cutoff > 0.0) {
    // First-order low-pass, exact for a held input: y += (1 - exp(-2 pi fc / rate)) (x - y).
    const double a = 1.0 - std::exp(-2.0 * M_PI * cp.lowpass_cutoff / cp.rate);
    if (!has_filtered_[c]) {
      filtered_[c] = e;
      has_filtered_[c] = true;
    } else if (c == kAttitude) {
      const Quat q0(filtered_[c].R), q1(e.R);
      filtered_[c].R = q0.slerp(a, q1).toRotationMatrix();
    } else {
      filtered_[c].a += a * (e.a - filtered_[c].a);
    }
    filtered_[c].visible_at = e.visible_at;
    e = filtered_[c];
  }
  auto& h = history_[c];
  h.push_back(e);
  // Drop entries superseded by a newer visible one.
  while (h.size() >= 2 && h[1].visible_at <= t + kTimeSlack) h.pop_front();
}

Measurement SensorSuite::read(double t, const Measurement& truth) const {
  Measurement y = truth;
  for (int c = 0; c < kChannels; ++c) {
    if (!sampled(c) || history_[c].empty()) continue;
    const auto& h = history_[c];
    // Newest entry visible at t; the first one if none is yet.
    const Entry* e = &h.front();
    for (const auto& x : h)
      if (x.visible_at <= t + kTimeSlack) e = &x;
    switch (c) {
      case kPosition:
        y.p = e->a;
        break;
      case kVelocity:
        y.v = e->a;
        break;
      case kAttitude:
        y.R = e->R;
        break;
      case kBodyRate:
        y.omega = e->a;
        break;
    }
  }
  return y;
}

}  // namespace dobibs
