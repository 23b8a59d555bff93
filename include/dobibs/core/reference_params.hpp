// Parameters of the references beyond the paper's (references.hpp): min_snap, csv, lissajous
// and step, each an alternative of the scenario's `trajectory:` choice (trajectory_params.hpp)
// with its schema (visit) and factory (make_trajectory_for, references.cpp) beside its fields.
// Eigen only: the CSV file is read by the loader (Reader::input, io/reference_csv.hpp).
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dobibs/core/math.hpp"
#include "dobibs/core/params.hpp"

namespace dobibs {

class Trajectory;

/// Parameters of `trajectory.type: min_snap`.
struct MinSnapParams {
  std::vector<Vec3> waypoints;  ///< p_0..p_M in N [m], M >= 1
  /// Arrival times t_0 < ... < t_M [s]; empty: t_0 = 0 and segment k lasts
  /// |p_k+1 - p_k| / speed (consecutive waypoints must then differ).
  std::vector<double> times;
  double speed = 1.0;       ///< average speed of the time allocation [m/s]
  std::vector<double> yaw;  ///< psi at each waypoint [rad], as given (no wrapping); empty: none
};
template <class V>
void visit(V& v, MinSnapParams& p) {
  v("waypoints", p.waypoints, finite());
  v("times", p.times, finite());
  v("speed", p.speed, range(1e-3, 1e3));
  v("yaw", p.yaw, finite());
}
/// Throws std::invalid_argument naming the field (waypoints, times, speed, yaw).
std::unique_ptr<Trajectory> make_trajectory_for(const MinSnapParams& p);

/// A path sampled at times t_i: positions, optional yaw, optional derivative columns.
struct SampledPath {
  std::vector<double> t;    ///< strictly increasing [s]
  std::vector<Vec3> p;      ///< [m] in N
  std::vector<double> yaw;  ///< [rad] (empty: no yaw); unwrapped before use
  /// p', p'', p''', p'''' at the samples (all four, or none): then the reference interpolates
  /// them exactly (degree-9 Hermite) instead of smoothing the positions.
  std::array<std::vector<Vec3>, 4> derivatives;
  bool has_derivatives() const { return !derivatives[0].empty(); }
};

/// Parameters of `trajectory.type: csv`.
struct CsvReferenceParams {
  CsvReferenceParams() {}  // user-provided: as WindCsvParams (GCC 12 maybe-uninitialized)
  std::string path;        ///< CSV file (io/reference_csv.hpp: columns)
  /// Half-amplitude frequency f_c [Hz] of the quintic smoothing spline: the positions are
  /// low-passed by ~1 / (1 + (f / f_c)^6); 0: interpolate the samples exactly.
  double cutoff = 0.0;
  SampledPath path_data;  ///< read by the loader from `path` (io/reference_csv.hpp)
};
template <class V>
void visit(V& v, CsvReferenceParams& p) {
  v.input("path", p.path, p.path_data);
  v("cutoff", p.cutoff, range(0.0, 1e4));
}
std::unique_ptr<Trajectory> make_trajectory_for(const CsvReferenceParams& p);

/// Parameters of `trajectory.type: lissajous`: p_d = center + A o sin(2 pi f t + phi).
struct LissajousParams {
  Vec3 amplitude{1.5, 0.75, 0.0};  ///< A [m]
  Vec3 frequency{0.1, 0.2, 0.0};   ///< f [Hz]
  Vec3 phase = Vec3::Zero();       ///< phi [rad]
  Vec3 center{0.0, 0.0, -1.0};     ///< [m]
};
template <class V>
void visit(V& v, LissajousParams& p) {
  v("amplitude", p.amplitude, finite());
  v("frequency", p.frequency, range(0.0, 1e3));
  v("phase", p.phase, finite());
  v("center", p.center, finite());
}
std::unique_ptr<Trajectory> make_trajectory_for(const LissajousParams& p);

/// Parameters of `trajectory.type: step`: p_d = from for t < time, to afterwards (all
/// derivatives zero); yaw likewise when given.
struct StepParams {
  Vec3 from{0.0, 0.0, -1.0};               ///< [m]
  Vec3 to{1.0, 0.0, -1.0};                 ///< [m]
  double time = 1.0;                       ///< [s]
  std::optional<double> yaw_from, yaw_to;  ///< [rad] (both or neither)
};
template <class V>
void visit(V& v, StepParams& p) {
  v("from", p.from, finite());
  v("to", p.to, finite());
  v("time", p.time, range(0.0, 1e5));
  v("yaw_from", p.yaw_from, finite());
  v("yaw_to", p.yaw_to, finite());
}
std::unique_ptr<Trajectory> make_trajectory_for(const StepParams& p);

}  // namespace dobibs
