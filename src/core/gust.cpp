#include "dobibs/core/gust.hpp"

#include <algorithm>
#include <cmath>

namespace dobibs {

double one_minus_cosine(double t, double onset, double duration) {
  const double x = t - onset;
  if (x < 0.0 || x > duration) return 0.0;
  return 0.5 * (1.0 - std::cos(2.0 * M_PI * x / duration));
}

Vec3 gust_velocity(const GustParams& g, double duration, double t) {
  using S = GustParams::Shape;
  switch (g.shape) {
    case S::kOneMinusCosine: {
      double t0 = g.onset;
      if (g.period > 0.0 && t > g.onset) t0 += g.period * std::floor((t - g.onset) / g.period);
      return g.amplitude * one_minus_cosine(t, t0, duration);
    }
    case S::kStep:
      // On from the first step time at or after the onset: an onset on the wind grid counts as
      // reached there even when k Delta, rounded, falls a few ulps below it.
      return t >= g.onset - kOnsetSlack ? g.amplitude : Vec3::Zero();
    case S::kRamp:
      return g.amplitude * std::clamp((t - g.onset) / duration, 0.0, 1.0);
  }
  return Vec3::Zero();
}

double resolved_duration(const GustParams& g, const Vec3& mean) {
  if (!g.length) return g.duration;
  const double V = g.airspeed ? *g.airspeed : std::max(mean.norm(), g.airspeed_floor);
  return *g.length / V;
}

Vec3 sinusoid_velocity(const SinusoidParams& s, double t) {
  Vec3 w;
  for (int i = 0; i < 3; ++i)
    w[i] = s.amplitude[i] * std::sin(2.0 * M_PI * s.frequency * t + s.phase[i]);
  return w;
}

Vec3 interpolate(const WindSeries& s, double t) {
  if (s.t.empty()) return Vec3::Zero();
  if (t <= s.t.front()) return s.w.front();
  if (t >= s.t.back()) return s.w.back();
  const auto it = std::upper_bound(s.t.begin(), s.t.end(), t);
  const size_t j = static_cast<size_t>(it - s.t.begin());  // s.t[j-1] <= t < s.t[j]
  const double a = (t - s.t[j - 1]) / (s.t[j] - s.t[j - 1]);
  return (1.0 - a) * s.w[j - 1] + a * s.w[j];
}

}  // namespace dobibs
