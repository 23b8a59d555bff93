// The wind section: `wind.model` selects one model, and each model's parameters are one
// alternative of a std::variant with its schema (visit), defaults, checks and process factory
// beside it; `mean` and `step` are common to every model. The built-in models' sources are in
// src/core/wind/, one file per model. A new model: include/dobibs/core/wind/<name>.hpp (its
// struct, visit, make_wind_source and, if it needs one, check) and src/core/wind/<name>.cpp
// (its WindSource), plus, here, an enumerator of WindModel, the #include, an alternative of
// WindModelParams and a row of kWindModels.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "dobibs/core/math.hpp"
#include "dobibs/core/params.hpp"

namespace dobibs {

struct WindParams;
class WindSource;

/// The tag `wind.model` (WindParams::Model).
enum class WindModel {
  kNone,
  kConstant,
  kOrnsteinUhlenbeck,
  kJmavsim,
  kDryden,
  kVonKarman,
  kGust,
  kSinusoid,
  kCsv
};

/// `none` (w = 0) and `constant` (w = W): no keys of their own.
struct SteadyWind {};
template <class V>
void visit(V&, SteadyWind&) {}
std::unique_ptr<WindSource> make_wind_source(const SteadyWind& p, const WindParams& w);

/// `ou` (the paper's Ornstein-Uhlenbeck process) and `jmavsim` (jMAVSim's recurrence): the keys
/// flat in wind:.
struct OuWind {
  double time_constant = 2.0;     ///< tau_w [s]
  Vec3 sigma{6.0, 8.0, 0.0};      ///< ou: stationary std per axis; jmavsim: noise scale [m/s]
  std::optional<Vec3> initial;    ///< w(0); default: W or a stationary draw
  bool stationary_start = false;  ///< draw w(0) from the stationary law
};
template <class V>
void visit(V& v, OuWind& p) {
  v("time_constant", p.time_constant, positive());
  v("sigma", p.sigma, nonneg());
  v("initial", p.initial, finite());
  v("stationary_start", p.stationary_start);
}
/// jmavsim: step < time_constant (its recurrence is unstable beyond).
void check(const OuWind& p, const WindParams& w);
std::unique_ptr<WindSource> make_wind_source(const OuWind& p, const WindParams& w);

/// Dryden / von Karman turbulence (MIL-F-8785C low-altitude forms; docs/disturbances.md).
struct TurbulenceParams {
  enum class Severity { kLight, kModerate, kSevere };
  Severity severity = Severity::kLight;  ///< sets W20 = 15 / 30 / 45 kt
  double altitude = 3.048;               ///< h [m], floored at 10 ft = 3.048 m
  std::optional<Vec3> sigma;             ///< (sigma_u, sigma_v, sigma_w) [m/s]; default: severity
  std::optional<Vec3> scale_length;      ///< (L_u, L_v, L_w) [m]; default: from the altitude
  std::optional<double> airspeed;        ///< V [m/s] that sets the time scale; default below
  double airspeed_floor = 1.0;           ///< default V = max(|W|, airspeed_floor) [m/s]
};
inline const Names<TurbulenceParams::Severity> kSeverities = {
    {"light", TurbulenceParams::Severity::kLight},
    {"moderate", TurbulenceParams::Severity::kModerate},
    {"severe", TurbulenceParams::Severity::kSevere}};
template <class V>
void visit(V& v, TurbulenceParams& p) {
  v.choice("severity", p.severity, kSeverities);
  v("altitude", p.altitude, range(0.0, 304.8));
  v("sigma", p.sigma, range(0.0, 100.0));
  v("scale_length", p.scale_length, range(1e-3, 1e5));
  v("airspeed", p.airspeed, range(0.1, 1000.0));
  v("airspeed_floor", p.airspeed_floor, range(0.1, 1000.0));
}
/// `dryden`, `von_karman` (the same keys; the tag picks the spectrum): wind.turbulence and
/// wind.stationary_start.
struct TurbulenceWind {
  TurbulenceParams turbulence;
  bool stationary_start = false;  ///< draw the filters' state from their stationary law
};
template <class V>
void visit(V& v, TurbulenceWind& p) {
  v("stationary_start", p.stationary_start);
  v.section("turbulence", p.turbulence);
}
/// step <= the shortest turbulence time scale min(L) / V.
void check(const TurbulenceWind& p, const WindParams& w);
std::unique_ptr<WindSource> make_wind_source(const TurbulenceWind& p, const WindParams& w);

/// `gust`: a discrete gust added to the mean wind (1-cosine, step or ramp, optionally repeated),
/// the keys under wind.gust.
struct GustParams {
  enum class Shape { kOneMinusCosine, kStep, kRamp };
  Shape shape = Shape::kOneMinusCosine;
  Vec3 amplitude{0.0, -5.0, 0.0};  ///< peak gust velocity (direction and size) in N [m/s]
  double onset = 5.0;              ///< t_0 [s]
  double duration = 2.0;           ///< d [s]: 1-cosine length / ramp rise time
  std::optional<double> length;    ///< gust length [m]; duration = length / V if set
  double period = 0.0;             ///< repeat every period [s] (1-cosine only); 0: once
  std::optional<double> airspeed;  ///< V [m/s] of `length`; default max(|W|, airspeed_floor)
  double airspeed_floor = 1.0;     ///< floor of the default V [m/s]
};
inline const Names<GustParams::Shape> kGustShapes = {
    {"one_minus_cosine", GustParams::Shape::kOneMinusCosine},
    {"step", GustParams::Shape::kStep},
    {"ramp", GustParams::Shape::kRamp}};
template <class V>
void visit(V& v, GustParams& p) {
  v.choice("shape", p.shape, kGustShapes);
  v("amplitude", p.amplitude, range(-200.0, 200.0));
  v("onset", p.onset, range(0.0, 1e5));
  v("duration", p.duration, range(1e-3, 1e5));
  v("length", p.length, range(1e-3, 1e6));
  v("period", p.period, range(0.0, 1e5));
  v("airspeed", p.airspeed, range(0.1, 1000.0));
  v("airspeed_floor", p.airspeed_floor, range(0.1, 1000.0));
}
template <class V>
void visit_alternative(V& v, GustParams& p) {
  v.section("gust", p);
}
/// The gust's duration d [s]: length / V when a length is set, else `duration`.
double resolved_duration(const GustParams& g, const Vec3& mean);
/// period: 0 unless one_minus_cosine, and then 0 or at least the duration.
void check(const GustParams& p, const WindParams& w);
std::unique_ptr<WindSource> make_wind_source(const GustParams& p, const WindParams& w);

/// `sinusoid`: A sin(2 pi f t + phase) per axis added to the mean, the keys under wind.sinusoid.
struct SinusoidParams {
  Vec3 amplitude{0.0, 2.0, 0.0};  ///< A [m/s]
  double frequency = 0.2;         ///< f [Hz]
  Vec3 phase = Vec3::Zero();      ///< [rad]
};
template <class V>
void visit(V& v, SinusoidParams& p) {
  v("amplitude", p.amplitude, range(-200.0, 200.0));
  v("frequency", p.frequency, range(0.0, 1e4));
  v("phase", p.phase, finite());
}
template <class V>
void visit_alternative(V& v, SinusoidParams& p) {
  v.section("sinusoid", p);
}
std::unique_ptr<WindSource> make_wind_source(const SinusoidParams& p, const WindParams& w);

/// A measured wind time series (t, w_n, w_e, w_d), linearly interpolated, held at its ends.
struct WindSeries {
  std::vector<double> t;  ///< strictly increasing [s]
  std::vector<Vec3> w;    ///< [m/s] in N
};
/// `csv`: a measured series added to the mean, the keys under wind.csv.
struct WindCsvParams {
  WindCsvParams() {
  }  // user-provided: GCC 12 warns (maybe-uninitialized) on value-initialised copies
  std::string path;   ///< CSV file with header t,wn,we,wd, relative to the config naming it
  WindSeries series;  ///< read by the loader from `path` (io/wind_csv.hpp)
};
template <class V>
void visit(V& v, WindCsvParams& p) {
  v.input("path", p.path, p.series);
}
template <class V>
void visit_alternative(V& v, WindCsvParams& p) {
  v.section("csv", p);
}
/// path: a file name.
void check(const WindCsvParams& p, const WindParams& w);
std::unique_ptr<WindSource> make_wind_source(const WindCsvParams& p, const WindParams& w);

/// The models' parameters: the alternative wind.model selects (kWindModels).
using WindModelParams =
    std::variant<SteadyWind, OuWind, TurbulenceWind, GustParams, SinusoidParams, WindCsvParams>;

/// wind.model's spellings and the alternative each selects.
inline const Choice<WindModel> kWindModels = {
    {{"none", WindModel::kNone, alternative_index_v<WindModelParams, SteadyWind>},
     {"constant", WindModel::kConstant, alternative_index_v<WindModelParams, SteadyWind>},
     {"ou", WindModel::kOrnsteinUhlenbeck, alternative_index_v<WindModelParams, OuWind>},
     {"jmavsim", WindModel::kJmavsim, alternative_index_v<WindModelParams, OuWind>},
     {"dryden", WindModel::kDryden, alternative_index_v<WindModelParams, TurbulenceWind>},
     {"von_karman", WindModel::kVonKarman, alternative_index_v<WindModelParams, TurbulenceWind>},
     {"gust", WindModel::kGust, alternative_index_v<WindModelParams, GustParams>},
     {"sinusoid", WindModel::kSinusoid, alternative_index_v<WindModelParams, SinusoidParams>},
     {"csv", WindModel::kCsv, alternative_index_v<WindModelParams, WindCsvParams>}},
    {}};

/// Wind velocity w in N: the model (tag) and its parameters, the mean wind W and the step of the
/// wind process (common to every model).
struct WindParams {
  WindParams() {}  // user-provided: GCC 12 warns (maybe-uninitialized) on value-initialised copies
  using Model = WindModel;
  Model model = Model::kOrnsteinUhlenbeck;
  Vec3 mean{0.0, -15.0, 0.0};         ///< W [m/s] (also the constant wind); unused by none
  double step = 0.004;                ///< Delta: the grid of every model that changes in time [s]
  WindModelParams params = OuWind{};  ///< the alternative `model` selects

  /// Sets `model`; `params` starts from the new model's defaults when its alternative changes
  /// (kept otherwise: ou <-> jmavsim, dryden <-> von_karman).
  void select(Model m) { select_alternative(model, params, kWindModels, m); }
  /// True unless the wind is steady (none, constant): the simulator stops at every step.
  bool changes_in_time() const { return !std::holds_alternative<SteadyWind>(params); }
  /// The chosen model's parameters; std::bad_variant_access for another model's.
  OuWind& ou() { return std::get<OuWind>(params); }
  const OuWind& ou() const { return std::get<OuWind>(params); }
  TurbulenceWind& turbulence() { return std::get<TurbulenceWind>(params); }
  const TurbulenceWind& turbulence() const { return std::get<TurbulenceWind>(params); }
  GustParams& gust() { return std::get<GustParams>(params); }
  const GustParams& gust() const { return std::get<GustParams>(params); }
  SinusoidParams& sinusoid() { return std::get<SinusoidParams>(params); }
  const SinusoidParams& sinusoid() const { return std::get<SinusoidParams>(params); }
  WindCsvParams& csv() { return std::get<WindCsvParams>(params); }
  const WindCsvParams& csv() const { return std::get<WindCsvParams>(params); }
};
template <class V>
void visit(V& v, WindParams& p) {
  v.one_of("model", p.model, p.params, kWindModels);
  v("mean", p.mean, finite());
  v("step", p.step, range(1e-6, 100.0));
}

}  // namespace dobibs
