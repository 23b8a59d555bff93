#include "dobibs/core/wind.hpp"

#include <cmath>

#include "dobibs/core/gust.hpp"

namespace dobibs {

WindProcess::WindProcess(const WindParams& params, std::uint64_t seed)
    : params_(params), rng_(seed), phi_(std::exp(-params.step / params.time_constant)) {
  using M = WindParams::Model;
  switch (params_.model) {
    case M::kNone:
      w_.setZero();
      break;
    case M::kConstant:
      w_ = params_.mean;
      break;
    case M::kOrnsteinUhlenbeck:
    case M::kJmavsim:
      if (params_.initial) {
        w_ = *params_.initial;
      } else if (params_.stationary_start && params_.model == M::kOrnsteinUhlenbeck) {
        for (int i = 0; i < 3; ++i) w_[i] = params_.mean[i] + params_.sigma[i] * rng_.normal();
      } else if (params_.stationary_start) {
        // jMAVSim's recurrence is AR(1) with a = 1 - Delta/tau driven by one shared normal scaled
        // by Delta sigma: its stationary law has std Delta sigma / sqrt(1 - a^2), axes correlated.
        const double a = 1.0 - params_.step / params_.time_constant;
        const double xi = rng_.normal();
        for (int i = 0; i < 3; ++i)
          w_[i] = params_.mean[i] + params_.step * params_.sigma[i] / std::sqrt(1.0 - a * a) * xi;
      } else {
        w_ = params_.mean;
      }
      break;
    case M::kDryden:
    case M::kVonKarman:
      turbulence_.emplace(
          params_.model == M::kDryden ? TurbulenceForm::kDryden : TurbulenceForm::kVonKarman,
          params_.turbulence, params_.mean, params_.step);
      if (params_.stationary_start) turbulence_->draw_stationary(rng_);
      w_ = params_.mean + turbulence_->velocity();
      break;
    case M::kGust:
    case M::kSinusoid:
    case M::kCsv:
      gust_duration_ =
          params_.gust.length
              ? *params_.gust.length / turbulence_airspeed(params_.turbulence, params_.mean)
              : params_.gust.duration;
      w_ = profile(0.0);
      break;
  }
}

Vec3 WindProcess::profile(double t) const {
  using M = WindParams::Model;
  switch (params_.model) {
    case M::kGust:
      return params_.mean + gust_velocity(params_.gust, gust_duration_, t);
    case M::kSinusoid:
      return params_.mean + sinusoid_velocity(params_.sinusoid, t);
    case M::kCsv:
      return params_.mean + interpolate(params_.csv.series, t);
    default:
      return params_.mean;
  }
}

bool WindProcess::is_stochastic() const {
  using M = WindParams::Model;
  return params_.model != M::kNone && params_.model != M::kConstant;
}

void WindProcess::step() {
  using M = WindParams::Model;
  const Vec3& W = params_.mean;
  ++k_;
  if (params_.model == M::kOrnsteinUhlenbeck) {
    const double gain = std::sqrt(1.0 - phi_ * phi_);
    for (int i = 0; i < 3; ++i)
      w_[i] = W[i] + phi_ * (w_[i] - W[i]) + params_.sigma[i] * gain * rng_.normal();
  } else if (params_.model == M::kJmavsim) {
    const double xi = rng_.normal();
    const double dt = params_.step;
    for (int i = 0; i < 3; ++i)
      w_[i] += dt * (params_.sigma[i] * xi + (W[i] - w_[i]) / params_.time_constant);
  } else if (turbulence_) {
    turbulence_->step(rng_);
    w_ = W + turbulence_->velocity();
  } else if (params_.model != M::kNone && params_.model != M::kConstant) {
    w_ = profile(time());
  }
}

}  // namespace dobibs
