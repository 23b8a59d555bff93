// Classical fixed-step Runge-Kutta 4 behind the Integrator interface (`integrator.method: rk4`,
// explicit and never the default; docs/integrator-study.md).
//
// Steps: each stop interval [t, t_stop] (from one reinit to the next stop) is covered by
// m = ceil((t_stop - t) / max_step) equal steps, or by one step when max_step is 0. There is no
// error control: rtol and atol are unused, and the step is only checked against RK4's
// stability limit, at load time (io/scenario_io.cpp: h <= 2.785 / |lambda|).
//
// Per step h from (t_n, y_n), Butcher tableau c = (0, 1/2, 1/2, 1), b = (1/6, 1/3, 1/3, 1/6):
//   k1 = f(t_n, y_n),             k2 = f(t_n + h/2, y_n + h/2 k1),
//   k3 = f(t_n + h/2, y_n + h/2 k2), k4 = f(t_n + h, y_n + h k3),
//   y_{n+1} = y_n + h (k1 + 2 k2 + 2 k3 + k4) / 6.
// Dense output (output samples between stops, root location) is RK4's continuous extension of
// order 3 (local error O(h^4)), with theta = (t - t_n) / h in [0, 1]:
//   y(t_n + theta h) = y_n + h (b1 k1 + b2 (k2 + k3) + b4 k4),
//   b1 = theta - 3 theta^2 / 2 + 2 theta^3 / 3, b2 = theta^2 - 2 theta^3 / 3,
//   b4 = -theta^2 / 2 + 2 theta^3 / 3,
// which is y_{n+1} at theta = 1 and meets the order conditions sum b_i = theta,
// sum b_i c_i = theta^2 / 2, sum b_i c_i^2 = theta^3 / 3, sum b_i a_ij c_j = theta^3 / 6.
// Roots: a sign change of a root function over a step is bisected on the dense output to
// 1e-14 (|t| + h), as SUNDIALS locates roots on its interpolants.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "solvers.hpp"

namespace dobibs {

namespace {

class Rk4Solver final : public Integrator {
 public:
  explicit Rk4Solver(const IntegratorSetup& s)
      : n_(static_cast<std::size_t>(s.n)),
        f_(s.f),
        g_(s.g),
        user_(s.user),
        max_step_(s.params.max_step),
        max_steps_(s.params.max_steps),
        out_(n_),
        yn_(n_),
        y0_(n_),
        tmp_(n_),
        k_{std::vector<double>(n_), std::vector<double>(n_), std::vector<double>(n_),
           std::vector<double>(n_)},
        g0_(static_cast<std::size_t>(s.nroots)),
        g1_(static_cast<std::size_t>(s.nroots)) {
    y_ = out_;
    roots_.assign(s.nroots, 0);
  }

  void reinit(double t, std::span<const double> y) override {
    std::copy(y.begin(), y.end(), yn_.begin());
    std::copy(y.begin(), y.end(), out_.begin());
    tn_ = t_ = t;
    stepped_ = false;
    segment_open_ = false;
    ++stats_.restarts;
    if (!g0_.empty()) g_(tn_, yn_.data(), g0_.data(), user_);
  }

  Outcome advance(double tout, double tstop) override {
    const double eps = 1e-12 * (std::abs(tstop) + 1.0);
    if (!segment_open_ || tstop != seg_stop_) open_segment(tstop);
    long steps = 0;
    for (;;) {
      // tout within the last step (or at its end): dense output, no further step.
      if (tout <= tn_ + eps) {
        if (!stepped_ || std::abs(tout - tn_) <= eps) {
          std::copy(yn_.begin(), yn_.end(), out_.begin());
          t_ = tn_;
        } else {
          dense(tout, out_.data());
          t_ = tout;
        }
        return seg_k_ == seg_m_ && std::abs(t_ - tstop) <= eps ? Outcome::kReachedStop
                                                               : Outcome::kReachedTout;
      }
      if (seg_k_ == seg_m_) {  // at tstop, and tout beyond it: stop there
        std::copy(yn_.begin(), yn_.end(), out_.begin());
        t_ = tn_;
        return Outcome::kReachedStop;
      }
      if (++steps > max_steps_) return fail(-1, "more than integrator.max_steps steps");
      const double t1 = seg_k_ + 1 == seg_m_ ? seg_stop_ : seg_t0_ + (seg_k_ + 1) * seg_h_;
      if (const int rc = step(t1 - tn_); rc != 0)
        return fail(rc, "right-hand side failed (" + std::to_string(rc) + ")");
      ++seg_k_;
      if (!g1_.empty()) {
        g_(tn_, yn_.data(), g1_.data(), user_);
        if (locate_root()) return Outcome::kRoot;
        g0_.swap(g1_);
      }
    }
  }

  SolverStats stats() const override { return stats_; }

 private:
  void open_segment(double tstop) {
    const double span = tstop - tn_;
    seg_m_ = 1;
    if (max_step_ > 0.0 && span > max_step_)
      seg_m_ = static_cast<long>(std::ceil(span / max_step_ - 1e-9));
    seg_t0_ = tn_;
    seg_stop_ = tstop;
    seg_h_ = span / static_cast<double>(seg_m_);
    seg_k_ = 0;
    segment_open_ = true;
  }

  // One RK4 step of length h from (tn_, yn_); keeps (y0_, t0_, h_, k_) for the dense output.
  int step(double h) {
    const std::size_t n = n_;
    auto& [k1, k2, k3, k4] = k_;
    std::copy(yn_.begin(), yn_.end(), y0_.begin());
    t0_ = tn_;
    h_ = h;
    int rc = f_(t0_, y0_.data(), k1.data(), user_);
    if (rc == 0) {
      for (std::size_t i = 0; i < n; ++i) tmp_[i] = y0_[i] + 0.5 * h * k1[i];
      rc = f_(t0_ + 0.5 * h, tmp_.data(), k2.data(), user_);
    }
    if (rc == 0) {
      for (std::size_t i = 0; i < n; ++i) tmp_[i] = y0_[i] + 0.5 * h * k2[i];
      rc = f_(t0_ + 0.5 * h, tmp_.data(), k3.data(), user_);
    }
    if (rc == 0) {
      for (std::size_t i = 0; i < n; ++i) tmp_[i] = y0_[i] + h * k3[i];
      rc = f_(t0_ + h, tmp_.data(), k4.data(), user_);
    }
    stats_.rhs_evals += 4;
    if (rc != 0) return rc;
    for (std::size_t i = 0; i < n; ++i)
      yn_[i] = y0_[i] + h * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0;
    tn_ = t0_ + h;
    stepped_ = true;
    ++stats_.steps;
    return 0;
  }

  // The continuous extension on the last step at t in [t0_, t0_ + h_].
  void dense(double t, double* y) const {
    const double th = (t - t0_) / h_, th2 = th * th, th3 = th2 * th;
    const double b1 = th - 1.5 * th2 + 2.0 * th3 / 3.0;
    const double b2 = th2 - 2.0 * th3 / 3.0;
    const double b4 = -0.5 * th2 + 2.0 * th3 / 3.0;
    const auto& [k1, k2, k3, k4] = k_;
    for (std::size_t i = 0; i < n_; ++i)
      y[i] = y0_[i] + h_ * (b1 * k1[i] + b2 * (k2[i] + k3[i]) + b4 * k4[i]);
  }

  static bool crossed(double a, double b) { return (a < 0.0 && b >= 0.0) || (a > 0.0 && b <= 0.0); }

  // A root function changed sign over the last step [t0_, tn_]: bisect the earliest crossing
  // on the dense output; leaves t_, state() and roots() at the root.
  bool locate_root() {
    bool any = false;
    for (std::size_t i = 0; i < g0_.size(); ++i) any = any || crossed(g0_[i], g1_[i]);
    if (!any) return false;
    double lo = t0_, hi = tn_;
    std::vector<double> glo = g0_, gmid(g0_.size()), ghi = g1_;
    const double tol = 1e-14 * (std::abs(tn_) + h_);
    while (hi - lo > tol) {
      const double mid = 0.5 * (lo + hi);
      if (mid <= lo || mid >= hi) break;
      dense(mid, tmp_.data());
      g_(mid, tmp_.data(), gmid.data(), user_);
      bool left = false;
      for (std::size_t i = 0; i < glo.size(); ++i) left = left || crossed(glo[i], gmid[i]);
      if (left) {
        hi = mid;
        ghi = gmid;
      } else {
        lo = mid;
        glo = gmid;
      }
    }
    for (std::size_t i = 0; i < glo.size(); ++i)
      roots_[i] = crossed(glo[i], ghi[i]) ? (ghi[i] > glo[i] ? 1 : -1) : 0;
    dense(hi, out_.data());
    t_ = hi;
    return true;
  }

  Outcome fail(int flag, const std::string& what) {
    failure_flag_ = flag;
    failure_message_ = "RK4: " + what + " at t = " + std::to_string(tn_);
    std::copy(yn_.begin(), yn_.end(), out_.begin());
    t_ = tn_;
    return Outcome::kFailure;
  }

  std::size_t n_;
  RhsFn f_;
  RootFn g_;
  void* user_;
  double max_step_;
  long max_steps_;
  std::vector<double> out_;  // what state() shows: y at t_ (a step end or dense output)
  std::vector<double> yn_;   // y at tn_, the end of the last step
  std::vector<double> y0_;   // y at t0_, the start of the last step
  std::vector<double> tmp_;
  std::vector<double> k_[4];     // the last step's stages
  std::vector<double> g0_, g1_;  // root functions at the start and end of the step
  double tn_ = 0.0, t0_ = 0.0, h_ = 0.0;
  bool stepped_ = false;
  // The current stop interval: seg_m_ equal steps of seg_h_ from seg_t0_ to seg_stop_.
  bool segment_open_ = false;
  double seg_t0_ = 0.0, seg_stop_ = 0.0, seg_h_ = 0.0;
  long seg_m_ = 1, seg_k_ = 0;
  SolverStats stats_;
};

}  // namespace

IntegratorPtr make_rk4_solver(const IntegratorSetup& setup) {
  return std::make_unique<Rk4Solver>(setup);
}

}  // namespace dobibs
