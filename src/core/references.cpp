#include "dobibs/core/references.hpp"

#include <Eigen/LU>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace dobibs {

namespace {

/// k! / (k - j)! (the j-th derivative factor of tau^k), 0 for j > k.
double falling(int k, int j) {
  if (j > k) return 0.0;
  double f = 1.0;
  for (int i = 0; i < j; ++i) f *= k - i;
  return f;
}

/// Q(k, l) = int_0^1 (d^m tau^k)(d^m tau^l) dtau for a polynomial of degree D.
Eigen::MatrixXd cost_matrix(int D, int m) {
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(D + 1, D + 1);
  for (int k = m; k <= D; ++k)
    for (int l = m; l <= D; ++l) Q(k, l) = falling(k, m) * falling(l, m) / (k + l - 2 * m + 1);
  return Q;
}

/// A (2m x 2m): derivatives 0..m-1 at tau = 0 and tau = 1 of the monomials of degree <= 2m-1.
Eigen::MatrixXd hermite_matrix(int m) {
  const int D = 2 * m - 1;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * m, D + 1);
  for (int j = 0; j < m; ++j) {
    A(j, j) = falling(j, j);
    for (int k = j; k <= D; ++k) A(m + j, k) = falling(k, j);
  }
  return A;
}

/// H = A^-T Q A^-1: the cost of the m-th derivative in terms of the end derivatives (tau units).
Eigen::MatrixXd hermite_cost(int m) {
  const Eigen::MatrixXd Ainv = hermite_matrix(m).fullPivLu().inverse();
  return Ainv.transpose() * cost_matrix(2 * m - 1, m) * Ainv;
}

std::vector<double> check_times(const std::vector<double>& t, const std::string& what) {
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (!std::isfinite(t[k])) throw std::invalid_argument(what + ": expected finite times");
    if (k > 0 && !(t[k] > t[k - 1]))
      throw std::invalid_argument(what + ": expected strictly increasing times, got " +
                                  std::to_string(t[k - 1]) + " then " + std::to_string(t[k]) +
                                  " at index " + std::to_string(k));
  }
  return t;
}

/// Adds 2 pi multiples so that consecutive angles differ by at most pi.
std::vector<double> unwrap(const std::vector<double>& a) {
  std::vector<double> out(a);
  for (std::size_t k = 1; k < out.size(); ++k) out[k] = out[k - 1] + wrap_pi(a[k] - a[k - 1]);
  return out;
}

ReferenceSample hold(const Vec3& p, double yaw, bool has_yaw) {
  ReferenceSample r;
  for (auto& d : r.d) d.setZero();
  r.d[0] = p;
  r.yaw[0] = yaw;
  r.has_yaw = has_yaw;
  return r;
}

ReferenceSample evaluate_poly(const PiecewisePolynomial& poly, double t, bool has_yaw) {
  const auto& kn = poly.knots();
  // Right-continuous at the ends (the side the integrator restarts on).
  if (t < kn.front() || t >= kn.back()) {
    const double te = t < kn.front() ? kn.front() : kn.back();
    return hold(
        Vec3(poly.derivative(te, 0, 0), poly.derivative(te, 0, 1), poly.derivative(te, 0, 2)),
        has_yaw ? poly.derivative(te, 0, 3) : 0.0, has_yaw);
  }
  ReferenceSample r;
  for (int ch = 0; ch < 3; ++ch) {
    const auto d = poly.derivatives(t, ch);
    for (int k = 0; k < 5; ++k)
      r.d[static_cast<std::size_t>(k)][ch] = d[static_cast<std::size_t>(k)];
  }
  if (has_yaw) {
    r.yaw = poly.derivatives(t, 3);
    r.has_yaw = true;
  }
  return r;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// PiecewisePolynomial.

PiecewisePolynomial::PiecewisePolynomial(
    std::vector<double> knots, std::vector<std::array<std::vector<double>, kChannels>> coeffs)
    : knots_(std::move(knots)), coeffs_(std::move(coeffs)) {
  if (knots_.size() < 2 || coeffs_.size() + 1 != knots_.size())
    throw std::invalid_argument("PiecewisePolynomial: need M + 1 knots for M >= 1 segments");
  degree_ = static_cast<int>(coeffs_.front()[0].size()) - 1;
}

int PiecewisePolynomial::segment_of(double t, bool left) const {
  const auto it = left ? std::lower_bound(knots_.begin(), knots_.end(), t)
                       : std::upper_bound(knots_.begin(), knots_.end(), t);
  const long k = static_cast<long>(it - knots_.begin()) - 1;
  return static_cast<int>(std::clamp(k, 0L, static_cast<long>(coeffs_.size()) - 1));
}

double PiecewisePolynomial::derivative(double t, int order, int ch, bool left) const {
  t = std::clamp(t, knots_.front(), knots_.back());
  const int k = segment_of(t, left);
  const double t0 = knots_[static_cast<std::size_t>(k)];
  const double T = knots_[static_cast<std::size_t>(k) + 1] - t0;
  const double tau = (t - t0) / T;
  const auto& c = coeffs_[static_cast<std::size_t>(k)][static_cast<std::size_t>(ch)];
  const int D = static_cast<int>(c.size()) - 1;
  double v = 0.0;
  for (int j = D; j >= order; --j) v = v * tau + falling(j, order) * c[static_cast<std::size_t>(j)];
  return v / std::pow(T, order);
}

std::array<double, 5> PiecewisePolynomial::derivatives(double t, int ch) const {
  std::array<double, 5> d{};
  for (int k = 0; k < 5; ++k)
    d[static_cast<std::size_t>(k)] = k <= degree_ ? derivative(t, k, ch) : 0.0;
  return d;
}

double PiecewisePolynomial::squared_integral(int order, int ch) const {
  const Eigen::MatrixXd Q = cost_matrix(degree_, order);
  double s = 0.0;
  for (std::size_t k = 0; k < coeffs_.size(); ++k) {
    const auto& cv = coeffs_[k][static_cast<std::size_t>(ch)];
    const Eigen::Map<const Eigen::VectorXd> c(cv.data(), static_cast<Eigen::Index>(cv.size()));
    const double T = knots_[k + 1] - knots_[k];
    s += c.dot(Q * c) / std::pow(T, 2 * order - 1);
  }
  return s;
}

// ---------------------------------------------------------------------------------------------
// The Hermite-form spline solve.

std::vector<double> hermite_coefficients(const std::vector<double>& d0,
                                         const std::vector<double>& d1, double T) {
  const int m = static_cast<int>(d0.size());
  Eigen::VectorXd rhs(2 * m);
  double Tj = 1.0;
  for (int j = 0; j < m; ++j) {
    rhs[j] = d0[static_cast<std::size_t>(j)] * Tj;
    rhs[m + j] = d1[static_cast<std::size_t>(j)] * Tj;
    Tj *= T;
  }
  // The first m coefficients follow from tau = 0 alone; the rest from an m x m solve.
  const Eigen::MatrixXd A = hermite_matrix(m);
  Eigen::VectorXd c(2 * m);
  for (int j = 0; j < m; ++j) c[j] = rhs[j] / falling(j, j);
  const Eigen::MatrixXd A1 = A.block(m, m, m, m);
  const Eigen::VectorXd r1 = rhs.tail(m) - A.block(m, 0, m, m) * c.head(m);
  c.tail(m) = A1.fullPivLu().solve(r1);
  return std::vector<double>(c.data(), c.data() + c.size());
}

std::vector<std::vector<double>> solve_hermite_spline(const std::vector<double>& knots, int m,
                                                      const HermiteKnotData& data) {
  const int N = static_cast<int>(knots.size());
  if (N < 2) throw std::invalid_argument("spline: at least two knots");
  const bool has_data = !data.data_weight.empty();
  if (has_data && !(data.lambda > 0.0))
    throw std::invalid_argument("spline: a data term needs lambda > 0");
  // Local time scales h_k (mean of the adjacent segment lengths).
  std::vector<double> h(static_cast<std::size_t>(N));
  for (int k = 0; k < N; ++k) {
    const double left =
        k > 0 ? knots[static_cast<std::size_t>(k)] - knots[static_cast<std::size_t>(k) - 1] : 0.0;
    const double right =
        k + 1 < N ? knots[static_cast<std::size_t>(k) + 1] - knots[static_cast<std::size_t>(k)]
                  : 0.0;
    h[static_cast<std::size_t>(k)] = k == 0 ? right : (k == N - 1 ? left : 0.5 * (left + right));
  }
  const int n = N * m;
  auto idx = [m](int k, int j) { return k * m + j; };
  // Which unknowns are fixed, at what (scaled) value.
  std::vector<int> free_index(static_cast<std::size_t>(n), -1);
  Eigen::VectorXd y = Eigen::VectorXd::Zero(n);
  int nfree = 0;
  for (int k = 0; k < N; ++k)
    for (int j = 0; j < m; ++j) {
      std::optional<double> f;
      if (static_cast<std::size_t>(k) < data.fixed.size() &&
          static_cast<std::size_t>(j) < data.fixed[static_cast<std::size_t>(k)].size())
        f = data.fixed[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)];
      if (f)
        y[idx(k, j)] = *f * std::pow(h[static_cast<std::size_t>(k)], j);
      else
        free_index[static_cast<std::size_t>(idx(k, j))] = nfree++;
    }
  // Assemble G (cost y^T G y) and b (linear part) over the free unknowns.
  const Eigen::MatrixXd H = hermite_cost(m);
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::VectorXd b = Eigen::VectorXd::Zero(nfree);
  auto add = [&](int gi, int gj, double v) {
    const int fi = free_index[static_cast<std::size_t>(gi)];
    const int fj = free_index[static_cast<std::size_t>(gj)];
    if (fi >= 0 && fj >= 0)
      trip.emplace_back(fi, fj, v);
    else if (fi >= 0)
      b[fi] -= v * y[gj];
  };
  for (int k = 0; k + 1 < N; ++k) {
    const double T = knots[static_cast<std::size_t>(k) + 1] - knots[static_cast<std::size_t>(k)];
    Eigen::VectorXd s(2 * m);
    for (int j = 0; j < m; ++j) {
      s[j] = std::pow(T / h[static_cast<std::size_t>(k)], j);
      s[m + j] = std::pow(T / h[static_cast<std::size_t>(k) + 1], j);
    }
    const Eigen::MatrixXd W = std::pow(T, 1 - 2 * m) * (s.asDiagonal() * H * s.asDiagonal());
    int g[16];
    for (int j = 0; j < m; ++j) g[j] = idx(k, j), g[m + j] = idx(k + 1, j);
    for (int a = 0; a < 2 * m; ++a)
      for (int c = 0; c < 2 * m; ++c) add(g[a], g[c], W(a, c));
  }
  if (has_data) {
    for (int k = 0; k < N; ++k) {
      const double w = data.data_weight[static_cast<std::size_t>(k)] / data.lambda;
      const int fi = free_index[static_cast<std::size_t>(idx(k, 0))];
      if (fi < 0) continue;
      trip.emplace_back(fi, fi, w);
      b[fi] += w * data.data_value[static_cast<std::size_t>(k)];
    }
  }
  if (nfree > 0) {
    Eigen::SparseMatrix<double> G(nfree, nfree);
    G.setFromTriplets(trip.begin(), trip.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(G);
    if (ldlt.info() != Eigen::Success)
      throw std::invalid_argument("spline: the knot system is singular");
    const Eigen::VectorXd yf = ldlt.solve(b);
    for (int i = 0; i < n; ++i)
      if (free_index[static_cast<std::size_t>(i)] >= 0)
        y[i] = yf[free_index[static_cast<std::size_t>(i)]];
  }
  std::vector<std::vector<double>> d(static_cast<std::size_t>(N),
                                     std::vector<double>(static_cast<std::size_t>(m)));
  for (int k = 0; k < N; ++k)
    for (int j = 0; j < m; ++j)
      d[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)] =
          y[idx(k, j)] / std::pow(h[static_cast<std::size_t>(k)], j);
  return d;
}

namespace {

/// Coefficients of every segment from knot derivatives per channel: kd[ch][k][j].
PiecewisePolynomial build(const std::vector<double>& knots,
                          const std::array<std::vector<std::vector<double>>, 4>& kd, int m) {
  std::vector<std::array<std::vector<double>, PiecewisePolynomial::kChannels>> coeffs(knots.size() -
                                                                                      1);
  for (std::size_t k = 0; k + 1 < knots.size(); ++k)
    for (std::size_t ch = 0; ch < 4; ++ch) {
      if (kd[ch].empty()) {
        coeffs[k][ch] = std::vector<double>(static_cast<std::size_t>(2 * m), 0.0);
        continue;
      }
      coeffs[k][ch] = hermite_coefficients(kd[ch][k], kd[ch][k + 1], knots[k + 1] - knots[k]);
    }
  return PiecewisePolynomial(knots, std::move(coeffs));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// MinSnap.

std::vector<double> min_snap_times(const MinSnapParams& p) {
  const std::size_t M1 = p.waypoints.size();
  if (M1 < 2)
    throw std::invalid_argument("waypoints: expected at least 2 waypoints, got " +
                                std::to_string(M1));
  for (std::size_t k = 0; k < M1; ++k)
    if (!p.waypoints[k].allFinite())
      throw std::invalid_argument("waypoints[" + std::to_string(k) + "]: expected finite values");
  if (!p.times.empty()) {
    if (p.times.size() != M1)
      throw std::invalid_argument("times: expected one time per waypoint (" + std::to_string(M1) +
                                  "), got " + std::to_string(p.times.size()));
    return check_times(p.times, "times");
  }
  if (!(p.speed > 0.0) || !std::isfinite(p.speed))
    throw std::invalid_argument("speed: expected a positive speed [m/s]");
  std::vector<double> t{0.0};
  for (std::size_t k = 1; k < M1; ++k) {
    const double d = (p.waypoints[k] - p.waypoints[k - 1]).norm();
    if (!(d > 0.0))
      throw std::invalid_argument("waypoints[" + std::to_string(k) +
                                  "]: equal to the previous waypoint; the time allocation by "
                                  "speed needs distinct waypoints (or give times)");
    t.push_back(t.back() + d / p.speed);
  }
  return t;
}

MinSnap::MinSnap(const MinSnapParams& p) {
  const std::vector<double> t = min_snap_times(p);
  const std::size_t M1 = t.size();
  has_yaw_ = !p.yaw.empty();
  if (has_yaw_ && p.yaw.size() != M1)
    throw std::invalid_argument("yaw: expected one yaw per waypoint (" + std::to_string(M1) +
                                "), got " + std::to_string(p.yaw.size()));
  for (double y : p.yaw)
    if (!std::isfinite(y)) throw std::invalid_argument("yaw: expected finite angles [rad]");
  std::array<std::vector<std::vector<double>>, 4> kd;
  for (int ch = 0; ch < 4; ++ch) {
    if (ch == 3 && !has_yaw_) continue;
    HermiteKnotData data;
    data.fixed.assign(M1, std::vector<std::optional<double>>(4));
    for (std::size_t k = 0; k < M1; ++k) data.fixed[k][0] = ch < 3 ? p.waypoints[k][ch] : p.yaw[k];
    for (int j = 1; j < 4; ++j) {  // at rest at both ends
      data.fixed.front()[static_cast<std::size_t>(j)] = 0.0;
      data.fixed.back()[static_cast<std::size_t>(j)] = 0.0;
    }
    kd[static_cast<std::size_t>(ch)] = solve_hermite_spline(t, 4, data);
  }
  poly_ = build(t, kd, 4);
}

ReferenceSample MinSnap::evaluate(double t) const { return evaluate_poly(poly_, t, has_yaw_); }

std::vector<double> MinSnap::breakpoints() const {
  return {poly_.knots().front(), poly_.knots().back()};
}

// ---------------------------------------------------------------------------------------------
// SampledReference.

SampledReference::SampledReference(const SampledPath& path, double cutoff) {
  const std::size_t N = path.t.size();
  if (N < 2) throw std::invalid_argument("reference: expected at least 2 samples");
  if (path.p.size() != N) throw std::invalid_argument("reference: one position per sample");
  check_times(path.t, "reference");
  has_yaw_ = !path.yaw.empty();
  if (has_yaw_ && path.yaw.size() != N)
    throw std::invalid_argument("reference: one yaw per sample");
  if (!(cutoff >= 0.0) || !std::isfinite(cutoff))
    throw std::invalid_argument("cutoff: expected a frequency >= 0 [Hz]");
  const bool given = path.has_derivatives();
  if (given)
    for (const auto& d : path.derivatives)
      if (d.size() != N)
        throw std::invalid_argument("reference: derivative columns need one row per sample");
  // Trapezoid weights of the samples (the data term approximates int (p - y)^2 dt).
  std::vector<double> w(N);
  for (std::size_t k = 0; k < N; ++k)
    w[k] = 0.5 * ((k + 1 < N ? path.t[k + 1] : path.t[k]) - (k > 0 ? path.t[k - 1] : path.t[k]));
  const double lambda = cutoff > 0.0 ? std::pow(2.0 * M_PI * cutoff, -6.0) : 0.0;
  auto smooth = [&](const std::vector<double>& y) {
    HermiteKnotData data;
    if (lambda > 0.0) {
      data.data_weight = w;
      data.data_value = y;
      data.lambda = lambda;
    } else {
      data.fixed.assign(N, std::vector<std::optional<double>>(3));
      for (std::size_t k = 0; k < N; ++k) data.fixed[k][0] = y[k];
    }
    return solve_hermite_spline(path.t, 3, data);
  };
  std::array<std::vector<std::vector<double>>, 4> kd;
  const std::vector<double> yaw = has_yaw_ ? unwrap(path.yaw) : std::vector<double>{};
  if (!given) {
    for (int ch = 0; ch < 3; ++ch) {
      std::vector<double> y(N);
      for (std::size_t k = 0; k < N; ++k) y[k] = path.p[k][ch];
      kd[static_cast<std::size_t>(ch)] = smooth(y);
    }
    if (has_yaw_) kd[3] = smooth(yaw);
    poly_ = build(path.t, kd, 3);
    return;
  }
  // Given derivatives: degree-9 Hermite through (p, p', p'', p''', p''''); yaw by the quintic.
  std::vector<std::array<std::vector<double>, PiecewisePolynomial::kChannels>> coeffs(N - 1);
  std::vector<std::vector<double>> ykd;
  if (has_yaw_) ykd = smooth(yaw);
  for (std::size_t k = 0; k + 1 < N; ++k) {
    const double T = path.t[k + 1] - path.t[k];
    for (std::size_t ch = 0; ch < 3; ++ch) {
      std::vector<double> d0{path.p[k][static_cast<Eigen::Index>(ch)]},
          d1{path.p[k + 1][static_cast<Eigen::Index>(ch)]};
      for (const auto& col : path.derivatives) {
        d0.push_back(col[k][static_cast<Eigen::Index>(ch)]);
        d1.push_back(col[k + 1][static_cast<Eigen::Index>(ch)]);
      }
      coeffs[k][ch] = hermite_coefficients(d0, d1, T);
    }
    if (has_yaw_) {
      // The quintic's coefficients padded to degree 9.
      std::vector<double> c = hermite_coefficients(ykd[k], ykd[k + 1], T);
      c.resize(10, 0.0);
      coeffs[k][3] = c;
    } else {
      coeffs[k][3] = std::vector<double>(10, 0.0);
    }
  }
  poly_ = PiecewisePolynomial(path.t, std::move(coeffs));
}

ReferenceSample SampledReference::evaluate(double t) const {
  return evaluate_poly(poly_, t, has_yaw_);
}

std::vector<double> SampledReference::breakpoints() const {
  return {poly_.knots().front(), poly_.knots().back()};
}

// ---------------------------------------------------------------------------------------------
// Lissajous, Step.

ReferenceSample Lissajous::evaluate(double t) const {
  ReferenceSample r;
  for (int i = 0; i < 3; ++i) {
    const double w = 2.0 * M_PI * p_.frequency[i];
    double wk = 1.0;
    for (int k = 0; k < 5; ++k) {
      // d^k/dt^k sin(w t + phi) = w^k sin(w t + phi + k pi/2).
      r.d[static_cast<std::size_t>(k)][i] =
          p_.amplitude[i] * wk * std::sin(w * t + p_.phase[i] + k * M_PI / 2.0);
      wk *= w;
    }
  }
  r.d[0] += p_.center;
  return r;
}

ReferenceSample Step::evaluate(double t) const {
  const bool after = t >= p_.time;
  const bool has_yaw = p_.yaw_from.has_value() && p_.yaw_to.has_value();
  return hold(after ? p_.to : p_.from, has_yaw ? (after ? *p_.yaw_to : *p_.yaw_from) : 0.0,
              has_yaw);
}

std::unique_ptr<Trajectory> make_trajectory_for(const MinSnapParams& p) {
  return std::make_unique<MinSnap>(p);
}
std::unique_ptr<Trajectory> make_trajectory_for(const CsvReferenceParams& p) {
  return std::make_unique<SampledReference>(p.path_data, p.cutoff);
}
std::unique_ptr<Trajectory> make_trajectory_for(const LissajousParams& p) {
  return std::make_unique<Lissajous>(p);
}
std::unique_ptr<Trajectory> make_trajectory_for(const StepParams& p) {
  return std::make_unique<Step>(p);
}

void check(const StepParams& p, const TrajectoryParams&) {
  if (p.yaw_from.has_value() != p.yaw_to.has_value())
    throw ParamError(p.yaw_from ? "yaw_from" : "yaw_to",
                     "expected both trajectory.yaw_from and trajectory.yaw_to, or neither");
}
void check(const CsvReferenceParams& p, const TrajectoryParams&) {
  if (p.path.empty())
    throw ParamError("path", "expected a CSV file name (t,x,y,z[,yaw]...) for trajectory.type csv");
}

}  // namespace dobibs
