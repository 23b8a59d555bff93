#include "dobibs/core/turbulence.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

namespace dobibs {

namespace {

constexpr double kFoot = 0.3048;           // m
constexpr double kKnot = 1852.0 / 3600.0;  // m/s

using MatX = Eigen::MatrixXd;

/// Symmetric square root factor S with S S^T = M (M symmetric positive semi-definite), lower
/// triangular when M is positive definite (Cholesky), else from the eigen-decomposition.
MatX psd_factor(const MatX& M) {
  const MatX S = 0.5 * (M + M.transpose());
  Eigen::LLT<MatX> llt(S);
  if (llt.info() == Eigen::Success) return llt.matrixL();
  Eigen::SelfAdjointEigenSolver<MatX> es(S);
  const Eigen::VectorXd ev = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return es.eigenvectors() * ev.asDiagonal();
}

/// Solve A P + P A^T + B B^T = 0 (A Hurwitz) through its Kronecker form.
MatX continuous_lyapunov(const MatX& A, const MatX& BBt) {
  const int n = static_cast<int>(A.rows());
  // vec(P) row-major: (A P)_{ij} = sum_k A_ik P_kj, (P A^T)_{ij} = sum_k P_ik A_jk.
  MatX K = MatX::Zero(n * n, n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        K(i * n + j, k * n + j) += A(i, k);
        K(i * n + j, i * n + k) += A(j, k);
      }
  Eigen::VectorXd rhs(n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) rhs(i * n + j) = -BBt(i, j);
  const Eigen::VectorXd p = K.fullPivLu().solve(rhs);
  MatX P(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) P(i, j) = p(i * n + j);
  return 0.5 * (P + P.transpose());
}

}  // namespace

namespace {

/// Marsaglia & Tsang (2000), "The ziggurat method for generating random variables": 128 layers
/// of equal area V under f(x) = exp(-x^2/2), x_1 = R; x_0 = V / f(R) is the base layer's width.
struct Ziggurat {
  static constexpr double kR = 3.442619855899;
  static constexpr double kV = 9.91256303526217e-3;
  double x[129];
  double fx[129];
  Ziggurat() {
    x[0] = kV / std::exp(-0.5 * kR * kR);
    x[1] = kR;
    for (int i = 1; i < 127; ++i)
      x[i + 1] = std::sqrt(-2.0 * std::log(kV / x[i] + std::exp(-0.5 * x[i] * x[i])));
    x[128] = 0.0;
    for (int i = 0; i < 129; ++i) fx[i] = std::exp(-0.5 * x[i] * x[i]);
  }
};
const Ziggurat kZiggurat;

}  // namespace

double ziggurat_normal(RandomStream& rng) {
  const Ziggurat& z = kZiggurat;
  while (true) {
    const std::uint64_t b = rng.next();
    const int i = static_cast<int>(b & 127u);
    const bool negative = (b >> 7) & 1u;
    const double u = (static_cast<double>(b >> 11) + 0.5) * 0x1.0p-53;  // (0, 1)
    const double x = u * z.x[i];
    if (x < z.x[i + 1]) return negative ? -x : x;  // inside the layer's rectangle under f
    if (i == 0) {
      // Tail beyond R (Marsaglia 1964): a = -ln(u1)/R, accept when -2 ln(u2) > a^2.
      double a, c;
      do {
        a = -std::log(rng.uniform()) / Ziggurat::kR;
        c = -std::log(rng.uniform());
      } while (c + c < a * a);
      return negative ? -(Ziggurat::kR + a) : Ziggurat::kR + a;
    }
    // Wedge between f(x_i) and f(x_{i+1}).
    if (z.fx[i] + rng.uniform() * (z.fx[i + 1] - z.fx[i]) < std::exp(-0.5 * x * x))
      return negative ? -x : x;
  }
}

TurbulenceScales low_altitude_scales(double altitude_m, TurbulenceParams::Severity severity) {
  const double h = std::clamp(altitude_m / kFoot, 10.0, 1000.0);  // ft
  const double base = 0.177 + 0.000823 * h;
  double w20_kt = 15.0;
  if (severity == TurbulenceParams::Severity::kModerate) w20_kt = 30.0;
  if (severity == TurbulenceParams::Severity::kSevere) w20_kt = 45.0;
  const double sigma_w = 0.1 * w20_kt * kKnot;
  const double sigma_uv = sigma_w / std::pow(base, 0.4);
  const double L_w = h * kFoot;
  const double L_uv = h / std::pow(base, 1.2) * kFoot;
  return {Vec3(sigma_uv, sigma_uv, sigma_w), Vec3(L_uv, L_uv, L_w)};
}

TurbulenceScales resolve_scales(const TurbulenceParams& p) {
  TurbulenceScales s = low_altitude_scales(p.altitude, p.severity);
  if (p.sigma) s.sigma = *p.sigma;
  if (p.scale_length) s.length = *p.scale_length;
  return s;
}

double turbulence_airspeed(const TurbulenceParams& p, const Vec3& mean) {
  if (p.airspeed) return *p.airspeed;
  return std::max(mean.norm(), p.airspeed_floor);
}

RationalShape turbulence_shape(TurbulenceForm form, bool longitudinal) {
  if (form == TurbulenceForm::kDryden) {
    if (longitudinal) return {{1.0}, {1.0, 1.0}};     // 1 / (1 + Ts)
    return {{1.0, std::sqrt(3.0)}, {1.0, 2.0, 1.0}};  // (1 + sqrt3 Ts) / (1 + Ts)^2
  }
  if (longitudinal) return {{1.0, 0.25}, {1.0, 1.357, 0.1987}};
  return {{1.0, 2.7478, 0.3398}, {1.0, 2.9958, 1.9754, 0.1539}};
}

double turbulence_psd(TurbulenceForm form, bool longitudinal, double sigma, double L, double V,
                      double omega) {
  const double s2 = sigma * sigma, T = L / V;
  if (form == TurbulenceForm::kDryden) {
    const double x2 = (T * omega) * (T * omega);
    if (longitudinal) return s2 * 2.0 * T / M_PI / (1.0 + x2);
    return s2 * T / M_PI * (1.0 + 3.0 * x2) / ((1.0 + x2) * (1.0 + x2));
  }
  const double x2 = (1.339 * T * omega) * (1.339 * T * omega);
  if (longitudinal) return s2 * 2.0 * T / M_PI / std::pow(1.0 + x2, 5.0 / 6.0);
  return s2 * T / M_PI * (1.0 + 8.0 / 3.0 * x2) / std::pow(1.0 + x2, 11.0 / 6.0);
}

ShapingFilter::ShapingFilter(const RationalShape& shape, double T, double sigma, double step) {
  n_ = static_cast<int>(shape.den.size()) - 1;
  if (n_ < 1 || n_ > kMax || shape.num.size() > static_cast<size_t>(n_))
    throw std::invalid_argument("ShapingFilter: expected a strictly proper shape of order 1..3");
  if (!(T > 0.0) || !(step > 0.0) || !std::isfinite(T / step))
    throw std::invalid_argument("ShapingFilter: expected a positive time scale T and step");
  T_ = T;
  // Everything is computed in the normalised time tau = t / T, where the filter is G(s') with
  // the shape's own O(1) coefficients: in seconds its companion coefficients den_k T^k /
  // (den_n T^n) span T^-n .. T^-1 (1e-18 .. 1e-6 for T = 1e6 s), the Lyapunov system below
  // becomes singular to working precision and the wind NaN. The discrete recurrence is the
  // same process either way: the state in seconds is a fixed diagonal rescaling of this one,
  // and the output is scaled to variance sigma^2 in both.
  // Monic denominator in s': den(s') / d_n = s'^n + a_{n-1} s'^{n-1} + ... + a_0.
  const double lead = shape.den[static_cast<size_t>(n_)];
  MatX A = MatX::Zero(n_, n_), B = MatX::Zero(n_, 1), C = MatX::Zero(1, n_);
  for (int k = 0; k < n_; ++k) {
    a_[k] = shape.den[static_cast<size_t>(k)] / lead;
    A(n_ - 1, k) = -a_[k];
    if (k + 1 < n_) A(k, k + 1) = 1.0;
  }
  B(n_ - 1, 0) = 1.0;
  for (size_t k = 0; k < shape.num.size(); ++k) C(0, static_cast<int>(k)) = shape.num[k] / lead;
  // Stationary covariance, and the gain that makes the output variance sigma^2.
  const MatX BBt = B * B.transpose();
  const MatX P = continuous_lyapunov(A, BBt);
  const double var = (C * P * C.transpose())(0, 0);
  C *= sigma / std::sqrt(var);
  // Van Loan on the normalised step h = Delta / T:
  // exp([[-A, B B^T], [0, A^T]] h) = [[., Phi^-1 Q], [0, Phi^T]].
  const double h = step / T;
  MatX M = MatX::Zero(2 * n_, 2 * n_);
  M.topLeftCorner(n_, n_) = -A * h;
  M.topRightCorner(n_, n_) = BBt * h;
  M.bottomRightCorner(n_, n_) = A.transpose() * h;
  const MatX E = M.exp();
  const MatX Phi = E.bottomRightCorner(n_, n_).transpose();
  const MatX Q = Phi * E.topRightCorner(n_, n_);
  const MatX S = psd_factor(Q);
  for (int i = 0; i < kMax; ++i)
    for (int j = 0; j < kMax; ++j) {
      const bool in = i < n_ && j < n_;
      phi_[i][j] = in ? Phi(i, j) : 0.0;
      sq_[i][j] = 0.0;
      p_[i][j] = in ? P(i, j) : 0.0;
    }
  for (int i = 0; i < kMax; ++i) c_[i] = i < n_ ? C(0, i) : 0.0;
  // step() uses a lower-triangular factor L L^T = Q. psd_factor's may be full (when Q is only
  // semi-definite to round-off); S S^T is unchanged by S -> S U (U orthogonal), and the QR
  // factorisation S^T = U R gives L = R^T.
  Eigen::HouseholderQR<MatX> qr(S.transpose());
  const MatX R = qr.matrixQR().triangularView<Eigen::Upper>();
  for (int i = 0; i < n_; ++i)
    for (int j = 0; j < n_; ++j) sq_[i][j] = j <= i ? R(j, i) : 0.0;
}

void ShapingFilter::draw_stationary(RandomStream& rng) {
  MatX P(n_, n_);
  for (int i = 0; i < n_; ++i)
    for (int j = 0; j < n_; ++j) P(i, j) = p_[i][j];
  const MatX S = psd_factor(P);
  Eigen::VectorXd xi(n_);
  for (int i = 0; i < n_; ++i) xi(i) = rng.normal();
  const Eigen::VectorXd x = S * xi;
  for (int i = 0; i < n_; ++i) x_[i] = x(i);
}

double ShapingFilter::psd(double omega) const {
  // Companion form in tau: x_1 = n / den(s'), x_{k+1} = s'^k x_1, so H(s') = sum_k c_k s'^k /
  // den(s'), at s' = i omega T; y(t) = y'(t / T) has the one-sided PSD T Phi'(omega T).
  const std::complex<double> s(0.0, omega * T_);
  std::complex<double> num = 0.0, den = 1.0, sk = 1.0;
  den = std::pow(s, n_);
  for (int k = 0; k < n_; ++k) {
    num += c_[k] * sk;
    den += a_[k] * sk;
    sk *= s;
  }
  return T_ * std::norm(num / den) / M_PI;
}

double ShapingFilter::autocovariance(double tau) const {
  MatX A = MatX::Zero(n_, n_), P(n_, n_);
  for (int k = 0; k < n_; ++k) {
    A(n_ - 1, k) = -a_[k];
    if (k + 1 < n_) A(k, k + 1) = 1.0;
  }
  for (int i = 0; i < n_; ++i)
    for (int j = 0; j < n_; ++j) P(i, j) = p_[i][j];
  Eigen::RowVectorXd C(n_);
  for (int i = 0; i < n_; ++i) C(i) = c_[i];
  const MatX E = (A * (tau / T_)).exp();
  return (C * E * P * C.transpose())(0, 0);
}

Turbulence::Turbulence(TurbulenceForm form, const TurbulenceParams& p, const Vec3& mean,
                       double step) {
  const TurbulenceScales sc = resolve_scales(p);
  const double V = turbulence_airspeed(p, mean);
  for (int i = 0; i < 3; ++i)
    f_.emplace_back(turbulence_shape(form, i == 0), sc.length[i] / V, sc.sigma[i], step);
  Vec3 u(mean.x(), mean.y(), 0.0);
  u = u.norm() > 1e-9 ? u.normalized() : Vec3(1.0, 0.0, 0.0);
  axes_.col(0) = u;
  axes_.col(1) = kN3.cross(u);
  axes_.col(2) = kN3;
}

void Turbulence::draw_stationary(RandomStream& rng) {
  for (auto& f : f_) f.draw_stationary(rng);
}

}  // namespace dobibs
