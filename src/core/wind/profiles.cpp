// wind.model gust, sinusoid and csv: W plus a deterministic profile at the step times k Delta
// (gust.hpp).
#include <memory>
#include <utility>

#include "dobibs/core/gust.hpp"
#include "dobibs/core/wind.hpp"

namespace dobibs {

namespace {

template <class F>
class Profile final : public WindSource {
 public:
  Profile(const Vec3& mean, F f) : W_(mean), f_(std::move(f)) {}
  Vec3 start(RandomStream&) override { return W_ + f_(0.0); }
  void advance(double t, RandomStream&, Vec3& w) override { w = W_ + f_(t); }

 private:
  Vec3 W_;
  F f_;
};
template <class F>
std::unique_ptr<WindSource> profile(const Vec3& mean, F f) {
  return std::make_unique<Profile<F>>(mean, std::move(f));
}

}  // namespace

std::unique_ptr<WindSource> make_wind_source(const GustParams& p, const WindParams& w) {
  const double d = resolved_duration(p, w.mean);
  return profile(w.mean, [p, d](double t) { return gust_velocity(p, d, t); });
}
void check(const GustParams& p, const WindParams& w) {
  if (p.period > 0.0 && p.shape != GustParams::Shape::kOneMinusCosine)
    throw ParamError("gust.period", "expected 0: only the one_minus_cosine gust repeats");
  const double d = resolved_duration(p, w.mean);
  if (p.period > 0.0 && p.period < d)
    throw ParamError("gust.period", "expected a period of at least the gust duration (" +
                                        format_double(d) + " s)");
}

std::unique_ptr<WindSource> make_wind_source(const SinusoidParams& p, const WindParams& w) {
  return profile(w.mean, [p](double t) { return sinusoid_velocity(p, t); });
}

std::unique_ptr<WindSource> make_wind_source(const WindCsvParams& p, const WindParams& w) {
  return profile(w.mean, [s = p.series](double t) { return interpolate(s, t); });
}
void check(const WindCsvParams& p, const WindParams&) {
  if (p.path.empty())
    throw ParamError("csv.path", "expected a CSV file name (t,wn,we,wd) for wind.model csv");
}

}  // namespace dobibs
