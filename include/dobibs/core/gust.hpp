// Deterministic wind profiles added to the mean wind: discrete gusts (1-cosine, step, ramp),
// sinusoids and an interpolated time series (docs/disturbances.md).
#pragma once

#include "dobibs/core/scenario.hpp"

namespace dobibs {

/// The 1-cosine gust (CS-25.341 / MIL-F-8785C discrete gust, full wave) as a fraction of its
/// amplitude: (1 - cos(2 pi (t - t0) / d)) / 2 on [t0, t0 + d], 0 elsewhere. Peak 1 at t0 + d/2.
double one_minus_cosine(double t, double onset, double duration);

/// A step gust's onset is reached at times t >= onset - kOnsetSlack [s]: the wind grid's times
/// k Delta carry a rounding error of order 1e-16 k Delta, far below it.
inline constexpr double kOnsetSlack = 1e-9;

/// Gust velocity [m/s] in N at time t: amplitude times the shape, with the 1-cosine repeated
/// every `period` after onset when period > 0. `duration` is the resolved duration [s]
/// (resolved_duration, wind_params.hpp).
Vec3 gust_velocity(const GustParams& g, double duration, double t);

/// A sin(2 pi f t + phase) per axis.
Vec3 sinusoid_velocity(const SinusoidParams& s, double t);

/// Linear interpolation in a series; held at the first / last sample outside its span.
Vec3 interpolate(const WindSeries& s, double t);

}  // namespace dobibs
