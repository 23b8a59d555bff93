// wind.model ou (the paper's Ornstein-Uhlenbeck process, discretised exactly) and jmavsim
// (jMAVSim's recurrence).
#include <cmath>
#include <memory>

#include "dobibs/core/wind.hpp"

namespace dobibs {

namespace {

/// The exact discretisation w_{k+1} = W + phi (w_k - W) + sigma sqrt(1 - phi^2) xi_k.
class OrnsteinUhlenbeck final : public WindSource {
 public:
  OrnsteinUhlenbeck(const OuWind& p, const Vec3& mean, double step)
      : p_(p), W_(mean), phi_(std::exp(-step / p.time_constant)) {}
  Vec3 start(RandomStream& rng) override {
    if (p_.initial) return *p_.initial;
    Vec3 w = W_;
    if (p_.stationary_start)
      for (int i = 0; i < 3; ++i) w[i] = W_[i] + p_.sigma[i] * rng.normal();
    return w;
  }
  void advance(double, RandomStream& rng, Vec3& w) override {
    const double gain = std::sqrt(1.0 - phi_ * phi_);
    for (int i = 0; i < 3; ++i)
      w[i] = W_[i] + phi_ * (w[i] - W_[i]) + p_.sigma[i] * gain * rng.normal();
  }

 private:
  OuWind p_;
  Vec3 W_;
  double phi_;
};

/// jMAVSim's recurrence w += Delta (sigma xi + (W - w) / tau), one normal xi for all axes.
class JmavsimWind final : public WindSource {
 public:
  JmavsimWind(const OuWind& p, const Vec3& mean, double step) : p_(p), W_(mean), dt_(step) {}
  Vec3 start(RandomStream& rng) override {
    if (p_.initial) return *p_.initial;
    Vec3 w = W_;
    if (p_.stationary_start) {
      // The recurrence is AR(1) with a = 1 - Delta/tau driven by one shared normal scaled by
      // Delta sigma: its stationary law has std Delta sigma / sqrt(1 - a^2), axes correlated.
      const double a = 1.0 - dt_ / p_.time_constant;
      const double xi = rng.normal();
      for (int i = 0; i < 3; ++i) w[i] = W_[i] + dt_ * p_.sigma[i] / std::sqrt(1.0 - a * a) * xi;
    }
    return w;
  }
  void advance(double, RandomStream& rng, Vec3& w) override {
    const double xi = rng.normal();
    for (int i = 0; i < 3; ++i)
      w[i] += dt_ * (p_.sigma[i] * xi + (W_[i] - w[i]) / p_.time_constant);
  }

 private:
  OuWind p_;
  Vec3 W_;
  double dt_;
};

}  // namespace

std::unique_ptr<WindSource> make_wind_source(const OuWind& p, const WindParams& w) {
  if (w.model == WindModel::kJmavsim) return std::make_unique<JmavsimWind>(p, w.mean, w.step);
  return std::make_unique<OrnsteinUhlenbeck>(p, w.mean, w.step);
}
void check(const OuWind& p, const WindParams& w) {
  if (w.model == WindModel::kJmavsim && w.step >= p.time_constant)
    throw ParamError("step", "expected a step below wind.time_constant for the jmavsim recurrence");
}

}  // namespace dobibs
