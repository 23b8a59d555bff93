// References beyond the paper's figure-8: minimum-snap polynomials through waypoints, a path
// sampled in a file (smoothed or interpolated), a Lissajous curve and a step. Every one delivers
// p_d and its derivatives to the 4th (the backstepping and SE(3) laws need them) and, when it
// has one, the yaw psi_d with its derivatives (ReferenceSample::yaw). Eigen only: the file
// reader is in io (io/reference_csv.hpp), which hands these classes the arrays.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "dobibs/core/reference_params.hpp"
#include "dobibs/core/trajectory.hpp"

namespace dobibs {

// ---------------------------------------------------------------------------------------------
// Piecewise polynomials in Hermite form.

/// Four channels (x, y, z in N [m]; yaw [rad]) of piecewise polynomials on knots
/// t_0 < ... < t_M; segment k holds p(t) = sum_j c_kj tau^j with tau = (t - t_k) / T_k.
class PiecewisePolynomial {
 public:
  static constexpr int kChannels = 4;
  PiecewisePolynomial() = default;
  /// coeffs[k][ch] = c_k0..c_kD of segment k, channel ch (normalised time).
  PiecewisePolynomial(std::vector<double> knots,
                      std::vector<std::array<std::vector<double>, kChannels>> coeffs);

  int segments() const { return static_cast<int>(coeffs_.size()); }
  int degree() const { return degree_; }
  const std::vector<double>& knots() const { return knots_; }
  /// d^order p_ch / dt^order at t within [t_0, t_M] (clamped to it), from the segment that
  /// holds t (the later one at a knot; `left` picks the earlier one, for continuity checks).
  double derivative(double t, int order, int channel, bool left = false) const;
  /// Derivatives 0..4 of one channel at t.
  std::array<double, 5> derivatives(double t, int channel) const;
  /// The integral of (d^order p / dt^order)^2 over [t_0, t_M] of one channel (exact).
  double squared_integral(int order, int channel) const;
  const std::array<std::vector<double>, kChannels>& coefficients(int segment) const {
    return coeffs_[static_cast<std::size_t>(segment)];
  }

 private:
  int segment_of(double t, bool left) const;
  std::vector<double> knots_;
  std::vector<std::array<std::vector<double>, kChannels>> coeffs_;
  int degree_ = 0;
};

/// Minimises sum_k int_{t_k}^{t_k+1} (p^(m))^2 dt over piecewise polynomials of degree 2m - 1
/// parametrised by their derivatives 0..m-1 at the knots (C^(m-1) by construction; the optimum
/// is C^(2m-2), Richter, Bry & Roy 2013's unconstrained form), one channel at a time, with
///  - `fixed[k][j]`: derivative j at knot k held at that value (nullopt: free), and
///  - optional data: a term (1/lambda) sum_k w_k (p(t_k) - y_k)^2 (lambda > 0) added to the
///    cost (the smoothing spline of order m).
/// The knot unknowns are scaled by the local segment length (y_kj = h_k^j d_kj) so that the
/// sparse SPD system is well conditioned; solved by a sparse LDL^T.
struct HermiteKnotData {
  std::vector<std::vector<std::optional<double>>> fixed;  ///< [knot][derivative]
  std::vector<double> data_weight;                        ///< w_k (empty: no data term)
  std::vector<double> data_value;                         ///< y_k
  double lambda = 0.0;
};
/// The derivatives 0..m-1 at every knot of the optimum (one channel): result[k][j].
std::vector<std::vector<double>> solve_hermite_spline(const std::vector<double>& knots, int m,
                                                      const HermiteKnotData& data);
/// The polynomial of degree 2m - 1 on [0, T] with derivatives d0 (at 0) and d1 (at T), j < m,
/// as coefficients in tau = t / T.
std::vector<double> hermite_coefficients(const std::vector<double>& d0,
                                         const std::vector<double>& d1, double T);

// ---------------------------------------------------------------------------------------------
// Minimum snap through waypoints.

/// The minimum-snap trajectory: per axis (and yaw), degree-7 polynomials through the waypoints
/// at their times, at rest (velocity, acceleration, jerk zero) at the first and last waypoint,
/// minimising int (p'''')^2 dt (Mellinger & Kumar 2011). The optimum is continuous to the 6th
/// derivative at interior waypoints. Before t_0 it holds p_0, after t_M p_M.
class MinSnap final : public Trajectory {
 public:
  /// Throws std::invalid_argument naming the field (waypoints, times, speed, yaw).
  explicit MinSnap(const MinSnapParams& p);
  ReferenceSample evaluate(double t) const override;
  /// t_0 and t_M: snap jumps from and to the holds.
  std::vector<double> breakpoints() const override;
  const PiecewisePolynomial& polynomial() const { return poly_; }
  /// The arrival times used (given or allocated).
  const std::vector<double>& times() const { return poly_.knots(); }

 private:
  PiecewisePolynomial poly_;
  bool has_yaw_ = false;
};

/// The arrival times of `p` (given, or allocated from the speed); throws std::invalid_argument.
std::vector<double> min_snap_times(const MinSnapParams& p);

// ---------------------------------------------------------------------------------------------
// A sampled path (from a CSV file).

/// A reference through sampled positions. Without derivative columns: the quintic smoothing
/// spline of the samples, minimising sum_i w_i (p(t_i) - y_i)^2 + lambda int (p''')^2 dt with
/// w_i the samples' trapezoid weights and lambda = (2 pi f_c)^-6, whose response to a sine of
/// frequency f is ~1 / (1 + (f / f_c)^6); it is C^4 (snap continuous, piecewise linear), the
/// least smoothness the laws need. cutoff 0: the quintic interpolating spline (natural ends).
/// With derivative columns: the degree-9 Hermite interpolant of (p, p', p'', p''', p''''),
/// exact at the samples and C^4. Yaw is unwrapped and smoothed (interpolated) alike. Outside
/// [t_0, t_N] it holds the end positions.
class SampledReference final : public Trajectory {
 public:
  /// Throws std::invalid_argument (fewer than 2 samples, sizes, non-increasing times).
  SampledReference(const SampledPath& path, double cutoff);
  ReferenceSample evaluate(double t) const override;
  std::vector<double> breakpoints() const override;
  const PiecewisePolynomial& polynomial() const { return poly_; }

 private:
  PiecewisePolynomial poly_;
  bool has_yaw_ = false;
};

// ---------------------------------------------------------------------------------------------
// Lissajous and step.

class Lissajous final : public Trajectory {
 public:
  explicit Lissajous(const LissajousParams& p) : p_(p) {}
  ReferenceSample evaluate(double t) const override;

 private:
  LissajousParams p_;
};

class Step final : public Trajectory {
 public:
  explicit Step(const StepParams& p) : p_(p) {}
  ReferenceSample evaluate(double t) const override;
  std::vector<double> breakpoints() const override { return {p_.time}; }

 private:
  StepParams p_;
};

}  // namespace dobibs
