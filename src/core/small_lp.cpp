// The small bounded LP the allocation uses (allocation.hpp, solve_small_lp): maximise c^T x
// subject to A x = b, lo <= x <= hi, with at most kLpMaxRows rows and kLpMaxVars variables.
#include <algorithm>
#include <cmath>
#include <limits>

#include "dobibs/core/allocation.hpp"

namespace dobibs {

// ---------------------------------------------------------------------------------------------
// The small LP: maximise c^T x, A x = b, lo <= x <= hi.

namespace {

enum class At { kBasic, kLower, kUpper };
/// Every variable of the simplex: the problem's and one artificial per row.
using LpAll = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kLpMaxRows + kLpMaxVars, 1>;

/// Bounded-variable primal simplex on the explicit tableau Tab = B^-1 [A | I_art]. Variables
/// 0..n-1 are the problem's, n..n+m-1 the artificials. Bland's rule (smallest eligible index
/// enters; ties in the ratio test leave by smallest variable index) prevents cycling.
class BoundedSimplex {
 public:
  BoundedSimplex(const LpMatrix& A, const LpRows& b, const LpVector& lo, const LpVector& hi)
      : m_(static_cast<int>(A.rows())),
        n_(static_cast<int>(A.cols())),
        A_(A),
        b_(b),
        lo_(m_ + n_),
        hi_(m_ + n_),
        x_(m_ + n_),
        tab_(m_, m_ + n_) {
    for (int j = 0; j < m_ + n_; ++j) at_[j] = At::kLower;
    double scale = 1.0;
    for (int j = 0; j < n_; ++j) scale = std::max({scale, std::abs(lo[j]), std::abs(hi[j])});
    scale = std::max(scale, b.cwiseAbs().maxCoeff());
    feas_tol_ = 1e-10 * scale;
    lo_.head(n_) = lo;
    hi_.head(n_) = hi;
    x_.head(n_) = lo;
    // Artificial i carries the residual of row i: sign(r_i) a_i = r_i, a_i >= 0.
    const LpRows r = b - A * lo;
    tab_.setZero();
    for (int i = 0; i < m_; ++i) {
      const double sg = r[i] < 0.0 ? -1.0 : 1.0;
      tab_.row(i).head(n_) = sg * A.row(i);
      tab_(i, n_ + i) = 1.0;
      lo_[n_ + i] = 0.0;
      hi_[n_ + i] = std::numeric_limits<double>::infinity();
      x_[n_ + i] = std::abs(r[i]);
      at_[n_ + i] = At::kBasic;
      basis_[i] = n_ + i;
      sign_[i] = sg;
    }
  }

  /// Maximise cost^T x from the current basic feasible solution. False when the iteration cap
  /// is hit (never observed; the cap guards against a numerical loop).
  bool optimise(const LpAll& cost) {
    const int total = m_ + n_;
    const int cap = 50 * (total + 1);
    for (; iterations_ < cap; ++iterations_) {
      // Reduced costs d_j = cost_j - cost_B^T Tab(:, j).
      LpRows cb(m_);
      for (int i = 0; i < m_; ++i) cb[i] = cost[basis_[i]];
      int enter = -1;
      double dir = 0.0;
      for (int j = 0; j < total; ++j) {
        const At s = at_[j];
        if (s == At::kBasic || hi_[j] - lo_[j] <= 0.0) continue;  // basic or fixed
        const double d = cost[j] - cb.dot(tab_.col(j));
        if (s == At::kLower && d > kCostTol) {
          enter = j, dir = 1.0;
          break;
        }
        if (s == At::kUpper && d < -kCostTol) {
          enter = j, dir = -1.0;
          break;
        }
      }
      if (enter < 0) return true;
      // Ratio test: x_enter moves by dir t, x_B by -dir t Tab(:, enter).
      double t = hi_[enter] - lo_[enter];  // bound flip
      int leave = -1;
      bool leave_to_upper = false;
      for (int i = 0; i < m_; ++i) {
        const double alpha = dir * tab_(i, enter);
        const int bi = basis_[i];
        double ratio;
        bool upper;
        if (alpha > kPivotTol) {
          ratio = (x_[bi] - lo_[bi]) / alpha;
          upper = false;
        } else if (alpha < -kPivotTol && std::isfinite(hi_[bi])) {
          ratio = (hi_[bi] - x_[bi]) / -alpha;
          upper = true;
        } else {
          continue;
        }
        ratio = std::max(ratio, 0.0);
        if (ratio < t || (ratio == t && leave >= 0 && bi < basis_[leave])) {
          t = ratio, leave = i, leave_to_upper = upper;
        }
      }
      if (!std::isfinite(t)) return false;  // unbounded: not for bounded problems
      x_[enter] += dir * t;
      for (int i = 0; i < m_; ++i) x_[basis_[i]] -= dir * t * tab_(i, enter);
      if (leave < 0) {
        at_[enter] = dir > 0.0 ? At::kUpper : At::kLower;
        x_[enter] = dir > 0.0 ? hi_[enter] : lo_[enter];
        continue;
      }
      const int out = basis_[leave];
      at_[out] = leave_to_upper ? At::kUpper : At::kLower;
      x_[out] = leave_to_upper ? hi_[out] : lo_[out];
      pivot(leave, enter);
    }
    return false;
  }

  /// Gauss-Jordan pivot: `enter` becomes basic in row r.
  void pivot(int r, int enter) {
    tab_.row(r) /= tab_(r, enter);
    for (int i = 0; i < m_; ++i)
      if (i != r && tab_(i, enter) != 0.0) tab_.row(i) -= tab_(i, enter) * tab_.row(r);
    basis_[r] = enter;
    at_[enter] = At::kBasic;
  }

  /// After phase 1: whether the artificials are ~0; drives them out of the basis and fixes
  /// them at 0.
  bool end_phase_one() {
    double art = 0.0;
    for (int i = 0; i < m_; ++i) art += x_[n_ + i];
    if (art > feas_tol_ * m_) return false;
    for (int i = 0; i < m_; ++i) {
      const int bi = basis_[i];
      if (bi < n_) continue;
      int best = -1;
      for (int j = 0; j < n_; ++j)
        if (at_[j] != At::kBasic && std::abs(tab_(i, j)) > 1e-9 &&
            (best < 0 || std::abs(tab_(i, j)) > std::abs(tab_(i, best))))
          best = j;
      if (best >= 0) {
        // Degenerate pivot: x_best keeps its bound value; the artificial leaves at ~0.
        at_[bi] = At::kLower;
        x_[bi] = 0.0;
        pivot(i, best);
      }
    }
    for (int i = 0; i < m_; ++i) {
      hi_[n_ + i] = 0.0;
      if (at_[n_ + i] != At::kBasic) x_[n_ + i] = 0.0;
    }
    return true;
  }

  /// Recompute the basic values from the nonbasic ones (removes the drift of the updates).
  void polish() {
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kLpMaxRows, kLpMaxRows> Bm(m_, m_);
    LpRows rhs = b_;
    for (int i = 0; i < m_; ++i) {
      const int bi = basis_[i];
      Bm.col(i) = column(bi);
    }
    for (int j = 0; j < m_ + n_; ++j)
      if (at_[j] != At::kBasic) rhs -= column(j) * x_[j];
    const Eigen::FullPivLU<decltype(Bm)> lu(Bm);
    if (!lu.isInvertible()) return;
    const LpRows xb = lu.solve(rhs);
    for (int i = 0; i < m_; ++i) {
      const int bi = basis_[i];
      x_[bi] = std::clamp(xb[i], lo_[bi], hi_[bi]);
    }
  }

  LpVector solution() const { return x_.head(n_); }
  int iterations() const { return iterations_; }
  int size() const { return m_ + n_; }
  int problem_size() const { return n_; }

 private:
  LpRows column(int j) const {
    if (j < n_) return A_.col(j);
    LpRows e = LpRows::Zero(m_);
    e[j - n_] = sign_[j - n_];
    return e;
  }

  static constexpr double kCostTol = 1e-12, kPivotTol = 1e-11;
  int m_, n_;
  LpMatrix A_;
  LpRows b_;
  LpAll lo_, hi_, x_;
  At at_[kLpMaxRows + kLpMaxVars];
  int basis_[kLpMaxRows];
  double sign_[kLpMaxRows];
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kLpMaxRows, kLpMaxRows + kLpMaxVars>
      tab_;
  double feas_tol_ = 1e-10;
  int iterations_ = 0;
};

}  // namespace

SmallLpResult solve_small_lp(const LpVector& c, const LpMatrix& A, const LpRows& b,
                             const LpVector& lo, const LpVector& hi) {
  SmallLpResult res;
  const int m = static_cast<int>(A.rows()), n = static_cast<int>(A.cols());
  if (c.size() != n || b.size() != m || lo.size() != n || hi.size() != n)
    throw std::invalid_argument("solve_small_lp: inconsistent sizes");
  for (int j = 0; j < n; ++j)
    if (!(lo[j] <= hi[j]) || !std::isfinite(lo[j]) || !std::isfinite(hi[j]))
      throw std::invalid_argument("solve_small_lp: bounds must be finite with lo <= hi");
  BoundedSimplex lp(A, b, lo, hi);
  LpAll phase1 = LpAll::Zero(m + n);
  phase1.tail(m).setConstant(-1.0);
  if (!lp.optimise(phase1) || !lp.end_phase_one()) {
    res.iterations = lp.iterations();
    return res;
  }
  LpAll cost = LpAll::Zero(m + n);
  cost.head(n) = c;
  if (!lp.optimise(cost)) {
    res.iterations = lp.iterations();
    return res;
  }
  lp.polish();
  res.feasible = true;
  res.x = lp.solution();
  res.objective = c.dot(res.x);
  res.iterations = lp.iterations();
  return res;
}

}  // namespace dobibs
