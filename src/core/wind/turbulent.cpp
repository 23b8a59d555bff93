// wind.model dryden and von_karman: W plus the turbulence filters (turbulence.hpp).
#include <memory>

#include "dobibs/core/wind.hpp"

namespace dobibs {

namespace {

class TurbulentWind final : public WindSource {
 public:
  TurbulentWind(TurbulenceForm form, const TurbulenceWind& p, const Vec3& mean, double step)
      : turbulence_(form, p.turbulence, mean, step), W_(mean), stationary_(p.stationary_start) {}
  Vec3 start(RandomStream& rng) override {
    if (stationary_) turbulence_.draw_stationary(rng);
    return W_ + turbulence_.velocity();
  }
  void advance(double, RandomStream& rng, Vec3& w) override {
    turbulence_.step(rng);
    w = W_ + turbulence_.velocity();
  }
  const Turbulence* turbulence() const override { return &turbulence_; }

 private:
  Turbulence turbulence_;
  Vec3 W_;
  bool stationary_;
};

}  // namespace

std::unique_ptr<WindSource> make_wind_source(const TurbulenceWind& p, const WindParams& w) {
  const TurbulenceForm form =
      w.model == WindModel::kVonKarman ? TurbulenceForm::kVonKarman : TurbulenceForm::kDryden;
  return std::make_unique<TurbulentWind>(form, p, w.mean, w.step);
}
void check(const TurbulenceWind& p, const WindParams& w) {
  // The filters' fastest time constant is ~0.1 L / V; the exact discretisation holds for any
  // step, but a step far beyond L / V samples the gust too coarsely to mean anything.
  const TurbulenceScales sc = resolve_scales(p.turbulence);
  const double T = sc.length.minCoeff() / turbulence_airspeed(p.turbulence, w.mean);
  if (w.step > T)
    throw ParamError("step", "expected a step below the shortest turbulence time scale L/V = " +
                                 format_double(T) + " s");
}

}  // namespace dobibs
