// References: minimum snap through waypoints, a sampled path (smoothing spline, interpolating
// spline, given derivatives), Lissajous, step. Derivatives against central finite differences
// with the truncation bound of the step, continuity at the joints (to the 6th derivative for
// minimum snap: continuity beyond the 3rd is not imposed, it is the optimality condition), the
// classic single-segment solution, the smoothing spline's frequency response, and the export
// that tests/cli/min_snap_qp.py checks against an independent KKT solve.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>

#include "dobibs/core/references.hpp"

using namespace dobibs;

namespace {

/// Central differences of derivative k-1 against derivative k, k = 1..4, at the times given.
/// Truncation error h^2/6 |p^(k+2)| (bounded by `next(t, k+2)`, the channel's max over
/// [t - h, t + h]), round-off 2 eps |p^(k-1)| / h; a factor 2 of slack on the sum.
template <class Next>
void check_fd(const Trajectory& traj, const std::vector<double>& times, Next next,
              bool yaw = false) {
  const double h = 1e-4, eps = 2.2e-16;
  for (double t : times) {
    const auto rp = traj.evaluate(t + h), rm = traj.evaluate(t - h), r = traj.evaluate(t);
    for (int k = 1; k <= 4; ++k) {
      for (int ch = 0; ch < (yaw ? 4 : 3); ++ch) {
        const auto val = [&](const ReferenceSample& s, int order) {
          return ch < 3 ? s.d[static_cast<size_t>(order)][ch] : s.yaw[static_cast<size_t>(order)];
        };
        const double fd = (val(rp, k - 1) - val(rm, k - 1)) / (2.0 * h);
        const double tol = 2.0 * (h * h / 6.0 * next(t, k + 2, ch) +
                                  2.0 * eps * (std::abs(val(r, k - 1)) + 1.0) / h);
        EXPECT_NEAR(fd, val(r, k), tol) << "derivative " << k << " channel " << ch << " t " << t;
      }
    }
  }
}

/// max |p^(order)| of a piecewise polynomial's channel near t (endpoints and midpoint of
/// [t - h, t + h] on each side, doubled: these polynomials vary little over 2e-4 s).
auto poly_bound(const PiecewisePolynomial& p) {
  return [&p](double t, int order, int ch) {
    if (order > p.degree()) return 0.0;
    double m = 0.0;
    for (double s : {-1e-4, 0.0, 1e-4})
      for (bool left : {false, true})
        m = std::max(m, std::abs(p.derivative(t + s, order, ch, left)));
    return 2.0 * m + 1e-9;
  };
}

std::vector<double> grid(double a, double b, int n) {
  std::vector<double> t;
  for (int i = 0; i < n; ++i) t.push_back(a + (b - a) * (i + 0.5) / n);
  return t;
}

MinSnapParams square_with_yaw() {
  MinSnapParams p;
  p.waypoints = {{0, 0, -1}, {1, 0, -1.2}, {1, 1, -1.5}, {0, 1, -1.2}, {0, 0, -1}};
  p.times = {0.0, 1.5, 3.5, 4.5, 7.0};
  p.yaw = {0.0, 0.5, 1.5, 2.5, 3.0};
  return p;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Minimum snap.

TEST(MinSnap, SingleSegmentIsTheClassicRestToRestPolynomial) {
  // From rest at 0 to rest at 1 over T: p = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7 (the
  // unique degree-7 polynomial with p, p', p'', p''' given at both ends). 1e-12.
  MinSnapParams p;
  p.waypoints = {{0, 0, 0}, {1, 2, -3}};
  p.times = {0.0, 2.0};
  const MinSnap ms(p);
  const auto& c = ms.polynomial().coefficients(0)[0];
  const double expected[8] = {0, 0, 0, 0, 35, -84, 70, -20};
  for (int j = 0; j < 8; ++j) EXPECT_NEAR(c[static_cast<size_t>(j)], expected[j], 1e-12) << j;
  const auto& cy = ms.polynomial().coefficients(0)[1];
  for (int j = 0; j < 8; ++j) EXPECT_NEAR(cy[static_cast<size_t>(j)], 2 * expected[j], 1e-12);
}

TEST(MinSnap, PassesTheWaypointsAtTheirTimesAndRestsAtTheEnds) {
  const MinSnapParams p = square_with_yaw();
  const MinSnap ms(p);
  for (size_t k = 0; k < p.times.size(); ++k) {
    const auto r = ms.evaluate(p.times[k] + (k + 1 == p.times.size() ? -1e-13 : 0.0));
    EXPECT_LT((r.d[0] - p.waypoints[k]).norm(), 1e-11) << k;
    EXPECT_NEAR(r.yaw[0], p.yaw[k], 1e-11) << k;
    ASSERT_TRUE(r.has_yaw);
  }
  for (double t : {0.0, 7.0 - 1e-12}) {
    const auto r = ms.evaluate(t);
    for (int j = 1; j <= 3; ++j) {
      EXPECT_LT(r.d[static_cast<size_t>(j)].norm(), 1e-9) << "t " << t << " derivative " << j;
      EXPECT_NEAR(r.yaw[static_cast<size_t>(j)], 0.0, 1e-9);
    }
  }
  // Holds outside [t_0, t_M], right-continuous at the ends (the integrator's side).
  const auto before = ms.evaluate(-1.0), after = ms.evaluate(7.0), late = ms.evaluate(20.0);
  EXPECT_EQ(before.d[0], p.waypoints.front());
  EXPECT_EQ(after.d[4], Vec3::Zero());
  EXPECT_LT((late.d[0] - p.waypoints.back()).norm(), 1e-12);
  EXPECT_NEAR(late.yaw[0], 3.0, 1e-12);
  EXPECT_EQ(ms.breakpoints(), (std::vector<double>{0.0, 7.0}));
}

TEST(MinSnap, ContinuousToTheSixthDerivativeAtTheJoints) {
  // Continuity of p..p''' is built in; p'''' to p^(6) must come out of the optimisation (the
  // Euler-Lagrange jump conditions for free velocity, acceleration and jerk at a joint). The
  // 7th derivative jumps (a test that can fail): bound 1e-7 relative to the channel's scale of
  // that derivative for orders 0..6, a jump of > 1e-3 of it for order 7 somewhere.
  const MinSnap ms(square_with_yaw());
  const PiecewisePolynomial& poly = ms.polynomial();
  double jump7 = 0.0;
  for (int ch = 0; ch < 4; ++ch)
    for (int order = 0; order <= 7; ++order) {
      double scale = 1e-12;
      for (double t : grid(0.0, 7.0, 200))
        scale = std::max(scale, std::abs(poly.derivative(t, order, ch)));
      for (size_t k = 1; k + 1 < poly.knots().size(); ++k) {
        const double t = poly.knots()[k];
        const double jump =
            std::abs(poly.derivative(t, order, ch, true) - poly.derivative(t, order, ch));
        if (order <= 6)
          EXPECT_LT(jump, 1e-7 * scale) << "channel " << ch << " order " << order << " knot " << k;
        else
          jump7 = std::max(jump7, jump / scale);
      }
    }
  EXPECT_GT(jump7, 1e-3);
}

TEST(MinSnap, DerivativesMatchFiniteDifferences) {
  const MinSnap ms(square_with_yaw());
  check_fd(ms, grid(0.01, 6.99, 60), poly_bound(ms.polynomial()), true);
  // Allocated times, many waypoints.
  MinSnapParams p;
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int k = 0; k < 9; ++k) p.waypoints.emplace_back(u(rng), u(rng), -1.0 + 0.3 * u(rng));
  p.speed = 1.5;
  const MinSnap m2(p);
  check_fd(m2, grid(0.01, m2.times().back() - 0.01, 80), poly_bound(m2.polynomial()));
}

TEST(MinSnap, SnapIsMinimalAmongAdmissiblePerturbations) {
  // A perturbation that keeps the waypoints and the rest conditions (a bump that vanishes with
  // its first three derivatives at every joint: tau^4 (1 - tau)^4 on a segment) must not lower
  // int (p'''')^2; it raises it by exactly the bump's own cost when the solution is optimal
  // (first variation zero): J(p + e b) = J(p) + e^2 J(b), checked to 1e-9 relative.
  const MinSnap ms(square_with_yaw());
  const PiecewisePolynomial& poly = ms.polynomial();
  const double J0 = poly.squared_integral(4, 0);
  for (int seg = 0; seg < poly.segments(); ++seg) {
    for (double e : {1e-2, -1e-2}) {
      std::vector<std::array<std::vector<double>, 4>> c;
      for (int k = 0; k < poly.segments(); ++k) c.push_back(poly.coefficients(k));
      // tau^4 (1 - tau)^4 = tau^4 - 4 tau^5 + 6 tau^6 - 4 tau^7 + tau^8: degree 8, pad.
      const double bump[9] = {0, 0, 0, 0, 1, -4, 6, -4, 1};
      for (auto& s : c)
        for (auto& ch : s) ch.resize(9, 0.0);
      for (int j = 0; j < 9; ++j)
        c[static_cast<size_t>(seg)][0][static_cast<size_t>(j)] += e * bump[j];
      const PiecewisePolynomial pert(poly.knots(), c);
      std::vector<std::array<std::vector<double>, 4>> b(static_cast<size_t>(poly.segments()));
      for (auto& s : b)
        for (auto& ch : s) ch.assign(9, 0.0);
      for (int j = 0; j < 9; ++j) b[static_cast<size_t>(seg)][0][static_cast<size_t>(j)] = bump[j];
      const double Jb = PiecewisePolynomial(poly.knots(), b).squared_integral(4, 0);
      EXPECT_NEAR(pert.squared_integral(4, 0), J0 + e * e * Jb, 1e-9 * J0) << "segment " << seg;
    }
  }
}

TEST(MinSnap, TimeAllocationAndErrors) {
  MinSnapParams p;
  p.waypoints = {{0, 0, -1}, {3, 0, -1}, {3, 4, -1}};
  p.speed = 2.0;
  EXPECT_EQ(min_snap_times(p), (std::vector<double>{0.0, 1.5, 3.5}));
  auto error = [](const MinSnapParams& q) -> std::string {
    try {
      const MinSnap m(q);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  MinSnapParams q = p;
  q.waypoints.resize(1);
  EXPECT_NE(error(q).find("at least 2 waypoints"), std::string::npos);
  q = p;
  q.times = {0.0, 1.0};
  EXPECT_NE(error(q).find("one time per waypoint"), std::string::npos);
  q.times = {0.0, 2.0, 2.0};
  EXPECT_NE(error(q).find("strictly increasing"), std::string::npos);
  q = p;
  q.waypoints[2] = q.waypoints[1];
  EXPECT_NE(error(q).find("waypoints[2]"), std::string::npos);
  q = p;
  q.speed = 0.0;
  EXPECT_NE(error(q).find("speed"), std::string::npos);
  q = p;
  q.yaw = {0.0, 1.0};
  EXPECT_NE(error(q).find("one yaw per waypoint"), std::string::npos);
  q = p;
  q.waypoints[1].x() = NAN;
  EXPECT_NE(error(q).find("waypoints[1]"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Sampled paths.

namespace {

SampledPath sine_path(double f, double rate, double T, bool derivatives = false,
                      double yaw_rate = 0.0) {
  SampledPath s;
  const int n = static_cast<int>(std::lround(T * rate)) + 1;
  const double w = 2.0 * M_PI * f;
  for (int i = 0; i < n; ++i) {
    const double t = i / rate;
    s.t.push_back(t);
    s.p.emplace_back(std::sin(w * t), 0.5 * std::cos(w * t), -1.0 + 0.1 * t);
    if (yaw_rate != 0.0) s.yaw.push_back(wrap_pi(yaw_rate * t));
    if (derivatives)
      for (int k = 1; k <= 4; ++k) {
        const double wk = std::pow(w, k), ph = k * M_PI / 2.0;
        s.derivatives[static_cast<size_t>(k - 1)].emplace_back(
            wk * std::sin(w * t + ph), 0.5 * wk * std::cos(w * t + ph), k == 1 ? 0.1 : 0.0);
      }
  }
  return s;
}

}  // namespace

TEST(SampledReference, InterpolatesExactlyAndIsC4) {
  // cutoff 0: the quintic interpolating spline: p(t_i) = y_i (1e-12); p..p'''' continuous at
  // the samples; p^(5) jumps. Continuity bound: 1e-8 of the channel's scale of that derivative,
  // at least 1e-8 |p|_max / h^order (the round-off of a derivative of order k of a spline with
  // knot spacing h; the linear z channel has p''' = 0 and round-off jumps of ~1e-11).
  const SampledPath s = sine_path(0.3, 10.0, 5.0);
  const SampledReference ref(s, 0.0);
  const PiecewisePolynomial& poly = ref.polynomial();
  for (size_t i = 0; i + 1 < s.t.size(); ++i)
    EXPECT_LT((ref.evaluate(s.t[i]).d[0] - s.p[i]).norm(), 1e-12) << i;
  double jump5 = 0.0;
  for (int ch = 0; ch < 3; ++ch)
    for (int order = 0; order <= 5; ++order) {
      double scale = 0.0, pmax = 0.0;
      for (double t : grid(0.0, 5.0, 100)) {
        scale = std::max(scale, std::abs(poly.derivative(t, order, ch)));
        pmax = std::max(pmax, std::abs(poly.derivative(t, 0, ch)));
      }
      scale = std::max(scale, pmax / std::pow(0.1, order));
      for (size_t k = 1; k + 1 < s.t.size(); ++k) {
        const double j =
            std::abs(poly.derivative(s.t[k], order, ch, true) - poly.derivative(s.t[k], order, ch));
        if (order <= 4)
          EXPECT_LT(j, 1e-8 * scale) << "order " << order << " channel " << ch;
        else
          jump5 = std::max(jump5, j / scale);
      }
    }
  EXPECT_GT(jump5, 1e-6);
  // Away from the ends the interpolant of a 0.3 Hz sine sampled at 10 Hz is accurate: the
  // quintic spline's error ~ h^6 |p^(6)| ~ 1e-6 (h = 0.1, |p^(6)| = (2 pi 0.3)^6 = 46).
  for (double t : grid(1.0, 4.0, 30)) {
    const auto r = ref.evaluate(t);
    EXPECT_NEAR(r.d[0].x(), std::sin(2 * M_PI * 0.3 * t), 1e-5) << t;
    EXPECT_NEAR(r.d[1].x(), 2 * M_PI * 0.3 * std::cos(2 * M_PI * 0.3 * t), 1e-4) << t;
  }
}

TEST(SampledReference, SmoothingFollowsItsLowPassResponse) {
  // The smoothing spline with cutoff f_c passes a sine of frequency f with gain
  // ~1 / (1 + (f / f_c)^6) (the continuous-time penalised least-squares filter; sampling at
  // 100 Hz, far above f_c = 1 Hz). Gain measured by a least-squares fit in the middle 10 s of a
  // 30 s record: within 0.02 of 1 / (1 + (f/f_c)^6) for f = 0.3, 0.8, 1, 1.3, 2 Hz.
  for (double f : {0.3, 0.8, 1.0, 1.3, 2.0}) {
    SampledPath s;
    for (int i = 0; i <= 3000; ++i) {
      const double t = i / 100.0;
      s.t.push_back(t);
      s.p.emplace_back(std::sin(2 * M_PI * f * t), 0.0, 0.0);
    }
    const SampledReference ref(s, 1.0);
    double ss = 0, sc = 0, cc = 0, ys = 0, yc = 0;
    for (double t : grid(10.0, 20.0, 2000)) {
      const double sn = std::sin(2 * M_PI * f * t), cs = std::cos(2 * M_PI * f * t);
      const double y = ref.evaluate(t).d[0].x();
      ss += sn * sn, sc += sn * cs, cc += cs * cs, ys += y * sn, yc += y * cs;
    }
    const double det = ss * cc - sc * sc;
    const double a = (ys * cc - yc * sc) / det, b = (yc * ss - ys * sc) / det;
    const double gain = std::hypot(a, b);
    EXPECT_NEAR(gain, 1.0 / (1.0 + std::pow(f / 1.0, 6)), 0.02) << "f = " << f;
    EXPECT_LT(std::abs(b), 0.02) << "zero phase, f = " << f;
  }
}

TEST(SampledReference, GivenDerivativesAreInterpolatedExactly) {
  // Degree-9 Hermite through (p, p', p'', p''', p'''') of a sine at 20 Hz: exact at the
  // samples (1e-12) and between them within the Hermite error h^10 |p^(10)| / 10! 2^-10 ... ~
  // 1e-16 here (bound 1e-10); the given derivatives come back at the samples.
  const SampledPath s = sine_path(0.5, 20.0, 4.0, true);
  const SampledReference ref(s, 0.0);
  for (size_t i = 0; i + 1 < s.t.size(); i += 7) {
    const auto r = ref.evaluate(s.t[i]);
    EXPECT_LT((r.d[0] - s.p[i]).norm(), 1e-12);
    for (int k = 1; k <= 4; ++k)
      EXPECT_LT((r.d[static_cast<size_t>(k)] - s.derivatives[static_cast<size_t>(k - 1)][i]).norm(),
                1e-9 * std::pow(M_PI, k));
  }
  const double w = M_PI;
  for (double t : grid(0.1, 3.9, 50)) {
    const auto r = ref.evaluate(t);
    EXPECT_NEAR(r.d[0].x(), std::sin(w * t), 1e-10);
    EXPECT_NEAR(r.d[2].x(), -w * w * std::sin(w * t), 1e-8);
    EXPECT_NEAR(r.d[4].x(), std::pow(w, 4) * std::sin(w * t), 1e-6);
  }
  check_fd(ref, grid(0.1, 3.9, 40), poly_bound(ref.polynomial()));
}

TEST(SampledReference, YawIsUnwrappedAndDerivativesMatchFiniteDifferences) {
  // Yaw turning at 1 rad/s, given wrapped to (-pi, pi]: the reference unwraps it, so psi' = 1
  // everywhere (no 2 pi jump), within the smoothing spline's accuracy.
  const SampledPath s = sine_path(0.2, 50.0, 10.0, false, 1.0);
  const SampledReference ref(s, 2.0);
  for (double t : grid(1.0, 9.0, 40)) {
    const auto r = ref.evaluate(t);
    ASSERT_TRUE(r.has_yaw);
    EXPECT_NEAR(r.yaw[1], 1.0, 1e-3) << t;
    EXPECT_NEAR(wrap_pi(r.yaw[0] - t), 0.0, 1e-3) << t;
  }
  // Samples at 50 Hz: keep the finite-difference points off the sample times (the 5th
  // derivative jumps there) and the spline bound valid.
  std::vector<double> times;
  for (double t : grid(0.5, 9.5, 45)) times.push_back(std::floor(t * 50.0) / 50.0 + 0.01);
  check_fd(ref, times, poly_bound(ref.polynomial()), true);
}

TEST(SampledReference, Errors) {
  auto error = [](const SampledPath& p, double fc) -> std::string {
    try {
      const SampledReference r(p, fc);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  SampledPath s = sine_path(0.2, 10.0, 1.0);
  EXPECT_EQ(error(s, 1.0), "");
  SampledPath one = s;
  one.t.resize(1), one.p.resize(1);
  EXPECT_NE(error(one, 1.0).find("at least 2 samples"), std::string::npos);
  SampledPath back = s;
  back.t[3] = back.t[2];
  EXPECT_NE(error(back, 1.0).find("strictly increasing"), std::string::npos);
  EXPECT_NE(error(s, -1.0).find("cutoff"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Lissajous and step.

TEST(Lissajous, ClosedFormAndFiniteDifferences) {
  LissajousParams p;
  p.amplitude = Vec3(1.5, 0.75, 0.2);
  p.frequency = Vec3(0.1, 0.2, 0.15);
  p.phase = Vec3(0.3, 0.0, -0.5);
  const Lissajous l(p);
  const auto r0 = l.evaluate(0.0);
  EXPECT_NEAR(r0.d[0].x(), p.center.x() + 1.5 * std::sin(0.3), 1e-15);
  EXPECT_NEAR(r0.d[1].y(), 0.75 * 2 * M_PI * 0.2, 1e-15);
  EXPECT_FALSE(r0.has_yaw);
  check_fd(l, grid(0.0, 20.0, 50), [&](double, int order, int ch) {
    return p.amplitude[ch] * std::pow(2 * M_PI * p.frequency[ch], order);
  });
}

TEST(Step, HoldsThenJumps) {
  StepParams p;
  p.yaw_from = 0.0;
  p.yaw_to = 1.0;
  const Step s(p);
  EXPECT_EQ(s.evaluate(0.999).d[0], p.from);
  EXPECT_EQ(s.evaluate(1.0).d[0], p.to);  // right-continuous
  EXPECT_EQ(s.evaluate(1.0).yaw[0], 1.0);
  EXPECT_EQ(s.evaluate(5.0).d[2], Vec3::Zero());
  EXPECT_EQ(s.breakpoints(), std::vector<double>{1.0});
}

TEST(PiecewisePolynomial, SquaredIntegralIsExact) {
  // int_0^2 (d^2/dt^2 (t^3))^2 dt with one segment of length 2: p(tau) = 8 tau^3,
  // p'' = 6 t -> int 36 t^2 = 12 t^3 |_0^2 = 96.
  std::vector<std::array<std::vector<double>, 4>> c(1);
  for (auto& ch : c[0]) ch.assign(4, 0.0);
  c[0][0][3] = 8.0;
  const PiecewisePolynomial p({0.0, 2.0}, c);
  EXPECT_NEAR(p.squared_integral(2, 0), 96.0, 1e-12);
  EXPECT_NEAR(p.derivative(1.5, 2, 0), 9.0, 1e-13);
}

// ---------------------------------------------------------------------------------------------
// Export for the independent solve (tests/cli/min_snap_qp.py).

TEST(MinSnapExport, Cases) {
  const char* path = std::getenv("DOBIBS_MINSNAP_EXPORT");
  if (!path) GTEST_SKIP() << "DOBIBS_MINSNAP_EXPORT not set (run by tests/cli/min_snap_qp.py)";
  std::ofstream o(path);
  o.precision(17);
  std::vector<MinSnapParams> cases{square_with_yaw()};
  MinSnapParams two;
  two.waypoints = {{0, 0, -1}, {2, 1, -2}};
  two.times = {1.0, 4.0};
  cases.push_back(two);
  MinSnapParams many;
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int k = 0; k < 12; ++k) many.waypoints.emplace_back(u(rng), u(rng), -2.0 + 0.5 * u(rng));
  many.speed = 2.0;
  cases.push_back(many);
  for (const MinSnapParams& p : cases) {
    const MinSnap ms(p);
    const auto& t = ms.times();
    o << "case " << t.size() << ' ' << (p.yaw.empty() ? 0 : 1) << '\n';
    for (size_t k = 0; k < t.size(); ++k) {
      o << "waypoint " << t[k] << ' ' << p.waypoints[k].transpose();
      if (!p.yaw.empty()) o << ' ' << p.yaw[k];
      o << '\n';
    }
    for (int ch = 0; ch < (p.yaw.empty() ? 3 : 4); ++ch)
      o << "cost " << ch << ' ' << ms.polynomial().squared_integral(4, ch) << '\n';
    for (double s : grid(t.front(), t.back(), 97)) {
      const auto r = ms.evaluate(s);
      for (int ch = 0; ch < (p.yaw.empty() ? 3 : 4); ++ch) {
        o << "sample " << s << ' ' << ch;
        for (int k = 0; k < 5; ++k)
          o << ' ' << (ch < 3 ? r.d[static_cast<size_t>(k)][ch] : r.yaw[static_cast<size_t>(k)]);
        o << '\n';
      }
    }
  }
  ASSERT_TRUE(o.good());
}
