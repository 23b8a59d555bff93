// Reference trajectories: analytic derivatives 1..4 against central finite differences of the
// next-lower derivative. With step h the central difference has truncation error h^2/6 |f'''|
// and round-off ~ eps |f| / h; h = 1e-4 s keeps both below 1e-7 for these smooth signals.
#include <gtest/gtest.h>

#include "dobibs/core/trajectory.hpp"

using namespace dobibs;

namespace {

void check_derivatives(const Trajectory& traj, double t0, double t1, double tol) {
  const double h = 1e-4;
  for (double t = t0; t <= t1; t += 0.37) {
    const auto rp = traj.evaluate(t + h), rm = traj.evaluate(t - h), r = traj.evaluate(t);
    for (int k = 1; k <= 4; ++k) {
      const Vec3 fd = (rp.d[k - 1] - rm.d[k - 1]) / (2.0 * h);
      EXPECT_LT((fd - r.d[k]).norm(), tol * std::max(1.0, r.d[k].norm()))
          << "derivative " << k << " at t = " << t;
    }
  }
}

}  // namespace

TEST(Figure8, DerivativesMatchFiniteDifferencesDuringRamp) {
  Figure8 f{Figure8Params{}};
  check_derivatives(f, 0.05, 7.9, 1e-6);
}

TEST(Figure8, DerivativesMatchFiniteDifferencesAfterRamp) {
  Figure8 f{Figure8Params{}};
  check_derivatives(f, 8.1, 40.0, 1e-6);
}

TEST(Figure8, PhaseIsIntegratedExactly) {
  // theta' = 2 pi / T(t): compare theta(t) with a fine trapezoidal integral of 2 pi / T.
  Figure8Params p;
  Figure8 f{p};
  double theta = 0.0;
  const int n = 200000;
  const double t_end = 12.0, dt = t_end / n;
  auto T = [&](double t) {
    return t < p.ramp_duration
               ? p.period_start + (p.period_end - p.period_start) * t / p.ramp_duration
               : p.period_end;
  };
  for (int i = 0; i < n; ++i) {
    const double a = i * dt, b = a + dt;
    theta += 0.5 * dt * (2 * M_PI / T(a) + 2 * M_PI / T(b));
  }
  EXPECT_NEAR(f.phase(t_end)[0], theta, 1e-7);
  // Not the authors' 2 pi t / T(t) (about 0.9 rad apart at t = 12 s).
  EXPECT_GT(std::abs(f.phase(t_end)[0] - 2 * M_PI * t_end / p.period_end), 0.5);
}

TEST(Figure8, MatchesThePaperAtStartAndIsContinuousAtRampEnd) {
  Figure8 f{Figure8Params{}};
  const auto r0 = f.evaluate(0.0);
  EXPECT_NEAR(r0.d[0].x(), 1.0, 1e-15);
  EXPECT_NEAR(r0.d[0].y(), 0.0, 1e-15);
  EXPECT_NEAR(r0.d[0].z(), -0.85, 1e-15);
  EXPECT_NEAR(r0.d[1].x(), 1.5 * 2 * M_PI / 20.0, 1e-12);  // A theta'(0)
  const auto a = f.evaluate(8.0 - 1e-9), b = f.evaluate(8.0 + 1e-9);
  EXPECT_LT((a.d[0] - b.d[0]).norm(), 1e-8);
  EXPECT_LT((a.d[1] - b.d[1]).norm(), 1e-7);
  ASSERT_EQ(f.breakpoints().size(), 1u);
  EXPECT_DOUBLE_EQ(f.breakpoints()[0], 8.0);
}

TEST(Circle, DerivativesMatchFiniteDifferences) {
  Circle c{CircleParams{}};
  check_derivatives(c, 0.0, 20.0, 1e-6);
}

TEST(Hover, IsConstant) {
  Hover h{HoverParams{}};
  const auto r = h.evaluate(3.0);
  EXPECT_EQ(r.d[0], Vec3(0, 0, -1));
  for (int k = 1; k <= 4; ++k) EXPECT_EQ(r.d[k], Vec3::Zero());
}

TEST(SinChain, FourthDerivativeOfComposition) {
  // sin(2 theta) with theta = t^2: compare against finite differences of the 3rd derivative.
  auto th = [](double t) { return std::array<double, 5>{t * t, 2 * t, 2, 0, 0}; };
  const double t = 0.7, h = 1e-4;
  const auto a = sin_chain(2.0, th(t + h)), b = sin_chain(2.0, th(t - h)),
             c = sin_chain(2.0, th(t));
  for (int k = 1; k <= 4; ++k)
    EXPECT_NEAR((a[k - 1] - b[k - 1]) / (2 * h), c[k], 1e-5 * std::max(1.0, std::abs(c[k])));
}

// The authors' figure-8 (phase: authors): theta = 2 pi_a t / T(t), feed-forward with T frozen.
TEST(Figure8Authors, PositionIsTheAuthorsFormula) {
  Figure8Params p;
  p.phase = Figure8Params::Phase::kAuthors;
  Figure8 f{p};
  for (double t : {0.0, 3.3, 7.9, 8.0, 15.2, 41.7}) {
    const double T = t < 8.0 ? 20.0 - t : 12.0;  // T = 20 - t until T = 12
    const auto r = f.evaluate(t);
    EXPECT_NEAR(r.d[0].x(), 1.0 + 1.5 * std::sin(2 * 3.14 * t / T), 1e-14) << t;
    EXPECT_NEAR(r.d[0].y(), 0.75 * std::sin(4 * 3.14 * t / T), 1e-14) << t;
    EXPECT_NEAR(r.d[0].z(), -0.85, 1e-15);
    // Feed-forward velocity as the authors wrote it: 2 pi_a A cos(theta) / T.
    EXPECT_NEAR(r.d[1].x(), 2 * 3.14 * 1.5 * std::cos(2 * 3.14 * t / T) / T, 1e-13) << t;
    EXPECT_NEAR(r.d[4].y(), 0.75 * std::pow(4 * 3.14 / T, 4) * std::sin(4 * 3.14 * t / T),
                1e-10 * std::pow(4 * 3.14 / T, 4))
        << t;
  }
}

TEST(Figure8Authors, FeedForwardIsConsistentOnlyAfterTheRamp) {
  Figure8Params p;
  p.phase = Figure8Params::Phase::kAuthors;
  Figure8 f{p};
  // After the ramp T is constant, so the derivatives are exact.
  check_derivatives(f, 8.1, 30.0, 1e-6);
  // During the ramp the true velocity of p_d exceeds the feed-forward: d/dt(2 pi t/(20 - t)) =
  // 2 pi 20 / (20 - t)^2 against the assumed 2 pi / (20 - t); at t = 6 s the ratio is 20/14.
  const double h = 1e-5, t = 6.0;
  const Vec3 fd = (f.evaluate(t + h).d[0] - f.evaluate(t - h).d[0]) / (2 * h);
  const Vec3 ff = f.evaluate(t).d[1];
  const double theta = 2 * 3.14 * t / 14.0;
  EXPECT_NEAR(fd.x(), 1.5 * std::cos(theta) * 2 * 3.14 * 20.0 / (14.0 * 14.0), 1e-8);
  EXPECT_NEAR(ff.x(), 1.5 * std::cos(theta) * 2 * 3.14 / 14.0, 1e-12);
  EXPECT_GT(std::abs(fd.x() - ff.x()), 0.1);
}
