// wind.model none (w = 0) and constant (w = W).
#include <memory>

#include "dobibs/core/wind.hpp"

namespace dobibs {

namespace {

class Steady final : public WindSource {
 public:
  explicit Steady(const Vec3& w) : w_(w) {}
  Vec3 start(RandomStream&) override { return w_; }
  void advance(double, RandomStream&, Vec3&) override {}

 private:
  Vec3 w_;
};

}  // namespace

std::unique_ptr<WindSource> make_wind_source(const SteadyWind&, const WindParams& w) {
  return std::make_unique<Steady>(w.model == WindModel::kNone ? Vec3(Vec3::Zero()) : w.mean);
}

}  // namespace dobibs
