// Multi-rate timing of the SITL replica (sitl/timing.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dobibs/sitl/timing.hpp"

using namespace dobibs::sitl;

namespace {
struct Stats {
  double mean = 0, std = 0, min = 1e9, max = -1e9;
};
Stats periods(const JitterParams& p, std::uint64_t seed, int n) {
  JitteredClock clock(p, seed);
  std::vector<double> T(n);
  double t_prev = clock.advance();
  for (int k = 0; k < n; ++k) {
    const double t = clock.advance();
    T[k] = t - t_prev;
    t_prev = t;
  }
  Stats s;
  for (double x : T) {
    s.mean += x;
    s.min = std::min(s.min, x);
    s.max = std::max(s.max, x);
  }
  s.mean /= n;
  for (double x : T) s.std += (x - s.mean) * (x - s.mean);
  s.std = std::sqrt(s.std / (n - 1));
  return s;
}
}  // namespace

// Uniform jitter: mean and std as configured. N = 100000: standard error of the mean
// spread/sqrt(N), of the std ~ spread * sqrt(0.8/N) (uniform kurtosis 1.8); tolerance 5 of them.
TEST(SitlTiming, JitteredPeriodsHaveTheConfiguredMeanAndSpread) {
  const JitterParams p{0.020, 0.002, 0.0, 0.0};
  const int N = 100000;
  const Stats s = periods(p, 42, N);
  EXPECT_NEAR(s.mean, 0.020, 5 * 0.002 / std::sqrt(N));
  EXPECT_NEAR(s.std, 0.002, 5 * 0.002 * std::sqrt(0.8 / N));
  EXPECT_GE(s.min, 0.020 - std::sqrt(3.0) * 0.002);
  EXPECT_LE(s.max, 0.020 + std::sqrt(3.0) * 0.002);
  // Deterministic given the seed, different across seeds.
  EXPECT_EQ(periods(p, 42, 100).mean, periods(p, 42, 100).mean);
  EXPECT_NE(periods(p, 42, 100).mean, periods(p, 43, 100).mean);
}

// Whole milliseconds: a mean of 4.5 ms gives 4 and 5 ms steps half the time each (std 0.5 ms);
// with continuous jitter too, the variance is spread^2 + E[frac (1 - frac)] q^2, the expectation
// computed here by quadrature over the uniform jitter.
TEST(SitlTiming, WholeMillisecondStepsKeepTheMean) {
  const int N = 100000;
  const Stats a = periods({0.0045, 0.0, 0.001, 0.001}, 1, N);
  EXPECT_NEAR(a.mean, 0.0045, 5 * 0.0005 / std::sqrt(N));
  EXPECT_NEAR(a.std, 0.0005, 5 * 0.0005 / std::sqrt(N));
  EXPECT_NEAR(a.min, 0.004, 1e-12);
  EXPECT_NEAR(a.max, 0.005, 1e-12);

  const double mean = 0.0042, spread = 0.0003, q = 0.001, h = std::sqrt(3.0) * spread;
  double e = 0.0;
  const int M = 100000;
  for (int i = 0; i < M; ++i) {
    const double x = (mean - h + 2 * h * (i + 0.5) / M) / q;
    const double f = x - std::floor(x);
    e += f * (1 - f) / M;
  }
  const double expected_std = std::sqrt(spread * spread + e * q * q);
  const Stats b = periods({mean, spread, q, 0.001}, 2, N);
  EXPECT_NEAR(b.mean, mean, 5 * expected_std / std::sqrt(N));
  EXPECT_NEAR(b.std, expected_std, 5 * expected_std * std::sqrt(1.0 / N));
  // jMAVSim's step is at least 1 ms.
  EXPECT_GE(periods({0.0012, 0.001, 0.001, 0.001}, 3, 1000).min, 0.001 - 1e-15);
}

// jMAVSim's fixed-rate step with wake-up latency eps_k ~ U(0, L), L = sqrt(6) spread: the
// periods T + eps_k - eps_{k-1} have mean T (the sum telescopes: |mean - T| <= L / N exactly),
// std `spread`, lag-1 correlation -1/2, and the times never drift off the grid (0 <= t_k -
// k T <= L). Std tolerance: periods d_k are MA(1); Var(d^2) = L^4 (1/15 - 1/36) for the
// triangular d, the lag-1 covariance of d^2 is at most that, so SE(s) / s <= sqrt(3 Var(d^2)) /
// (2 E[d^2]) / sqrt(N) = 1.03 / sqrt(N); 5 of them. Correlation: SE ~ 1 / sqrt(N), 5 of them.
TEST(SitlTiming, FixedRateStepsHaveTheConfiguredMeanAndSpreadAndDoNotDrift) {
  const double T = 0.004, spread = 0.001, L = FixedRateClock::max_latency(spread);
  const int N = 100000;
  FixedRateClock clock(T, spread, 7);
  std::vector<double> d(N);
  double t_prev = clock.advance(), grid = 0.0, max_off = 0.0, min_off = 1.0;
  for (int k = 0; k < N; ++k) {
    const double t = clock.advance();
    grid += T;
    max_off = std::max(max_off, t - grid);
    min_off = std::min(min_off, t - grid);
    d[k] = t - t_prev;
    t_prev = t;
  }
  double mean = 0.0;
  for (double x : d) mean += x / N;
  double var = 0.0, cov = 0.0;
  for (int k = 0; k < N; ++k) var += (d[k] - mean) * (d[k] - mean) / (N - 1);
  for (int k = 1; k < N; ++k) cov += (d[k] - mean) * (d[k - 1] - mean) / (N - 1);
  EXPECT_NEAR(mean, T, L / N + 1e-15);
  EXPECT_NEAR(std::sqrt(var), spread, 5 * 1.03 * spread / std::sqrt(N));
  EXPECT_NEAR(cov / var, -0.5, 5 / std::sqrt(N));
  EXPECT_GE(min_off, -1e-12);
  EXPECT_LE(max_off, L + 1e-12);
  EXPECT_GT(max_off, 0.9 * L);  // the latency does use its range
}

// Off: exactly the summed grid of a plain step counter, whatever the seed.
TEST(SitlTiming, FixedRateStepsWithoutJitterAreTheExactGrid) {
  FixedRateClock a(0.004, 0.0, 1, 0.25), b(0.004, 0.0, 2, 0.25);
  double next = 0.25;
  for (int k = 0; k < 20000; ++k) {
    ASSERT_EQ(a.advance(), next);
    ASSERT_EQ(b.advance(), next);
    next += 0.004;
  }
}

// orb_set_interval: IMU publications every 4 ms wake a 10 ms subscriber (LPE) every 12 ms;
// LPE publications every 12 ms wake a 20 ms subscriber (the controller) every 24 ms.
TEST(SitlTiming, SubscriptionIntervalWakesOnTheFirstPublicationAfterIt) {
  IntervalSubscription lpe(0.010), ctrl(0.020);
  std::vector<double> lpe_wakes, ctrl_wakes;
  for (int k = 0; k < 100; ++k) {
    const double t = 0.004 * k;
    if (lpe.on_publication(t)) {
      lpe_wakes.push_back(t);
      if (ctrl.on_publication(t)) ctrl_wakes.push_back(t);
    }
  }
  for (std::size_t i = 1; i < lpe_wakes.size(); ++i)
    EXPECT_NEAR(lpe_wakes[i] - lpe_wakes[i - 1], 0.012, 1e-12);
  for (std::size_t i = 1; i < ctrl_wakes.size(); ++i)
    EXPECT_NEAR(ctrl_wakes[i] - ctrl_wakes[i - 1], 0.024, 1e-12);
  EXPECT_NEAR(first_publication_after_interval(0.0, 0.010, 0.0, 0.004), 0.012, 1e-15);
  EXPECT_NEAR(first_publication_after_interval(0.0, 0.012, 0.0, 0.004), 0.012, 1e-15);
  EXPECT_NEAR(first_publication_after_interval(0.012, 0.020, 0.0, 0.012), 0.036, 1e-15);
  EXPECT_NEAR(first_publication_after_interval(0.0, 0.010, 0.001, 0.004), 0.013, 1e-15);
}

TEST(SitlTiming, MeasuredDt) {
  MeasuredDt dt(0.004);
  EXPECT_EQ(dt.tick(1.0), 0.004);
  EXPECT_NEAR(dt.tick(1.021), 0.021, 1e-12);
  EXPECT_NEAR(dt.tick(1.045), 0.024, 1e-12);
}
