#include "dobibs/core/allocation.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace dobibs {

// ---------------------------------------------------------------------------------------------
// Allocation.

double ControlAuthority::min_margin() const {
  return std::min(torque_max.minCoeff(), (-torque_min).minCoeff());
}

namespace {

/// The largest k in [0, 1] with base + k d within [lo, hi] per rotor, for base within them.
double largest_fitting_step(const RotorVector& base, const RotorVector& d, const RotorVector& lo,
                            const RotorVector& hi) {
  double k = 1.0;
  for (Eigen::Index i = 0; i < base.size(); ++i) {
    if (d[i] > 0.0)
      k = std::min(k, (hi[i] - base[i]) / d[i]);
    else if (d[i] < 0.0)
      k = std::min(k, (base[i] - lo[i]) / -d[i]);
  }
  return std::max(k, 0.0);
}

/// Row scales that make B's rows comparable (all in newtons): 1 for thrust, the largest moment
/// arm for roll and pitch, the largest yaw moment per newton for yaw.
Vec4 row_scales(const AllocationMatrix& B) {
  Vec4 s;
  s[0] = std::max(B.row(0).cwiseAbs().maxCoeff(), 1e-300);
  s[1] = s[2] = std::max({B.row(1).cwiseAbs().maxCoeff(), B.row(2).cwiseAbs().maxCoeff(), 1e-300});
  s[3] = std::max(B.row(3).cwiseAbs().maxCoeff(), 1e-300);
  return s;
}

std::string describe_direction(const Vec4& u) {
  static const char* const kNames[4] = {"thrust", "roll", "pitch", "yaw"};
  std::ostringstream s;
  s.precision(2);
  bool first = true;
  for (int k = 0; k < 4; ++k) {
    if (std::abs(u[k]) < 0.05) continue;
    s << (first ? (u[k] < 0 ? "-" : "") : (u[k] < 0 ? " - " : " + ")) << std::abs(u[k]) << " "
      << kNames[k];
    first = false;
  }
  return s.str();
}

}  // namespace

Allocation::Allocation(const std::vector<RotorParams>& rotors)
    : n_(static_cast<int>(rotors.size())) {
  if (n_ < 4 || n_ > kMaxRotors)
    throw VehicleError("rotors: expected 4 to " + std::to_string(kMaxRotors) + " rotors, got " +
                       std::to_string(n_));
  B_.resize(4, n_);
  lo_.resize(n_);
  hi_.resize(n_);
  for (int i = 0; i < n_; ++i) {
    const RotorParams& r = rotors[static_cast<std::size_t>(i)];
    const Vec3& p = r.position;
    const Vec3& a = r.axis;
    const double sc = r.spin * r.torque_ratio;
    // Force T a at p: moment p x a per newton; reaction -s c a. Written out so that the
    // upright quad_x gives the Mixer's entries exactly (-r_y, r_x, s c).
    B_(0, i) = -a.z();
    B_(1, i) = (p.y() * a.z() - p.z() * a.y()) + -sc * a.x();
    B_(2, i) = (p.z() * a.x() - p.x() * a.z()) + -sc * a.y();
    B_(3, i) = (p.x() * a.y() - p.y() * a.x()) + -sc * a.z();
    lo_[i] = r.min_thrust;
    hi_[i] = r.max_thrust;
  }
  if (!B_.allFinite()) throw VehicleError("rotors: non-finite position, axis or torque_ratio");

  // Rank and conditioning with the rows in comparable units.
  const Vec4 s = row_scales(B_);
  const Eigen::MatrixXd Bs = s.cwiseInverse().asDiagonal() * B_;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Bs, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::VectorXd sv = svd.singularValues();
  conditioning_ = sv.size() == 4 && sv[0] > 0.0 ? sv[3] / sv[0] : 0.0;
  if (!(conditioning_ > 1e-9)) {
    const Vec4 u = svd.matrixU().col(3);
    bool same_spin = true;
    for (const auto& r : rotors) same_spin = same_spin && r.spin == rotors.front().spin;
    std::ostringstream m;
    m << "rotors: the layout cannot produce independent collective thrust, roll, pitch and yaw "
         "torque: the allocation matrix is singular (scaled singular values "
      << sv.transpose() << "); the wrench it cannot produce is " << describe_direction(u);
    if (same_spin) m << " (every rotor spins the same way: no yaw torque without thrust)";
    throw VehicleError(m.str());
  }

  if (n_ == 4) {
    const Mat4 M = B_;
    mixer_.emplace(M);
    B_pinv_ = mixer_->inverse();
  } else {
    // B^+ = V S^-1 U^T of the unscaled B (full row rank).
    const Eigen::JacobiSVD<Eigen::MatrixXd> full(Eigen::MatrixXd(B_),
                                                 Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::MatrixXd V = full.matrixV();
    B_pinv_ = V.leftCols(4) * full.singularValues().cwiseInverse().asDiagonal() *
              full.matrixU().transpose();
  }

  // The zero-torque thrust range [T_lo, T_hi]: max / min of B(0,:) f with B(1:3,:) f = 0.
  const LpMatrix At = B_.bottomRows(3);
  const LpVector c = B_.row(0).transpose();
  const SmallLpResult up = solve_small_lp(c, At, LpRows::Zero(3), lo_, hi_);
  const SmallLpResult down = solve_small_lp(-c, At, LpRows::Zero(3), lo_, hi_);
  if (!up.feasible || !down.feasible)
    throw VehicleError(
        "rotors: no rotor thrusts within the limits give zero torque (check positions, axes "
        "and min_thrust)");
  T_lo_ = -down.objective;
  T_hi_ = up.objective;
  if (!(T_hi_ > 0.0))
    throw VehicleError("rotors: the rotors give no positive thrust along -b3 with zero torque");

  // The Mixer's thrust-priority algorithm holds when the zero-torque allocation of T is T/4
  // per rotor and every rotor has the range [0, f_max].
  if (mixer_) {
    const Vec4 col0 = mixer_->inverse().col(0);
    uniform_quad_ = (lo_.array() == 0.0).all() && (hi_.array() == hi_[0]).all() &&
                    (col0.array() - 0.25).abs().maxCoeff() <= 1e-12;
  }
}

Vec4 Allocation::wrench(const RotorVector& f) const {
  if (mixer_) return mixer_->wrench(Vec4(f));
  return B_.lazyProduct(f);
}

RotorVector Allocation::allocate(double T, const Vec3& tau) const {
  if (mixer_) return mixer_->allocate(T, tau);
  return B_pinv_.lazyProduct(Vec4(T, tau.x(), tau.y(), tau.z()));
}

RotorVector Allocation::allocate_clip(double T, const Vec3& tau) const {
  RotorVector f = allocate(T, tau);
  for (int i = 0; i < n_; ++i) f[i] = std::clamp(f[i], lo_[i], hi_[i]);
  return f;
}

RotorVector Allocation::allocate_thrust_priority(double T, const Vec3& tau) const {
  if (uniform_quad_) return mixer_->allocate_thrust_priority(T, tau, hi_[0]);
  const RotorVector exact = allocate(T, tau);
  if ((exact.array() >= lo_.array()).all() && (exact.array() <= hi_.array()).all()) return exact;
  const double Ts = std::clamp(T, T_lo_, T_hi_);

  if (mixer_) {
    // No null space: each priority step is a ratio test along the demanded increment
    // (base within the limits because Ts is in the zero-torque range).
    const Mat4& Mi = mixer_->inverse();
    const RotorVector f0 = RotorVector(Vec4(Mi.col(0) * Ts)).cwiseMax(lo_).cwiseMin(hi_);
    const RotorVector rp = Vec4(Mi.col(1) * tau.x() + Mi.col(2) * tau.y());
    const RotorVector yaw = Vec4(Mi.col(3) * tau.z());
    const double s = largest_fitting_step(f0, rp, lo_, hi_);
    RotorVector f;
    if (s >= 1.0) {
      const RotorVector f_rp = f0 + rp;
      f = f_rp + largest_fitting_step(f_rp, yaw, lo_, hi_) * yaw;
    } else {
      f = f0 + s * rp;
    }
    return f.cwiseMax(lo_).cwiseMin(hi_);
  }

  // Null space: each priority step is an LP in (f, s): maximise s with
  // B f - s d = w_base, lo <= f <= hi, 0 <= s <= 1. Rows are scaled to newtons.
  const Vec4 rs = row_scales(B_).cwiseInverse();
  LpMatrix A(4, n_ + 1);
  A.leftCols(n_) = rs.asDiagonal() * B_;
  LpVector lo(n_ + 1), hi(n_ + 1), c = LpVector::Zero(n_ + 1);
  lo.head(n_) = lo_;
  hi.head(n_) = hi_;
  lo[n_] = 0.0;
  hi[n_] = 1.0;
  c[n_] = 1.0;
  auto stage = [&](const Vec4& base, const Vec4& d, double& s_out, RotorVector& f_out) {
    A.col(n_) = -(rs.cwiseProduct(d));
    const SmallLpResult r = solve_small_lp(c, A, rs.cwiseProduct(base), lo, hi);
    if (!r.feasible) return false;
    s_out = std::clamp(r.x[n_], 0.0, 1.0);
    f_out = r.x.head(n_);
    return true;
  };
  double s = 0.0, k = 0.0;
  RotorVector f_lp;
  const Vec4 base(Ts, 0.0, 0.0, 0.0);
  if (!stage(base, Vec4(0.0, tau.x(), tau.y(), 0.0), s, f_lp)) return allocate_clip(Ts, tau);
  if (s >= 1.0 - 1e-12) s = 1.0;
  Vec4 w(Ts, s * tau.x(), s * tau.y(), 0.0);
  if (s == 1.0) {
    RotorVector f_y;
    if (stage(w, Vec4(0.0, 0.0, 0.0, tau.z()), k, f_y)) {
      if (k >= 1.0 - 1e-12) k = 1.0;
      w[3] = k * tau.z();
      f_lp = f_y;
    }
  }
  return nearest_in_limits(w, f_lp);
}

RotorVector Allocation::nearest_in_limits(const Vec4& w, const RotorVector& start) const {
  // min |f - f_p|^2 subject to B f = w, lo <= f <= hi, f_p = B^+ w: primal active set from the
  // feasible start. With g = f - f_p and B_F the columns of the free rotors F, the step on F is
  // the projection of -g_F onto the null space of B_F, p_F = -(g_F - B_F^T y) with
  // y = (B_F B_F^T)^+ B_F g_F; y is also the multiplier of B f = w, from which the held bounds'
  // multipliers g - B^T y follow.
  const RotorVector fp = B_pinv_.lazyProduct(w);
  RotorVector f = start.cwiseMax(lo_).cwiseMin(hi_);
  const double tol = 1e-12 * std::max(1.0, hi_.maxCoeff());
  int held[kMaxRotors];  // 0 free, -1 at lo, +1 at hi
  for (int i = 0; i < n_; ++i) {
    held[i] = 0;
    if (f[i] <= lo_[i] + tol) held[i] = -1;
    if (f[i] >= hi_[i] - tol) held[i] = 1;
  }
  for (int iter = 0; iter < 4 * n_ + 10; ++iter) {
    const RotorVector g = f - fp;
    AllocationMatrix BF = B_;
    for (int i = 0; i < n_; ++i)
      if (held[i] != 0) BF.col(i).setZero();  // held rotors do not move
    // G = B_F B_F^T is positive semidefinite; Eigen's pivoting LDL^T solves G y = B_F g with
    // the pseudo-inverse of its (near-)zero pivots when held rotors leave B_F rank-deficient.
    const Mat4 G = BF * BF.transpose();
    const Vec4 y = G.ldlt().solve(BF * g);
    RotorVector p = -(g - BF.transpose() * y);
    for (int i = 0; i < n_; ++i)
      if (held[i] != 0) p[i] = 0.0;
    if (p.cwiseAbs().maxCoeff() <= tol) {
      // Stationary on this face: release the held bound with the wrong-signed multiplier.
      const RotorVector mu = g - B_.transpose() * y;
      int worst = -1;
      double worst_v = tol;
      for (int i = 0; i < n_; ++i) {
        const double v = held[i] < 0 ? -mu[i] : (held[i] > 0 ? mu[i] : 0.0);  // > 0: inwards
        if (v > worst_v) worst = i, worst_v = v;
      }
      if (worst < 0) break;
      held[worst] = 0;
      continue;
    }
    double alpha = 1.0;
    int block = -1;
    for (int i = 0; i < n_; ++i) {
      if (held[i] != 0) continue;
      if (p[i] < 0.0 && (f[i] - lo_[i]) / -p[i] < alpha) alpha = (f[i] - lo_[i]) / -p[i], block = i;
      if (p[i] > 0.0 && (hi_[i] - f[i]) / p[i] < alpha) alpha = (hi_[i] - f[i]) / p[i], block = i;
    }
    f += alpha * p;
    if (block >= 0) {
      held[block] = p[block] < 0.0 ? -1 : 1;
      f[block] = p[block] < 0.0 ? lo_[block] : hi_[block];
    }
  }
  return f.cwiseMax(lo_).cwiseMin(hi_);
}

ControlAuthority Allocation::authority(double T) const {
  ControlAuthority a;
  a.thrust = T;
  LpMatrix A(4, n_ + 1);
  A.leftCols(n_) = B_;
  LpVector lo(n_ + 1), hi(n_ + 1), c = LpVector::Zero(n_ + 1);
  lo.head(n_) = lo_;
  hi.head(n_) = hi_;
  c[n_] = 1.0;
  for (int k = 0; k < 3; ++k) {
    // Bound on |tau_k|: every rotor at its largest moment.
    const double bound = B_.row(k + 1).cwiseAbs().dot(hi_) + 1.0;
    for (int sgn : {1, -1}) {
      A.col(n_).setZero();
      A(k + 1, n_) = -sgn;
      lo[n_] = 0.0;
      hi[n_] = bound;
      const SmallLpResult r = solve_small_lp(c, A, Vec4(T, 0.0, 0.0, 0.0), lo, hi);
      const double t = r.feasible ? r.x[n_] : 0.0;
      (sgn > 0 ? a.torque_max : a.torque_min)[k] = sgn * t;
    }
  }
  return a;
}

}  // namespace dobibs
