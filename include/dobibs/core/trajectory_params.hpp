// The trajectory section: `trajectory.type` selects one reference trajectory, and each one's
// parameters are one alternative of TrajectoryParams with its schema (visit) and factory beside
// it. A new trajectory: a header and a source file of its own (struct, visit,
// make_trajectory_for and the Trajectory subclass) plus, here, an #include, an alternative of
// TrajectoryParams and a row of kTrajectoryTypes.
#pragma once

#include <cstddef>
#include <memory>
#include <variant>

#include "dobibs/core/math.hpp"
#include "dobibs/core/params.hpp"
#include "dobibs/core/reference_params.hpp"

namespace dobibs {

class Trajectory;

/// `figure8`: the paper's figure-8 (trajectory.hpp: Figure8).
struct Figure8Params {
  double A = 1.5, B = 0.75;      ///< amplitudes [m]
  Vec3 center{1.0, 0.0, -0.85};  ///< offset [m]
  double period_start = 20.0;    ///< T(0) [s]
  double period_end = 12.0;      ///< T after the ramp [s]
  double ramp_duration = 8.0;    ///< T ramps linearly over [0, ramp_duration] [s]
  /// How the phase theta is formed: `integrated` (theta' = 2 pi / T(t), exact derivatives) or
  /// `authors` (the authors' PX4 code: theta = 2 pi_a t / T(t) recomputed every call, with the
  /// feed-forward derivatives of sin(2 pi_a t / T) taken as if T were constant).
  enum class Phase { kIntegrated, kAuthors };
  Phase phase = Phase::kIntegrated;
  double authors_pi = 3.14;  ///< the value of pi in the authors' code (phase: authors)
};
inline const Names<Figure8Params::Phase> kFigure8Phases = {
    {"integrated", Figure8Params::Phase::kIntegrated}, {"authors", Figure8Params::Phase::kAuthors}};
template <class V>
void visit(V& v, Figure8Params& p) {
  v("A", p.A, finite());
  v("B", p.B, finite());
  v("center", p.center, finite());
  v("period_start", p.period_start, range(1e-2, 1e6));
  v("period_end", p.period_end, range(1e-2, 1e6));
  v("ramp_duration", p.ramp_duration, nonneg());
  v.choice("phase", p.phase, kFigure8Phases);
  v("authors_pi", p.authors_pi, range(3.0, 3.3));
}
std::unique_ptr<Trajectory> make_trajectory_for(const Figure8Params& p);

/// `hover`: a fixed set-point.
struct HoverParams {
  Vec3 position{0.0, 0.0, -1.0};  ///< p_d [m]
};
template <class V>
void visit(V& v, HoverParams& p) {
  v("position", p.position, finite());
}
std::unique_ptr<Trajectory> make_trajectory_for(const HoverParams& p);

/// `circle`: a horizontal circle at constant angular rate.
struct CircleParams {
  double radius = 1.0;          ///< r [m]
  Vec3 center{0.0, 0.0, -1.0};  ///< [m]
  double period = 10.0;         ///< T [s]
};
template <class V>
void visit(V& v, CircleParams& p) {
  v("radius", p.radius, nonneg());
  v("center", p.center, finite());
  v("period", p.period, range(1e-2, 1e6));
}
std::unique_ptr<Trajectory> make_trajectory_for(const CircleParams& p);

/// The reference trajectory: the alternative trajectory.type selects (kTrajectoryTypes).
/// min_snap, csv, lissajous and step: reference_params.hpp.
using TrajectoryParams = std::variant<Figure8Params, HoverParams, CircleParams, MinSnapParams,
                                      CsvReferenceParams, LissajousParams, StepParams>;

/// trajectory.type's spellings, in the order of TrajectoryParams (the tag is the index).
inline const Choice<std::size_t> kTrajectoryTypes = index_choice<TrajectoryParams>(
    {"figure8", "hover", "circle", "min_snap", "csv", "lissajous", "step"});
/// step: yaw_from and yaw_to both or neither; csv: a path (ParamError naming the key).
void check(const StepParams& p, const TrajectoryParams& t);
void check(const CsvReferenceParams& p, const TrajectoryParams& t);

template <class V>
void visit(V& v, TrajectoryParams& p) {
  std::size_t type = p.index();
  v.one_of("type", type, p, kTrajectoryTypes);
}

}  // namespace dobibs
