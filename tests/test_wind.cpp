// The wind process (exact Ornstein-Uhlenbeck discretisation and jMAVSim's recurrence), the
// random streams, the sensor suite, and (at the end of this file) the wind models' processes
// and the step gust on the wind grid.
//
// Statistical tolerances. Every statistical check compares an estimate with its exact value
// under the model and allows 4 standard errors (SE), with the SE derived for the estimator at
// hand (AR(1) formulas for the wind). For a correct implementation one such check fails with
// probability ~6e-5; the seeds are fixed, so the outcome is deterministic. The model errors
// these checks are meant to catch (step-dependent variance, sqrt(dt) vs dt scaling, a wrong
// correlation time, shared noise across axes) are tens of SE or more.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "dobibs/core/random.hpp"
#include "dobibs/core/sensors.hpp"
#include "dobibs/core/wind.hpp"

using namespace dobibs;

namespace {

WindParams ou_params(double step) {
  WindParams p;
  p.select(WindParams::Model::kOrnsteinUhlenbeck);
  p.mean = Vec3(0.0, -15.0, 0.0);
  p.ou().sigma = Vec3(6.0, 8.0, 0.0);
  p.ou().time_constant = 2.0;
  p.step = step;
  return p;
}

/// n steps of the process, one vector per axis (values after each step).
std::array<std::vector<double>, 3> run(WindProcess& w, long n) {
  std::array<std::vector<double>, 3> s;
  for (auto& a : s) a.reserve(static_cast<size_t>(n));
  for (long k = 0; k < n; ++k) {
    w.step();
    for (int i = 0; i < 3; ++i) s[i].push_back(w.current()[i]);
  }
  return s;
}

double mean(const std::vector<double>& x) {
  double s = 0;
  for (double v : x) s += v;
  return s / static_cast<double>(x.size());
}

/// Sample variance about the sample mean.
double variance(const std::vector<double>& x) {
  const double m = mean(x);
  double s = 0;
  for (double v : x) s += (v - m) * (v - m);
  return s / static_cast<double>(x.size());
}

/// Sample autocorrelation at lag k (standard estimator, mean-corrected).
double autocorrelation(const std::vector<double>& x, size_t k) {
  const double m = mean(x);
  double num = 0, den = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    den += (x[i] - m) * (x[i] - m);
    if (i + k < x.size()) num += (x[i] - m) * (x[i + k] - m);
  }
  return num / den;
}

/// Sample correlation of two equally long series.
double correlation(const std::vector<double>& x, const std::vector<double>& y) {
  const double mx = mean(x), my = mean(y);
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  return sxy / std::sqrt(sxx * syy);
}

std::vector<double> increments(const std::vector<double>& x) {
  std::vector<double> d(x.size() - 1);
  for (size_t i = 0; i + 1 < x.size(); ++i) d[i] = x[i + 1] - x[i];
  return d;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Ornstein-Uhlenbeck wind.

TEST(Wind, OuStationaryStdAndMeanDoNotDependOnTheStep) {
  // For an AR(1) series with coefficient phi = e^{-Delta/tau} and N samples:
  //   var(sample variance) ~ 2 sigma^4 / N_eff,  N_eff = N (1 - phi^2) / (1 + phi^2),
  //   so SE(std) = sigma / sqrt(2 N_eff);
  //   var(sample mean) ~ sigma^2 / N (1 + phi) / (1 - phi).
  // Each step size runs 4000 s = 1000 tau (N_eff ~ 1000 at Delta = 0.002: SE(std) ~ 2.2 %).
  // jMAVSim's dt-scaled noise would give std 0.38 m/s instead of 6 (hundreds of SE).
  for (double step : {0.002, 0.02, 0.2}) {
    WindParams p = ou_params(step);
    p.ou().stationary_start = true;
    WindProcess w(p, 42);
    const long n = std::lround(4000.0 / step);
    const auto s = run(w, n);
    const double phi = std::exp(-step / p.ou().time_constant);
    const double N = static_cast<double>(n);
    const double n_eff = N * (1 - phi * phi) / (1 + phi * phi);
    for (int i = 0; i < 2; ++i) {
      const double sigma = p.ou().sigma[i];
      const double se_std = sigma / std::sqrt(2.0 * n_eff);
      const double se_mean = sigma * std::sqrt((1 + phi) / ((1 - phi) * N));
      EXPECT_NEAR(std::sqrt(variance(s[i])), sigma, 4.0 * se_std)
          << "step " << step << " axis " << i;
      EXPECT_NEAR(mean(s[i]), p.mean[i], 4.0 * se_mean) << "step " << step << " axis " << i;
    }
    // sigma_3 = 0 and W_3 = 0: the vertical wind is exactly zero at every step.
    for (double v : s[2]) ASSERT_EQ(v, 0.0) << "step " << step;
  }
}

TEST(Wind, OuAutocorrelationIsExponentialWithTimeConstantTau) {
  // Delta = 0.02 s, N = 1e6 (20000 s). The lag-k autocorrelation of AR(1) is phi^k =
  // e^{-k Delta / tau}; Bartlett's formula gives its sampling variance
  //   var(r_k) ~ [(1 + phi^2)(1 - phi^{2k}) / (1 - phi^2) - 2 k phi^{2k}] / N,
  // (SE 1.4e-4 at k = 1, ~5e-3 at k = 50). Its bias, O((1 + phi)/((1 - phi) N)) ~ 2e-4 at the
  // largest lags, is well below the SE. tau_hat = -Delta / ln r_1 then has
  // SE(tau) = Delta / (phi ln(phi)^2) SE(r_1) ~ 0.03 s.
  const double step = 0.02;
  WindParams p = ou_params(step);
  p.ou().stationary_start = true;
  WindProcess w(p, 7);
  const long n = 1000000;
  const auto s = run(w, n);
  const double phi = std::exp(-step / p.ou().time_constant), N = static_cast<double>(n);
  for (int i = 0; i < 2; ++i) {
    for (size_t k : {1u, 25u, 50u, 100u, 200u}) {
      const double pk = std::pow(phi, static_cast<double>(k));
      const double var_rk = ((1 + phi * phi) * (1 - pk * pk) / (1 - phi * phi) -
                             2.0 * static_cast<double>(k) * pk * pk) /
                            N;
      EXPECT_NEAR(autocorrelation(s[i], k), pk, 4.0 * std::sqrt(var_rk))
          << "axis " << i << " lag " << k << " (" << static_cast<double>(k) * step << " s)";
    }
    const double r1 = autocorrelation(s[i], 1);
    const double tau_hat = -step / std::log(r1);
    const double se_tau =
        step / (phi * std::log(phi) * std::log(phi)) * std::sqrt((1 - phi * phi) / N);
    EXPECT_NEAR(tau_hat, p.ou().time_constant, 4.0 * se_tau) << "axis " << i;
  }
}

TEST(Wind, OuAxesAreIndependent) {
  // Independent xi per axis: the lag-0 cross-correlation of the two horizontal axes' increments
  // (nearly white: their own autocorrelations are O(1 - phi)) has SE 1/sqrt(N); that of the
  // levels, two independent AR(1) series, has var ~ (1 + phi^2) / ((1 - phi^2) N).
  const double step = 0.02;
  WindParams p = ou_params(step);
  p.ou().stationary_start = true;
  WindProcess w(p, 11);
  const long n = 1000000;
  const auto s = run(w, n);
  const double N = static_cast<double>(n), phi = std::exp(-step / p.ou().time_constant);
  const auto d0 = increments(s[0]), d1 = increments(s[1]);
  EXPECT_NEAR(correlation(d0, d1), 0.0, 4.0 / std::sqrt(N));
  EXPECT_NEAR(correlation(s[0], s[1]), 0.0,
              4.0 * std::sqrt((1 + phi * phi) / ((1 - phi * phi) * N)));
}

TEST(Wind, JmavsimRecurrenceHasStepDependentStdAndSharedNoise) {
  // w_{k+1} - W = a (w_k - W) + Delta sigma xi_k with a = 1 - Delta/tau and one xi for all
  // axes: stationary var = Delta^2 sigma^2 / (1 - a^2); at Delta = 0.004, tau = 2 that is
  // std = (0.380, 0.506, 0) m/s for sigma = (6, 8, 0) (notes: 0.38 / 0.51). AR(1) with
  // coefficient a: N_eff = N (1 - a^2)/(1 + a^2) ~ 2000 for N = 1e6 (SE(std) ~ 1.6 %). A burn-in
  // of 1e4 steps (40 s = 20 tau) leaves a start-up transient of a^{2e4} ~ e^{-20}.
  WindParams p = ou_params(0.004);
  p.select(WindParams::Model::kJmavsim);
  WindProcess w(p, 3);
  run(w, 10000);
  const long n = 1000000;
  const auto s = run(w, n);
  const double dt = p.step, a = 1.0 - dt / p.ou().time_constant, N = static_cast<double>(n);
  const double n_eff = N * (1 - a * a) / (1 + a * a);
  const Vec3 expected_std = p.ou().sigma * dt / std::sqrt(1 - a * a);
  EXPECT_NEAR(expected_std[0], 0.38, 0.005);  // as docs/implementation-facts.md quotes
  EXPECT_NEAR(expected_std[1], 0.51, 0.005);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(std::sqrt(variance(s[i])), expected_std[i],
                4.0 * expected_std[i] / std::sqrt(2 * n_eff))
        << "axis " << i;
    EXPECT_NEAR(mean(s[i]), p.mean[i], 4.0 * expected_std[i] * std::sqrt((1 + a) / ((1 - a) * N)))
        << "axis " << i;
  }
  for (double v : s[2]) ASSERT_EQ(v, 0.0);
  // Shared xi and a common start at W: (w_1 - W_1)/sigma_1 and (w_2 - W_2)/sigma_2 are the same
  // series up to round-off (~eps |W_2| / std ~ 1e-14 relative per step), so their correlation
  // is 1 to ~1e-20; bound 1e-9.
  EXPECT_GT(correlation(s[0], s[1]), 1.0 - 1e-9);
}

TEST(Wind, SameSeedSameSequenceDifferentSeedDifferent) {
  for (auto model : {WindParams::Model::kOrnsteinUhlenbeck, WindParams::Model::kJmavsim}) {
    WindParams p = ou_params(0.004);
    p.select(model);
    p.ou().stationary_start = true;
    WindProcess a(p, 123), b(p, 123), c(p, 124);
    EXPECT_EQ(a.current(), b.current());
    EXPECT_NE(a.current()[0], c.current()[0]);
    int differ = 0;
    for (int k = 0; k < 1000; ++k) {
      a.step(), b.step(), c.step();
      ASSERT_EQ(a.current(), b.current()) << "step " << k;  // bit-identical
      differ += a.current()[0] != c.current()[0];
    }
    EXPECT_EQ(differ, 1000);
  }
}

TEST(Wind, InitialValue) {
  // Default: w(0) = W; explicit initial: exactly that; stationary start: w(0) ~ N(W, sigma^2)
  // per axis. Over M = 20000 independent processes, mean SE = sigma / sqrt(M), std SE =
  // sigma / sqrt(2 M) (0.5 %).
  WindParams p = ou_params(0.004);
  EXPECT_EQ(WindProcess(p, 1).current(), p.mean);
  p.ou().initial = Vec3(1.0, 2.0, 3.0);
  EXPECT_EQ(WindProcess(p, 1).current(), Vec3(1.0, 2.0, 3.0));
  p.ou().initial.reset();
  p.ou().stationary_start = true;
  const int M = 20000;
  std::array<std::vector<double>, 3> w0;
  for (int k = 0; k < M; ++k) {
    const WindProcess w(p, derive_seed(99, static_cast<std::uint64_t>(k)));
    for (int i = 0; i < 3; ++i) w0[i].push_back(w.current()[i]);
  }
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(mean(w0[i]), p.mean[i], 4.0 * p.ou().sigma[i] / std::sqrt(M)) << "axis " << i;
    EXPECT_NEAR(std::sqrt(variance(w0[i])), p.ou().sigma[i],
                4.0 * p.ou().sigma[i] / std::sqrt(2.0 * M))
        << "axis " << i;
  }
  for (double v : w0[2]) ASSERT_EQ(v, 0.0);
}

TEST(Wind, DeterministicModels) {
  WindParams p = ou_params(0.004);
  p.select(WindParams::Model::kNone);
  WindProcess none(p, 1);
  EXPECT_FALSE(none.is_stochastic());
  none.step();
  EXPECT_EQ(none.current(), Vec3::Zero());
  p.select(WindParams::Model::kConstant);
  WindProcess constant(p, 1);
  EXPECT_FALSE(constant.is_stochastic());
  constant.step();
  EXPECT_EQ(constant.current(), p.mean);
  p.select(WindParams::Model::kOrnsteinUhlenbeck);
  EXPECT_TRUE(WindProcess(p, 1).is_stochastic());
  EXPECT_EQ(WindProcess(p, 1).step_size(), 0.004);
}

// ---------------------------------------------------------------------------------------------
// Random streams.

TEST(RandomStream, NormalHasUnitVarianceAndIndependentDraws) {
  // N = 1e6 draws: SE(mean) = 1/sqrt(N), SE(var) = sqrt(2/N), SE(4th moment) = sqrt((105 - 9)/N),
  // SE(lag-1 correlation) = 1/sqrt(N) (consecutive draws are the two Box-Muller outputs).
  RandomStream r(2024);
  const int n = 1000000;
  std::vector<double> x(n);
  for (auto& v : x) v = r.normal();
  const double N = n;
  double m = 0, m2 = 0, m4 = 0, c1 = 0;
  for (int i = 0; i < n; ++i) {
    m += x[i];
    m2 += x[i] * x[i];
    m4 += x[i] * x[i] * x[i] * x[i];
    if (i + 1 < n) c1 += x[i] * x[i + 1];
  }
  m /= N, m2 /= N, m4 /= N, c1 /= N - 1;
  EXPECT_NEAR(m, 0.0, 4.0 / std::sqrt(N));
  EXPECT_NEAR(m2 - m * m, 1.0, 4.0 * std::sqrt(2.0 / N));
  EXPECT_NEAR(m4, 3.0, 4.0 * std::sqrt(96.0 / N));
  EXPECT_NEAR(c1, 0.0, 4.0 / std::sqrt(N));
}

TEST(RandomStream, UniformIsInTheOpenUnitInterval) {
  // SE(mean) = sqrt(1/12 / N).
  RandomStream r(5);
  const int n = 200000;
  double s = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    ASSERT_GT(u, 0.0);
    ASSERT_LT(u, 1.0);
    s += u;
  }
  EXPECT_NEAR(s / n, 0.5, 4.0 * std::sqrt(1.0 / 12.0 / n));
}

TEST(RandomStream, SeedsAndNamedStreams) {
  RandomStream a(1), b(1), c(2);
  for (int i = 0; i < 100; ++i) {
    const auto x = a.next();
    ASSERT_EQ(x, b.next());
    ASSERT_NE(x, c.next());
  }
  EXPECT_EQ(derive_seed(1, "wind"), derive_seed(1, "wind"));
  EXPECT_NE(derive_seed(1, "wind"), derive_seed(1, "sensors"));
  EXPECT_NE(derive_seed(1, "wind"), derive_seed(2, "wind"));
  EXPECT_NE(derive_seed(1, std::uint64_t{0}), derive_seed(1, std::uint64_t{1}));
}

// =============================================================================================
// Sensors. (Kept in this file until tests/CMakeLists.txt lists a test_sensors.cpp.)

namespace {

SensorParams exact_sensors() {
  return SensorParams{SensorChannel{}, SensorChannel{}, SensorChannel{}, SensorChannel{}};
}

/// A truth whose position is [t, 0, 0]; the other quantities are arbitrary but distinct.
Measurement truth_at(double t) {
  Measurement m;
  m.p = Vec3(t, 0.0, 0.0);
  m.v = Vec3(1.0, -2.0, 0.5 + t);
  m.R = rotation_from_euler_zyx(Vec3(0.1, -0.2, 0.3 + t));
  m.omega = Vec3(0.01, 0.02, -0.03 * t);
  return m;
}

/// Body-frame rotation vector log(Ra^T Rb).
Vec3 rotation_vector(const Mat3& Ra, const Mat3& Rb) {
  const Eigen::AngleAxisd aa(Mat3(Ra.transpose() * Rb));
  return aa.angle() * aa.axis();
}

}  // namespace

TEST(Sensors, ExactChannelsReturnTheTruth) {
  const SensorSuite s(exact_sensors(), 1);
  EXPECT_TRUE(s.exact());
  const Measurement t = truth_at(0.7);
  const Measurement y = s.read(0.7, t);
  EXPECT_EQ(y.p, t.p);
  EXPECT_EQ(y.v, t.v);
  EXPECT_EQ(y.R, t.R);
  EXPECT_EQ(y.omega, t.omega);
}

TEST(Sensors, DelayedSampledPositionShowsTheNewestVisibleSample) {
  // Position at 50 Hz with 40 ms delay and no noise: read(t) is the sample taken at the newest
  // t_k = k/50 with t_k + 0.04 <= t, or the first sample (t_0 = 0) before any is visible. The
  // truth's position is [t, 0, 0], so the reading's x is exactly that t_k. Read times are on a
  // 1 ms grid offset by 0.5 ms (never on a visibility boundary); the other channels are exact
  // and must follow the truth passed to read().
  SensorParams sp = exact_sensors();
  sp.position = SensorChannel{Vec3::Zero(), 50.0, 0.04, 0.0};
  SensorSuite s(sp, 1);
  EXPECT_FALSE(s.exact());
  EXPECT_TRUE(s.sampled(SensorSuite::kPosition));
  EXPECT_FALSE(s.sampled(SensorSuite::kVelocity));
  int k_next = 0;
  for (int i = 0; i < 1000; ++i) {
    const double t = 0.001 * i + 0.0005;
    while (k_next / 50.0 <= t) {
      s.sample(SensorSuite::kPosition, k_next / 50.0, truth_at(k_next / 50.0));
      ++k_next;
    }
    int j = 0;  // newest visible sample, the first one if none is
    for (int k = 0; k < k_next; ++k)
      if (k / 50.0 + 0.04 <= t) j = k;
    const Measurement tr = truth_at(t);
    const Measurement y = s.read(t, tr);
    ASSERT_EQ(y.p, Vec3(j / 50.0, 0.0, 0.0)) << "t = " << t;
    ASSERT_EQ(y.v, tr.v);
    ASSERT_EQ(y.R, tr.R);
    ASSERT_EQ(y.omega, tr.omega);
  }
}

TEST(Sensors, SampleIsVisibleExactlyAtItsDelay) {
  // On the boundary t = t_k + delay the sample k is visible; 1 us before, sample k - 1 is.
  // delay = 0.04 puts the boundary on a sampling instant (sampled first, then read, as in the
  // simulator); delay = 0.03 puts it between samples, where only the visibility rule decides.
  for (double delay : {0.04, 0.03}) {
    SensorParams sp = exact_sensors();
    sp.position = SensorChannel{Vec3::Zero(), 50.0, delay, 0.0};
    SensorSuite s(sp, 1);
    int k_next = 0;
    auto sample_until = [&](double t) {
      while (k_next / 50.0 <= t + 1e-12) {
        s.sample(SensorSuite::kPosition, k_next / 50.0, truth_at(k_next / 50.0));
        ++k_next;
      }
    };
    for (int k = 1; k < 40; ++k) {
      const double tb = k / 50.0 + delay;
      sample_until(tb - 1e-6);
      EXPECT_EQ(s.read(tb - 1e-6, truth_at(tb - 1e-6)).p.x(), (k - 1) / 50.0)
          << "delay " << delay << " k " << k;
      sample_until(tb);
      EXPECT_EQ(s.read(tb, truth_at(tb)).p.x(), k / 50.0) << "delay " << delay << " k " << k;
    }
  }
}

TEST(Sensors, VectorNoiseHasTheConfiguredStd) {
  // White Gaussian noise per axis: over N = 20000 samples SE(std) = sigma / sqrt(2N) (0.5 %),
  // SE(mean) = sigma / sqrt(N), SE(correlation between axes or channels) = 1/sqrt(N).
  SensorParams sp = exact_sensors();
  sp.position = SensorChannel{Vec3(0.01, 0.02, 0.03), 100.0, 0.0, 0.0};
  sp.velocity = SensorChannel{Vec3(0.1, 0.05, 0.2), 100.0, 0.0, 0.0};
  sp.body_rate = SensorChannel{Vec3(0.001, 0.003, 0.002), 100.0, 0.0, 0.0};
  SensorSuite s(sp, 77);
  const int n = 20000;
  const double N = n;
  std::array<std::array<std::vector<double>, 3>, 3> e;  // [channel][axis]
  for (int k = 0; k < n; ++k) {
    const double t = k / 100.0;
    const Measurement tr = truth_at(t);
    for (int c : {SensorSuite::kPosition, SensorSuite::kVelocity, SensorSuite::kBodyRate})
      s.sample(c, t, tr);
    const Measurement y = s.read(t, tr);
    const Vec3 d[3] = {y.p - tr.p, y.v - tr.v, y.omega - tr.omega};
    for (int c = 0; c < 3; ++c)
      for (int i = 0; i < 3; ++i) e[c][i].push_back(d[c][i]);
    ASSERT_EQ(y.R, tr.R);  // attitude stays exact
  }
  const Vec3 sig[3] = {sp.position.noise_std, sp.velocity.noise_std, sp.body_rate.noise_std};
  for (int c = 0; c < 3; ++c) {
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(std::sqrt(variance(e[c][i])), sig[c][i], 4.0 * sig[c][i] / std::sqrt(2 * N))
          << "channel " << c << " axis " << i;
      EXPECT_NEAR(mean(e[c][i]), 0.0, 4.0 * sig[c][i] / std::sqrt(N))
          << "channel " << c << " axis " << i;
    }
    EXPECT_NEAR(correlation(e[c][0], e[c][1]), 0.0, 4.0 / std::sqrt(N)) << "channel " << c;
  }
  EXPECT_NEAR(correlation(e[0][0], e[1][0]), 0.0, 4.0 / std::sqrt(N));  // independent streams
}

TEST(Sensors, NoiseStreamsAreDeterministicAndPerChannel) {
  // Same seed -> same noise; a channel's noise does not depend on the other channels' settings
  // (each draws from its own named stream).
  SensorParams a = exact_sensors();
  a.position = SensorChannel{Vec3::Constant(0.01), 50.0, 0.0, 0.0};
  SensorParams b = a;
  b.velocity = SensorChannel{Vec3::Constant(0.1), 50.0, 0.0, 0.0};
  SensorSuite sa(a, 5), sa2(a, 5), sb(b, 5), sc(a, 6);
  for (int k = 0; k < 100; ++k) {
    const double t = k / 50.0;
    const Measurement tr = truth_at(t);
    for (auto* s : {&sa, &sa2, &sb, &sc}) {
      s->sample(SensorSuite::kPosition, t, tr);
      s->sample(SensorSuite::kVelocity, t, tr);
    }
    const Vec3 pa = sa.read(t, tr).p;
    ASSERT_EQ(pa, sa2.read(t, tr).p);
    ASSERT_EQ(pa, sb.read(t, tr).p);
    ASSERT_NE(pa, sc.read(t, tr).p);
  }
}

TEST(Sensors, AttitudeNoiseIsABodyFrameRotation) {
  // R_meas = R exp(S(n)), n ~ N(0, diag(sigma^2)) in B. Isotropic sigma = 0.001 rad: the angle
  // of R^T R_meas is |n|, E|n|^2 = 3 sigma^2 exactly (RMS = sqrt(3) sigma), var |n|^2 =
  // 6 sigma^4, so SE(mean |n|^2) = sigma^2 sqrt(6/N). Anisotropic sigma with a tilted truth:
  // the body-frame rotation vector log(R^T R_meas) has per-axis std sigma_i (SE sigma_i /
  // sqrt(2N)); noise applied in N instead would mix the axes through R (errors of 30-60 % here).
  const int n = 20000;
  const double N = n;
  {
    const double sigma = 0.001;
    SensorParams sp = exact_sensors();
    sp.attitude = SensorChannel{Vec3::Constant(sigma), 250.0, 0.0, 0.0};
    SensorSuite s(sp, 3);
    double sum_a2 = 0;
    for (int k = 0; k < n; ++k) {
      const double t = k / 250.0;
      const Measurement tr = truth_at(t);
      s.sample(SensorSuite::kAttitude, t, tr);
      const Measurement y = s.read(t, tr);
      const double ang = Eigen::AngleAxisd(Mat3(tr.R.transpose() * y.R)).angle();
      sum_a2 += ang * ang;
      ASSERT_EQ(y.p, tr.p);
    }
    EXPECT_NEAR(sum_a2 / N, 3.0 * sigma * sigma, 4.0 * sigma * sigma * std::sqrt(6.0 / N));
  }
  {
    const Vec3 sigma(0.001, 0.002, 0.004);
    SensorParams sp = exact_sensors();
    sp.attitude = SensorChannel{sigma, 250.0, 0.0, 0.0};
    SensorSuite s(sp, 4);
    Measurement tr = truth_at(0.0);
    tr.R = rotation_from_euler_zyx(Vec3(0.9, -0.6, 2.0));
    std::array<std::vector<double>, 3> e;
    for (int k = 0; k < n; ++k) {
      s.sample(SensorSuite::kAttitude, k / 250.0, tr);
      const Vec3 r = rotation_vector(tr.R, s.read(k / 250.0, tr).R);
      for (int i = 0; i < 3; ++i) e[i].push_back(r[i]);
    }
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(std::sqrt(variance(e[i])), sigma[i], 4.0 * sigma[i] / std::sqrt(2 * N))
          << "axis " << i;
  }
}

TEST(Sensors, LowPassStepResponse) {
  // First-order low-pass on the samples, initialised with the first sample: after a step from
  // x = 0 (sample 0) to x = X (samples 1..k), y_k = X (1 - e^{-2 pi fc k / r}). The recursion
  // accumulates ~k eps |X| of round-off: 1e-13 for k <= 60.
  const double rate = 100.0, fc = 5.0;
  SensorParams sp = exact_sensors();
  sp.velocity = SensorChannel{Vec3::Zero(), rate, 0.0, fc};
  SensorSuite s(sp, 1);
  Measurement tr = truth_at(0.0);
  tr.v = Vec3::Zero();
  s.sample(SensorSuite::kVelocity, 0.0, tr);
  EXPECT_EQ(s.read(0.0, tr).v, Vec3::Zero());
  const Vec3 X(1.0, -2.0, 3.0);
  tr.v = X;
  for (int k = 1; k <= 60; ++k) {
    const double t = k / rate;
    s.sample(SensorSuite::kVelocity, t, tr);
    const Vec3 expected = X * (1.0 - std::exp(-2.0 * M_PI * fc * k / rate));
    ASSERT_LT((s.read(t, tr).v - expected).norm(), 1e-13) << "k = " << k;
  }
}

TEST(Sensors, AttitudeLowPassFollowsTheGeodesic) {
  // The attitude filter slerps a fraction a = 1 - e^{-2 pi fc / r} towards each sample: after
  // a step from I to a rotation by theta0 about a fixed axis, the remaining angle is
  // theta0 e^{-2 pi fc k / r} and the filtered rotation stays on that axis. slerp's
  // trigonometry costs ~1e-15 per step: bound 1e-12.
  const double rate = 250.0, fc = 10.0, theta0 = 0.5;
  SensorParams sp = exact_sensors();
  sp.attitude = SensorChannel{Vec3::Zero(), rate, 0.0, fc};
  SensorSuite s(sp, 1);
  Measurement tr = truth_at(0.0);
  tr.R = Mat3::Identity();
  s.sample(SensorSuite::kAttitude, 0.0, tr);
  const Vec3 axis = Vec3(1.0, 2.0, -2.0).normalized();
  tr.R = Eigen::AngleAxisd(theta0, axis).toRotationMatrix();
  for (int k = 1; k <= 50; ++k) {
    const double t = k / rate;
    s.sample(SensorSuite::kAttitude, t, tr);
    const Vec3 remaining = rotation_vector(s.read(t, tr).R, tr.R);
    const Vec3 expected = theta0 * std::exp(-2.0 * M_PI * fc * k / rate) * axis;
    ASSERT_LT((remaining - expected).norm(), 1e-12) << "k = " << k;
  }
}

TEST(WindJmavsim, StationaryStartDrawsFromTheRecurrencesOwnStationaryLaw) {
  // a = 1 - Delta/tau, std = Delta sigma / sqrt(1 - a^2) = 0.380 m/s for sigma = 6 (notes: 0.38),
  // and one shared normal: axes 1 and 2 perfectly correlated. 4 standard errors over M seeds.
  WindParams p;
  p.select(WindParams::Model::kJmavsim);
  p.ou().stationary_start = true;
  const double a = 1.0 - p.step / p.ou().time_constant;
  const double expect = p.step * p.ou().sigma[0] / std::sqrt(1.0 - a * a);
  const int M = 20000;
  double s1 = 0, s11 = 0, s12 = 0, s22 = 0;
  for (int k = 0; k < M; ++k) {
    const WindProcess w(p, 1000 + k);
    const double x = w.current()[0] - p.mean[0], y = w.current()[1] - p.mean[1];
    s1 += x;
    s11 += x * x;
    s22 += y * y;
    s12 += x * y;
  }
  const double sd = std::sqrt(s11 / M);
  EXPECT_NEAR(sd, expect, 4.0 * expect / std::sqrt(2.0 * M));
  EXPECT_NEAR(s1 / M, 0.0, 4.0 * expect / std::sqrt(M));
  EXPECT_NEAR(s12 / std::sqrt(s11 * s22), 1.0, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Deterministic profiles on the wind grid.

TEST(WindGust, AStepOnsetOnTheGridStartsAtThatStep) {
  // The step gust is on from the first grid time k Delta at or after the onset. For an onset on
  // the grid, k0 Delta may round a few ulps below the decimal onset (3 x 0.3 = 0.8999999999999999
  // < 0.9): it must still start at k0, not one step late. An onset between two grid times starts
  // at the next one.
  int rounded_below = 0;
  for (const double step : {0.3, 0.7, 0.1, 0.004, 0.006, 0.009, 0.03}) {
    for (int k0 = 1; k0 <= 200; ++k0) {
      char text[32];
      std::snprintf(text, sizeof text, "%.12g", k0 * step);  // the onset as a config spells it
      for (const bool between : {false, true}) {
        WindParams p;
        p.select(WindParams::Model::kGust);
        p.step = step;
        p.mean = Vec3(0.0, -1.0, 0.0);
        p.gust().shape = GustParams::Shape::kStep;
        p.gust().amplitude = Vec3(2.0, 0.0, 0.0);
        p.gust().onset = std::strtod(text, nullptr) + (between ? 0.5 * step : 0.0);
        rounded_below += !between && static_cast<double>(k0) * step < p.gust().onset;
        WindProcess w(p, 1);
        const long first = between ? k0 + 1 : k0;
        for (long k = 0; k <= first; ++k) {
          ASSERT_EQ(w.current().x(), k < first ? 0.0 : 2.0)
              << "step " << step << ", onset " << p.gust().onset << ", k " << k;
          w.step();
        }
      }
    }
  }
  EXPECT_GT(rounded_below, 0);  // the cases that started one step late before
}

TEST(WindGust, LengthUsesTheGustsOwnAirspeed) {
  // d = length / V with V = wind.gust.airspeed, else max(|W|, wind.gust.airspeed_floor).
  GustParams g;
  g.length = 30.0;
  EXPECT_EQ(resolved_duration(g, Vec3(0.0, -15.0, 0.0)), 2.0);
  EXPECT_EQ(resolved_duration(g, Vec3::Zero()), 30.0);  // floor 1 m/s
  g.airspeed_floor = 3.0;
  EXPECT_EQ(resolved_duration(g, Vec3::Zero()), 10.0);
  g.airspeed = 10.0;
  EXPECT_EQ(resolved_duration(g, Vec3(0.0, -15.0, 0.0)), 3.0);
  g.length.reset();
  EXPECT_EQ(resolved_duration(g, Vec3(0.0, -15.0, 0.0)), g.duration);
}

TEST(Wind, EveryModelMakesItsProcessAndOnlyTheSteadyOnesStandStill) {
  // Every option of wind.model builds the process of its alternative; none and constant do not
  // change in time, the others do (the simulator stops at their steps).
  for (const auto& o : kWindModels.options) {
    SCOPED_TRACE(o.name);
    WindParams p;
    p.select(o.tag);
    if (o.tag == WindParams::Model::kCsv)
      p.csv().series = {{0.0, 1.0}, {Vec3::Zero(), Vec3::Ones()}};
    WindProcess w(p, 1);
    const bool steady = o.tag == WindParams::Model::kNone || o.tag == WindParams::Model::kConstant;
    EXPECT_EQ(w.is_stochastic(), !steady);
    EXPECT_EQ(w.step_size(), p.step);
    EXPECT_EQ(w.turbulence() != nullptr,
              o.tag == WindParams::Model::kDryden || o.tag == WindParams::Model::kVonKarman);
    EXPECT_EQ(w.current(), o.tag == WindParams::Model::kNone ? Vec3(Vec3::Zero()) : p.mean);
  }
}
