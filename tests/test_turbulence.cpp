// Dryden and von Karman turbulence, discrete gusts, sinusoids, the CSV wind loader and the
// optional aerodynamic forces.
//
// Statistical tolerances: as in test_wind.cpp, every statistical check compares an estimate
// with its exact expectation under the discretised model and allows 4 standard errors (SE),
// either derived (independent draws) or measured as the spread across independent segments
// divided by sqrt(M). One such check fails with probability ~6e-5 for a correct implementation;
// the seeds are fixed, so the outcome is deterministic. The errors they catch — noise not scaled
// with the step (RotorPy: std 0.015 instead of 1 at 2 ms), a wrong time scale, a wrong filter
// numerator — are tens to thousands of SE.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "dobibs/core/gust.hpp"
#include "dobibs/core/plant.hpp"
#include "dobibs/core/turbulence.hpp"
#include "dobibs/core/wind.hpp"
#include "dobibs/io/wind_csv.hpp"
#include "dobibs/sim/simulator.hpp"
#include "dobibs/sim/verify.hpp"

using namespace dobibs;

namespace {

constexpr TurbulenceForm kForms[2] = {TurbulenceForm::kDryden, TurbulenceForm::kVonKarman};
const char* form_name(TurbulenceForm f) {
  return f == TurbulenceForm::kDryden ? "dryden" : "von_karman";
}

/// Mean and standard error of the mean of per-segment estimates.
struct MeanSe {
  double mean, se;
};
MeanSe mean_se(const std::vector<double>& x) {
  double m = 0;
  for (double v : x) m += v;
  m /= static_cast<double>(x.size());
  double s = 0;
  for (double v : x) s += (v - m) * (v - m);
  s /= static_cast<double>(x.size() - 1);
  return {m, std::sqrt(s / static_cast<double>(x.size()))};
}

/// N consecutive outputs of a filter started in its stationary law.
std::vector<double> stationary_segment(TurbulenceForm form, bool lon, double T, double sigma,
                                       double step, std::uint64_t seed, int N) {
  ShapingFilter f(turbulence_shape(form, lon), T, sigma, step);
  RandomStream rng(seed);
  f.draw_stationary(rng);
  std::vector<double> x(static_cast<size_t>(N));
  for (auto& v : x) {
    v = f.output();
    f.step(rng);
  }
  return x;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The ziggurat normals that drive the filters.

TEST(Turbulence, ZigguratNormalsAreStandardNormal) {
  // N = 2e6 draws: SE(mean) = 1/sqrt(N), SE(var) = sqrt(2/N), SE(4th moment) = sqrt(96/N),
  // SE(lag-1 correlation) = 1/sqrt(N); tail probabilities P(|z| > q) for q = 1, 2, 3, 3.4426
  // (the base layer's R), 4 with SE sqrt(p (1 - p) / N). A wrong layer table or tail shows as a
  // wrong variance, 4th moment or tail mass (the tail beyond R is 5.8e-4, ~10 SE of its own).
  RandomStream r(99);
  const int n = 2000000;
  const double N = n;
  double m = 0, m2 = 0, m4 = 0, c1 = 0, prev = 0;
  const double q[5] = {1.0, 2.0, 3.0, 3.442619855899, 4.0};
  double tail[5] = {0, 0, 0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const double z = ziggurat_normal(r);
    m += z, m2 += z * z, m4 += z * z * z * z;
    if (i) c1 += z * prev;
    prev = z;
    for (int j = 0; j < 5; ++j) tail[j] += std::abs(z) > q[j];
  }
  m /= N, m2 /= N, m4 /= N, c1 /= N - 1;
  EXPECT_NEAR(m, 0.0, 4.0 / std::sqrt(N));
  EXPECT_NEAR(m2, 1.0, 4.0 * std::sqrt(2.0 / N));
  EXPECT_NEAR(m4, 3.0, 4.0 * std::sqrt(96.0 / N));
  EXPECT_NEAR(c1, 0.0, 4.0 / std::sqrt(N));
  for (int j = 0; j < 5; ++j) {
    const double p = std::erfc(q[j] / std::sqrt(2.0));
    EXPECT_NEAR(tail[j] / N, p, 4.0 * std::sqrt(p * (1 - p) / N)) << "q = " << q[j];
  }
}

// ---------------------------------------------------------------------------------------------
// Intensities, scale lengths, analytic spectra.

TEST(Turbulence, LowAltitudeScalesFollowMilF8785C) {
  // h = 10 ft (the floor): base = 0.177 + 0.00823 = 0.18523; L_w = 10 ft = 3.048 m,
  // L_u = 10 / 0.18523^1.2 ft = 75.64 ft = 23.05 m; sigma_w = 0.1 W20 with W20 = 15 kt =
  // 7.7167 m/s -> 0.77167 m/s; sigma_u = 0.77167 / 0.18523^0.4 = 0.77167 / 0.50942 = 1.5148 m/s.
  // Moderate and severe scale sigma by 2 and 3. Below 10 ft the model is held at 10 ft.
  const auto s = low_altitude_scales(1.0, TurbulenceParams::Severity::kLight);
  EXPECT_NEAR(s.length[2], 3.048, 1e-12);
  EXPECT_NEAR(s.length[0], 10.0 / std::pow(0.18523, 1.2) * 0.3048, 1e-9);
  EXPECT_NEAR(s.length[0], 23.05, 0.01);
  EXPECT_EQ(s.length[0], s.length[1]);
  EXPECT_NEAR(s.sigma[2], 0.771667, 1e-6);
  EXPECT_NEAR(s.sigma[0], 1.5148, 1e-4);
  const auto mod = low_altitude_scales(3.048, TurbulenceParams::Severity::kModerate);
  const auto sev = low_altitude_scales(3.048, TurbulenceParams::Severity::kSevere);
  EXPECT_NEAR(mod.sigma[0], 2.0 * s.sigma[0], 1e-12);
  EXPECT_NEAR(sev.sigma[2], 3.0 * s.sigma[2], 1e-12);
  // h = 500 ft: L_w = 152.4 m, L_u = 500 / (0.177 + 0.4115)^1.2 ft.
  const auto h500 = low_altitude_scales(152.4, TurbulenceParams::Severity::kLight);
  EXPECT_NEAR(h500.length[2], 152.4, 1e-9);
  EXPECT_NEAR(h500.length[0], 500.0 / std::pow(0.5885, 1.2) * 0.3048, 1e-9);
  // Airspeed: given, else |W| floored.
  TurbulenceParams p;
  EXPECT_EQ(turbulence_airspeed(p, Vec3(0.0, -15.0, 0.0)), 15.0);
  EXPECT_EQ(turbulence_airspeed(p, Vec3::Zero()), 1.0);
  p.airspeed = 7.0;
  EXPECT_EQ(turbulence_airspeed(p, Vec3(0.0, -15.0, 0.0)), 7.0);
}

TEST(Turbulence, FilterSpectrumIsDrydensExactlyAndApproximatesVonKarman) {
  // The normalised filter's PSD |H(i omega)|^2 / pi equals Dryden's rational spectrum to
  // round-off. For von Karman the rational approximation (normalised to variance sigma^2, a
  // 1.6 % (u) / 1.9 % (v) gain on std) stays within 7 % of the exact spectrum for
  // omega L / V <= 10 (the worst is where the approximation's faster high-frequency roll-off
  // starts) and within 5.5 % for omega L / V <= 1 (measured: 4.8 % u, 4.9 % v, mostly the
  // normalisation's 3-4 % level gain).
  const double sigma = 1.3, L = 20.0, V = 10.0, T = L / V;
  for (auto form : kForms)
    for (bool lon : {true, false}) {
      const ShapingFilter f(turbulence_shape(form, lon), T, sigma, 0.01);
      double worst10 = 0, worst1 = 0;
      for (double x = 1e-3; x <= 10.0; x *= 1.05) {
        const double omega = x / T;
        const double rel = f.psd(omega) / turbulence_psd(form, lon, sigma, L, V, omega) - 1.0;
        if (form == TurbulenceForm::kDryden) {
          ASSERT_NEAR(rel, 0.0, 1e-10) << x;
        }
        worst10 = std::max(worst10, std::abs(rel));
        if (x <= 1.0) worst1 = std::max(worst1, std::abs(rel));
      }
      if (form == TurbulenceForm::kVonKarman) {
        EXPECT_LT(worst10, 0.07) << (lon ? "u" : "v");
        EXPECT_LT(worst1, 0.055) << (lon ? "u" : "v");
      }
      // Variance: int_0^inf Phi = sigma^2 (trapezoid on a log grid, relative error ~1e-4).
      double var = 0, prev_w = 0, prev_p = f.psd(0.0);
      for (double w = 1e-4 / T; w < 1e5 / T; w *= 1.001) {
        const double p = f.psd(w);
        var += 0.5 * (p + prev_p) * (w - prev_w);
        prev_w = w, prev_p = p;
      }
      EXPECT_NEAR(var, sigma * sigma, 2e-3 * sigma * sigma)
          << form_name(form) << (lon ? " u" : " v");
      EXPECT_NEAR(f.autocovariance(0.0), sigma * sigma, 1e-12) << form_name(form);
    }
}

TEST(Turbulence, DrydenLongitudinalAutocovarianceIsExponential) {
  // Dryden u is first order: r(tau) = sigma^2 e^{-tau V / L}; v, w: sigma^2 (1 - x/2) e^{-x},
  // x = tau V / L (MIL-F-8785C correlation functions).
  const double sigma = 2.0, T = 1.7;
  const ShapingFilter u(turbulence_shape(TurbulenceForm::kDryden, true), T, sigma, 0.01);
  const ShapingFilter v(turbulence_shape(TurbulenceForm::kDryden, false), T, sigma, 0.01);
  for (double tau : {0.0, 0.3, 1.0, 2.5, 6.0}) {
    const double x = tau / T;
    EXPECT_NEAR(u.autocovariance(tau), sigma * sigma * std::exp(-x), 1e-11) << tau;
    EXPECT_NEAR(v.autocovariance(tau), sigma * sigma * (1.0 - x / 2.0) * std::exp(-x), 1e-11)
        << tau;
  }
}

// ---------------------------------------------------------------------------------------------
// Sampled statistics.

TEST(Turbulence, StationaryStdIsSigmaAtThreeSteps) {
  // Start at x = 0, run 15 time scales (the slowest transient, (1 + t/T) e^{-t/T} for the double
  // pole, is 1.6e-6 of the variance by then) and keep the last value: M independent draws from
  // the law the recursion converges to. SE(std) = sigma / sqrt(2 M) = 1.1 % for M = 4000. A filter
  // driven without the 1/sqrt(Delta) scaling is off by a factor ~sqrt(Delta) (a factor 20 at
  // 2 ms); a step-dependent Q by much more than 4 SE.
  const double sigma = 1.0, T = 0.5;
  const int M = 4000;
  for (auto form : kForms)
    for (bool lon : {true, false})
      for (double step : {0.002, 0.02, 0.1}) {
        const long n = std::lround(15.0 * T / step);
        double s2 = 0;
        for (int m = 0; m < M; ++m) {
          ShapingFilter f(turbulence_shape(form, lon), T, sigma, step);
          RandomStream rng(derive_seed(7, static_cast<std::uint64_t>(m)));
          for (long k = 0; k < n; ++k) f.step(rng);
          s2 += f.output() * f.output();
        }
        const double sd = std::sqrt(s2 / M);  // known zero mean
        EXPECT_NEAR(sd, sigma, 4.0 * sigma / std::sqrt(2.0 * M))
            << form_name(form) << (lon ? " u" : " v") << " step " << step;
      }
}

TEST(Turbulence, EveryAcceptedTimeScaleGivesTheStationaryLawAfterOneStep) {
  // The accepted keys give T = L / V in [1e-6, 1e6] s (turbulence.scale_length in [1e-3, 1e5] m,
  // airspeed in [0.1, 1000] m/s) and a step Delta in [1e-6 s, T] (wind.step and its check
  // against L/V). At the corners of that range the filter in seconds had companion coefficients
  // T^-n .. T^-1 and its Lyapunov solve failed (NaN wind at T = 1e6 s for Dryden v, w; at T <=
  // 1e-3 s with Delta = 1e-6 s and T >= 1e4 s for von Karman). For each corner: M = 20000
  // filters drawn from the stationary law and stepped once must still be stationary, with
  // var(y1) = sigma^2 (SE sigma^2 sqrt(2 / M)) and cov(y0, y1) = r(Delta) (SE <= sigma^2 sqrt(2
  // / M), since |y0 y1| has variance at most 2 sigma^4 for jointly normal y0, y1).
  const double sigma = 1.5;
  const int M = 20000;
  for (auto form : kForms)
    for (bool lon : {true, false})
      for (const auto& [T, step] : {std::pair{1e-6, 1e-6},
                                    {1e-3, 1e-6},
                                    {1e-3, 1e-3},
                                    {1e4, 1e-6},
                                    {1e6, 1e-6},
                                    {1e6, 1.0},
                                    {1e6, 100.0}}) {
        const std::string what = std::string(form_name(form)) + (lon ? " u" : " v") +
                                 " T=" + std::to_string(T) + " step=" + std::to_string(step);
        ShapingFilter proto(turbulence_shape(form, lon), T, sigma, step);
        ASSERT_NEAR(proto.autocovariance(0.0), sigma * sigma, 1e-9 * sigma * sigma) << what;
        const double r1 = proto.autocovariance(step);
        ASSERT_TRUE(std::isfinite(r1) && std::isfinite(proto.psd(1.0 / T))) << what;
        double s11 = 0, s01 = 0;
        for (int m = 0; m < M; ++m) {
          ShapingFilter f = proto;
          RandomStream rng(derive_seed(41, static_cast<std::uint64_t>(m)));
          f.draw_stationary(rng);
          const double y0 = f.output();
          f.step(rng);
          const double y1 = f.output();
          ASSERT_TRUE(std::isfinite(y1)) << what;
          s11 += y1 * y1;
          s01 += y0 * y1;
        }
        const double se = 4.0 * sigma * sigma * std::sqrt(2.0 / M);
        EXPECT_NEAR(s11 / M, sigma * sigma, se) << what;
        EXPECT_NEAR(s01 / M, r1, se) << what;
      }
}

TEST(Turbulence, WindIsFiniteAtTheCornersOfTheKeysRanges) {
  // Through WindProcess with the keys a user writes: the scale lengths and airspeed at their
  // limits, the step at its smallest and at the longest the check accepts (L / V).
  for (auto model : {WindParams::Model::kDryden, WindParams::Model::kVonKarman})
    for (double L : {1e-3, 1.0, 1e5})
      for (double V : {0.1, 1000.0})
        for (double step : {1e-6, L / V}) {
          if (step < 1e-6 || step > 100.0) continue;
          WindParams p;
          p.select(model);
          p.step = step;
          p.turbulence().stationary_start = true;
          p.turbulence().turbulence.scale_length = Vec3(L, L, L);
          p.turbulence().turbulence.airspeed = V;
          WindProcess w(p, 5);
          for (int k = 0; k < 50; ++k) {
            ASSERT_TRUE(w.current().allFinite())
                << (model == WindParams::Model::kDryden ? "dryden" : "von_karman") << " L=" << L
                << " V=" << V << " step=" << step << " k=" << k;
            w.step();
          }
        }
}

TEST(Turbulence, StationaryStartDrawsTheStationaryLaw) {
  // x(0) ~ N(0, P_inf): over M = 20000 seeds SE(std) = sigma / sqrt(2M) (0.5 %), through
  // WindProcess (wind axes rotate u onto the mean wind's direction: W = (0, -15, 0) puts u on
  // -n2, v on n3 x u = +n1, w on n3).
  WindParams p;
  p.select(WindParams::Model::kDryden);
  p.turbulence().stationary_start = true;
  p.turbulence().turbulence.sigma = Vec3(1.0, 2.0, 0.5);
  const int M = 20000;
  Vec3 s2 = Vec3::Zero();
  for (int m = 0; m < M; ++m) {
    const WindProcess w(p, derive_seed(3, static_cast<std::uint64_t>(m)));
    const Vec3 d = w.current() - p.mean;
    s2 += d.cwiseProduct(d);
  }
  const Vec3 sd = (s2 / M).cwiseSqrt();
  // N axes: north = v (2.0), east = u (1.0), down = w (0.5).
  const Vec3 expect(2.0, 1.0, 0.5);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(sd[i], expect[i], 4.0 * expect[i] / std::sqrt(2.0 * M)) << i;
}

TEST(Turbulence, SampleAutocorrelationMatchesTheModel) {
  // M = 200 independent stationary segments of N = 5000 samples at Delta = 0.01 s (50 s = 25 T).
  // Per segment the zero-mean estimator c_k = (1/N) sum x_n x_{n+k} has expectation
  // (1 - k/N) r(k Delta) exactly; the SE is the spread of c_k across segments / sqrt(M).
  const double sigma = 1.0, T = 2.0, step = 0.01;
  const int M = 200, N = 5000;
  const std::vector<int> lags = {1, 10, 50, 100, 200, 400};
  for (auto form : kForms)
    for (bool lon : {true, false}) {
      std::vector<std::vector<double>> c(lags.size());
      for (int m = 0; m < M; ++m) {
        const std::vector<double> x = stationary_segment(
            form, lon, T, sigma, step, derive_seed(11, static_cast<std::uint64_t>(m)), N);
        for (size_t j = 0; j < lags.size(); ++j) {
          double s = 0;
          for (int n = 0; n + lags[j] < N; ++n)
            s += x[static_cast<size_t>(n)] * x[static_cast<size_t>(n + lags[j])];
          c[j].push_back(s / N);
        }
      }
      const ShapingFilter f(turbulence_shape(form, lon), T, sigma, step);
      for (size_t j = 0; j < lags.size(); ++j) {
        const MeanSe e = mean_se(c[j]);
        const double k = lags[j];
        const double expect = (1.0 - k / N) * f.autocovariance(k * step);
        EXPECT_NEAR(e.mean, expect, 4.0 * e.se)
            << form_name(form) << (lon ? " u" : " v") << " lag " << k;
      }
    }
}

TEST(Turbulence, SamplePsdMatchesTheSpectrumAtTwoSteps) {
  // Periodogram I(f_j) = (Delta / N) |sum_n x_n e^{-2 pi i j n / N}|^2 of M independent
  // stationary segments, averaged over bands of B = 16 Fourier frequencies. Its expectation for a
  // stationary series is exact: E I(f) = Delta [r_0 + 2 sum_{k<N} (1 - k/N) r_k cos(2 pi f k
  // Delta)] with r_k = r(k Delta) of the continuous process (the discretisation is exact); the SE
  // is the spread across segments / sqrt(M) (~1/sqrt(M B) = 1.8 % of the level). Separately, the
  // sampled process's spectrum S_d(f) = Delta [r_0 + 2 sum_{k>0} r_k cos(2 pi f k Delta)] (40 time
  // scales of lags: the tail is e^-40) is compared with the analytic spectrum as a two-sided
  // density in Hz, Phi(2 pi f) pi, at band frequencies <= f_s / 11: they differ by aliasing only,
  // ~2 (f/f_s)^2 zeta(2) <= 2.7 % for the omega^-2 tails: within 5 %. (The finite periodogram's
  // own leakage, 10-12 % on Dryden u's tail at 5 ms, is in the exact expectation above.)
  const double sigma = 1.0, T = 1.0;
  const int M = 200, N = 2048, B = 16;
  for (auto form : kForms)
    for (bool lon : {true, false})
      for (double step : {0.005, 0.02}) {
        const ShapingFilter ref(turbulence_shape(form, lon), T, sigma, step);
        const int K = std::max(N, static_cast<int>(40.0 * T / step));
        std::vector<double> r(static_cast<size_t>(K));
        for (int k = 0; k < K; ++k) r[static_cast<size_t>(k)] = ref.autocovariance(k * step);
        // Bands starting at bins j0 (f = j0 / (N Delta)).
        const std::vector<int> starts = {1, 17, 49, 97, 161};
        std::vector<std::vector<double>> band(starts.size());
        for (int m = 0; m < M; ++m) {
          const std::vector<double> x = stationary_segment(
              form, lon, T, sigma, step,
              derive_seed(static_cast<std::uint64_t>(step * 1e4), static_cast<std::uint64_t>(m)),
              N);
          for (size_t b = 0; b < starts.size(); ++b) {
            double acc = 0;
            for (int j = starts[b]; j < starts[b] + B; ++j) {
              std::complex<double> s = 0, z = 1;
              const std::complex<double> dz = std::polar(1.0, -2.0 * M_PI * j / N);
              for (int n = 0; n < N; ++n, z *= dz) s += x[static_cast<size_t>(n)] * z;
              acc += step / N * std::norm(s);
            }
            band[b].push_back(acc / B);
          }
        }
        for (size_t b = 0; b < starts.size(); ++b) {
          double expect = 0, sampled = 0, analytic = 0;
          for (int j = starts[b]; j < starts[b] + B; ++j) {
            const double fj = j / (N * step);
            double e = r[0], sd = r[0];
            for (int k = 1; k < K; ++k) {
              const double ck =
                  2.0 * r[static_cast<size_t>(k)] * std::cos(2 * M_PI * fj * k * step);
              if (k < N) e += (1.0 - static_cast<double>(k) / N) * ck;
              sd += ck;
            }
            expect += step * e / B;
            sampled += step * sd / B;
            analytic +=
                ref.psd(2 * M_PI * fj) * M_PI / B;  // one-sided per rad/s -> two-sided per Hz
          }
          const MeanSe e = mean_se(band[b]);
          EXPECT_NEAR(e.mean, expect, 4.0 * e.se) << form_name(form) << (lon ? " u" : " v")
                                                  << " step " << step << " band " << starts[b];
          EXPECT_NEAR(sampled / analytic, 1.0, 0.05) << form_name(form) << (lon ? " u" : " v")
                                                     << " step " << step << " band " << starts[b];
        }
      }
}

TEST(Turbulence, SameSeedSameSequence) {
  for (auto model : {WindParams::Model::kDryden, WindParams::Model::kVonKarman}) {
    WindParams p;
    p.select(model);
    p.turbulence().stationary_start = true;
    WindProcess a(p, 5), b(p, 5), c(p, 6);
    EXPECT_TRUE(a.is_stochastic());
    int differ = 0;
    for (int k = 0; k < 500; ++k) {
      a.step(), b.step(), c.step();
      ASSERT_EQ(a.current(), b.current());
      differ += a.current()[0] != c.current()[0];
    }
    EXPECT_EQ(differ, 500);
  }
}

// ---------------------------------------------------------------------------------------------
// Deterministic profiles.

TEST(Gust, OneMinusCosineEqualsTheClosedFormAtTheStepTimes) {
  // W + A (1 - cos(2 pi (t - t0) / d)) / 2 on [t0, t0 + d], repeated every P; W elsewhere.
  // Round-off of k Delta and of the cosine: 1e-12.
  WindParams p;
  p.select(WindParams::Model::kGust);
  p.step = 0.01;
  p.gust().amplitude = Vec3(1.0, -4.0, 0.5);
  p.gust().onset = 1.0;
  p.gust().duration = 2.0;
  p.gust().period = 5.0;
  WindProcess w(p, 1);
  EXPECT_TRUE(w.is_stochastic());
  double peak = 0;
  for (int k = 0; k <= 1500; ++k) {
    const double t = k * 0.01;
    double x = std::fmod(t - 1.0, 5.0);
    const double frac = (t < 1.0 || x > 2.0) ? 0.0 : 0.5 * (1.0 - std::cos(M_PI * x));
    const Vec3 expect = p.mean + frac * p.gust().amplitude;
    ASSERT_LT((w.current() - expect).norm(), 1e-12) << "t = " << t;
    peak = std::max(peak, -(w.current()[1] - p.mean[1]));
    w.step();
  }
  EXPECT_NEAR(peak, 4.0, 1e-12);  // reached at t0 + d/2 = 2, 7, 12 s (on the grid)
  // Length instead of duration: d = length / V, V = |W| = 15 m/s.
  p.gust().length = 30.0;
  p.gust().period = 0.0;
  WindProcess g(p, 1);
  while (g.time() < 1.999) g.step();
  EXPECT_NEAR(g.current()[1] - p.mean[1], -4.0 * 0.5 * (1 - std::cos(2 * M_PI * 1.0 / 2.0)), 1e-12);
}

TEST(Gust, StepRampAndSinusoid) {
  GustParams g;
  g.amplitude = Vec3(2.0, 0.0, 0.0);
  g.onset = 1.0;
  g.shape = GustParams::Shape::kStep;
  EXPECT_EQ(gust_velocity(g, 2.0, 0.999), Vec3::Zero());
  EXPECT_EQ(gust_velocity(g, 2.0, 1.0), g.amplitude);
  g.shape = GustParams::Shape::kRamp;
  EXPECT_EQ(gust_velocity(g, 2.0, 0.5), Vec3::Zero());
  EXPECT_NEAR(gust_velocity(g, 2.0, 1.5).x(), 0.5, 1e-15);
  EXPECT_EQ(gust_velocity(g, 2.0, 3.5), g.amplitude);
  SinusoidParams s;
  s.amplitude = Vec3(1.0, 2.0, 0.0);
  s.frequency = 0.25;
  s.phase = Vec3(0.0, M_PI / 2, 0.0);
  EXPECT_NEAR(sinusoid_velocity(s, 1.0).x(), 1.0, 1e-15);
  EXPECT_NEAR(sinusoid_velocity(s, 1.0).y(), 0.0, 1e-15);
  EXPECT_NEAR(sinusoid_velocity(s, 0.0).y(), 2.0, 1e-15);
}

TEST(Gust, TraceWindIsTheClosedFormAtTheSamplePoints) {
  // Through the simulator: a 1-cosine gust on a 10 ms wind step, output at 100 Hz: each trace
  // sample at t = k / 100 shows W + A (1 - cos(2 pi (t - t0) / d)) / 2 (the wind is held on
  // [k Delta, (k+1) Delta) and the samples fall on the steps). Sample times and k Delta differ by
  // round-off only: 1e-9.
  Scenario s = verification_scenario();
  s.trajectory = HoverParams{Vec3(0.0, 0.0, -1.0)};
  s.initial.position = Vec3(0.0, 0.0, -1.0);
  s.duration = 4.0;
  s.metrics.window_start = 1.0;
  s.wind.select(WindParams::Model::kGust);
  s.wind.mean = Vec3(0.0, -3.0, 0.0);
  s.wind.step = 0.01;
  s.wind.gust().amplitude = Vec3(0.0, -2.0, 0.0);
  s.wind.gust().onset = 1.0;
  s.wind.gust().duration = 1.5;
  s.output.rate = 100.0;
  struct Sink final : SampleSink {
    std::vector<std::pair<double, Vec3>> w;
    void on_sample(const TraceSample& x) override { w.emplace_back(x.t, x.wind); }
  } sink;
  const auto r = simulate(s, &sink);
  ASSERT_TRUE(r.ok()) << r.reason;
  ASSERT_GT(sink.w.size(), 390u);
  int inside = 0;
  for (const auto& [t, w] : sink.w) {
    const double expect = -3.0 - 2.0 * one_minus_cosine(t, 1.0, 1.5);
    ASSERT_NEAR(w.y(), expect, 1e-9) << "t = " << t;
    inside += t > 1.0 && t < 2.5;
  }
  EXPECT_GT(inside, 140);
}

// ---------------------------------------------------------------------------------------------
// CSV wind.

TEST(WindCsv, InterpolatesAndHoldsTheEnds) {
  const WindSeries s =
      parse_wind_csv("# measured\nt, wn, we, wd\n0, 1, 2, 3\n2, 3, 2, -1\n\n3,3,0,0\n", "x.csv");
  ASSERT_EQ(s.t.size(), 3u);
  EXPECT_EQ(interpolate(s, -1.0), Vec3(1, 2, 3));
  EXPECT_EQ(interpolate(s, 0.5), Vec3(1.5, 2, 2));
  EXPECT_EQ(interpolate(s, 2.0), Vec3(3, 2, -1));
  EXPECT_EQ(interpolate(s, 2.5), Vec3(3, 1, -0.5));
  EXPECT_EQ(interpolate(s, 9.0), Vec3(3, 0, 0));
  // Through WindProcess: W + series(k Delta).
  WindParams p;
  p.select(WindParams::Model::kCsv);
  p.mean = Vec3(0.0, 10.0, 0.0);
  p.step = 0.25;
  p.csv().series = s;
  WindProcess w(p, 1);
  EXPECT_EQ(w.current(), Vec3(1, 12, 3));
  w.step(), w.step();
  EXPECT_EQ(w.current(), Vec3(1.5, 12, 2));
}

TEST(WindCsv, StrictErrorsNameFileLineColumnAndExpectation) {
  auto message = [](const std::string& text) {
    try {
      parse_wind_csv(text, "w.csv");
    } catch (const WindCsvError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(
      message("t,wn,we\n0,1,2\n"),
      "w.csv:1:8: wind CSV: expected the header t,wn,we,wd (missing column 'wd'), got 't,wn,we'");
  EXPECT_EQ(message("t,wn,wx,wd\n"),
            "w.csv:1:6: wind CSV: expected column 3 named 'we' (header t,wn,we,wd), got 'wx'");
  EXPECT_EQ(message("t,wn,we,wd\n0,1,2,3\n1,1,2\n"),
            "w.csv:3:6: wind CSV: expected 4 columns t, wn, we, wd, got 3 columns");
  EXPECT_EQ(message("t,wn,we,wd\n0,1,2,3\n1,1,2,3\n1,0,0,0\n"),
            "w.csv:4:1: wind CSV: expected a time t greater than the previous row's 1 (strictly "
            "increasing), got '1'");
  EXPECT_EQ(message("t,wn,we,wd\n0,1,2,3\n0.5, nan,2,3\n"),
            "w.csv:3:6: wind CSV: expected a finite number in column 'wn', got 'nan'");
  EXPECT_EQ(message("t,wn,we,wd\n0,1,2,3\n0.5,1,,3\n"),
            "w.csv:3:7: wind CSV: expected a finite number in column 'we', got ''");
  EXPECT_EQ(message("t,wn,we,wd\n0,1,2,3x\n"),
            "w.csv:2:7: wind CSV: expected a finite number in column 'wd', got '3x'");
  EXPECT_EQ(message(""), "w.csv:1:1: wind CSV: expected the header t,wn,we,wd, got an empty file");
  EXPECT_EQ(message("# only a comment\n\n"),
            "w.csv:3:1: wind CSV: expected the header t,wn,we,wd, got only blank or comment lines");
  // A byte-order mark at the start is skipped; one elsewhere is shown, not printed invisibly.
  EXPECT_EQ(parse_wind_csv("\xEF\xBB\xBFt,wn,we,wd\n0,1,2,3\n", "w.csv").t.size(), 1u);
  EXPECT_EQ(message("t,wn,we,wd\n0,1,2,3\n\xEF\xBB\xBF"
                    "1,1,2,3\n"),
            "w.csv:3:1: wind CSV: expected a finite number in column 't', got '\\u{FEFF}1'");
  EXPECT_EQ(message(" \xEF\xBB\xBFt,wn,we,wd\n"),
            "w.csv:1:2: wind CSV: expected column 1 named 't' (header t,wn,we,wd), got "
            "'\\u{FEFF}t'");
  // A NUL byte would cut a field short: refused where it is.
  EXPECT_EQ(message(std::string("t,wn,we,wd\n0,1\0002,3\n", 20)),
            "w.csv:2:4: wind CSV: expected text fields separated by commas (no control "
            "characters), got the control character \\x00 (NUL)");
  EXPECT_EQ(message("t,wn,we,wd\n0,1,2,3\r\r\n"),
            "w.csv:2:8: wind CSV: expected text fields separated by commas (no control "
            "characters), got the control character \\x0d (carriage return)");
  // Values within physical bounds (an overflow of the drag or the trace otherwise).
  EXPECT_EQ(message("t,wn,we,wd\n0,1,2,3\n1,1.7e308,0,0\n"),
            "w.csv:3:3: wind CSV: expected a wind speed in [-1000, 1000] m/s in column 'wn', "
            "got '1.7e308'");
  EXPECT_EQ(message("t,wn,we,wd\n-2e9,1,2,3\n"),
            "w.csv:2:1: wind CSV: expected a time t in [-1e9, 1e9] s, got '-2e9'");
  EXPECT_EQ(message("t,wn,we,wd\n0,1,2,1e999\n"),
            "w.csv:2:7: wind CSV: expected a finite number in column 'wd', got '1e999'");
  EXPECT_EQ(message("t,wn,we,wd\n"),
            "w.csv:2:1: wind CSV: expected at least one data row after the header, got none");
}

// ---------------------------------------------------------------------------------------------
// Aerodynamic forces.

namespace {
Plant aero_plant(const AeroParams& a) {
  DisturbanceParams d;
  d.model = NoDisturbance{};
  d.aero = a;
  ActuatorParams act;
  act.model = ActuatorParams::Model::kIdeal;
  return Plant(VehicleParams{}, act, d);
}
}  // namespace

TEST(Aero, ParasiticDragActsPerBodyAxis) {
  // Level, yawed by 90 deg (b1 = east, b2 = -north), wind w = 4 m/s north, v = 0: a_B = (0, -4, 0),
  // so F_B = -(c_y 4 + k_y 16) b2 = (c_y 4 + k_y 16) north: the y coefficients act, not x.
  AeroParams a;
  a.parasitic_linear = Vec3(0.1, 0.2, 0.3);
  a.parasitic_quadratic = Vec3(0.01, 0.02, 0.03);
  const Plant p = aero_plant(a);
  const Mat3 R = rotation_from_euler_zyx(Vec3(0.0, 0.0, M_PI / 2));
  const Vec3 F = p.aero_force(R, 15.0, Vec3::Zero(), Vec3(4.0, 0.0, 0.0));
  EXPECT_NEAR(F.x(), 0.2 * 4 + 0.02 * 16, 1e-14);
  EXPECT_NEAR(F.y(), 0.0, 1e-14);
  EXPECT_NEAR(F.z(), 0.0, 1e-14);
  // Isotropic coefficients reproduce c a + k |a| a for any attitude.
  AeroParams iso;
  iso.parasitic_linear = Vec3::Constant(0.03);
  iso.parasitic_quadratic = Vec3::Constant(0.01);
  const Vec3 v(1.0, -2.0, 0.5), w(0.0, -15.0, 1.0), rel = w - v;
  const Mat3 R2 = rotation_from_euler_zyx(Vec3(0.3, -0.2, 1.1));
  EXPECT_LT(
      (aero_plant(iso).aero_force(R2, 15.0, v, w) - (0.03 * rel + 0.01 * rel.norm() * rel)).norm(),
      1e-13);
}

TEST(Aero, RotorDragIsInTheRotorPlaneAndThrustChangesAlongB3) {
  // Tilted attitude: the H-force k_h T (I - b3 b3^T) a is orthogonal to b3 with magnitude
  // k_h T |a| sin(angle(a, b3)). Level: translational lift raises thrust by k_tl |a_plane|^2
  // (force -dT n3, upwards); air coming down through the disc (a . b3 > 0, the vehicle climbing)
  // lowers it by k_z T (a . b3).
  AeroParams a;
  a.rotor_drag = 0.02;
  const Mat3 R = rotation_from_euler_zyx(Vec3(0.2, 0.1, 0.4));
  const Vec3 b3 = R.col(2), wind(3.0, -8.0, 1.0), v(0.5, 0.0, 0.0), rel = wind - v;
  const Vec3 F = aero_plant(a).aero_force(R, 16.0, v, wind);
  EXPECT_NEAR(F.dot(b3), 0.0, 1e-13);
  const double sin_angle = rel.cross(b3).norm() / rel.norm();
  EXPECT_NEAR(F.norm(), 0.02 * 16.0 * rel.norm() * sin_angle, 1e-13);
  EXPECT_GT(F.dot(rel), 0.0);  // pushed along with the air
  AeroParams lift;
  lift.translational_lift = 0.005;
  lift.axial_inflow = 0.01;
  const Vec3 Fl =
      aero_plant(lift).aero_force(Mat3::Identity(), 15.0, Vec3::Zero(), Vec3(6.0, 0.0, 2.0));
  EXPECT_NEAR(Fl.x(), 0.0, 1e-15);
  EXPECT_NEAR(Fl.z(), -(0.005 * 36.0 - 0.01 * 15.0 * 2.0), 1e-14);
}

TEST(Aero, HoverInSteadyCrosswindTiltsAsComputedByHand) {
  // Rotor drag only, wind 10 m/s east, hover (v = 0), roll phi into the wind, b3 = (0, -sin phi,
  // cos phi)... with a = (0, 10, 0): a . b3 = 10 s_b, a_plane = 10 cos(phi) (0, cos phi, sin phi)
  // for b3 = (0, -sin phi, cos phi). Balance: east: T sin phi + k_h T 10 cos^2 phi = 0 needs the
  // thrust tilted upwind (b3_y > 0, roll phi < 0): with s = sin|phi|, s = k_h w (1 - s^2), i.e.
  // 0.2 s^2 + s - 0.2 = 0 for k_h w = 0.2: s = (-1 + sqrt(1.16)) / 0.4 = 0.1925824; down:
  // T = m g / (cos phi (1 + k_h w s)) = 15.696 / (0.9812806 x 1.0385165) = 15.40218 N. Then
  // (1) the plant's v' is zero at that state (1e-12), and (2) DOB-IBS hovering in that wind
  // settles there: its tilt angle and the trace's true d_f (the H-force, k_h T a_plane) match.
  const double kh = 0.02, w = 10.0, m = 1.6, g = 9.81;
  const double s = (-1.0 + std::sqrt(1.0 + 4.0 * kh * w * kh * w)) / (2.0 * kh * w);
  EXPECT_NEAR(s, 0.1925824, 1e-7);
  const double phi = -std::asin(s);
  const double T = m * g / (std::cos(phi) * (1.0 + kh * w * s));
  EXPECT_NEAR(T, 15.40218, 1e-5);
  AeroParams a;
  a.rotor_drag = kh;
  const Plant plant = aero_plant(a);
  const Mat3 R = rotation_from_euler_zyx(Vec3(phi, 0.0, 0.0));
  std::vector<double> x(13), dx(13);
  plant.make_state(Vec3(0, 0, -1), Vec3::Zero(), R, Vec3::Zero(), {T, Vec3::Zero()}, x);
  plant.derivative(x, {T, Vec3::Zero()}, Vec3(0.0, w, 0.0), dx);
  for (int i = 3; i < 6; ++i) EXPECT_NEAR(dx[static_cast<size_t>(i)], 0.0, 1e-12) << i;

  Scenario sc = verification_scenario();
  sc.controller.select(ControllerParams::Type::kDobIBS);
  sc.trajectory = HoverParams{Vec3(0.0, 0.0, -1.0)};
  sc.initial.position = Vec3(0.0, 0.0, -1.0);
  sc.disturbance.model = NoDisturbance{};
  sc.disturbance.aero = a;
  sc.wind.select(WindParams::Model::kConstant);
  sc.wind.mean = Vec3(0.0, w, 0.0);
  sc.vehicle.mass = m;
  sc.vehicle.gravity = g;
  sc.duration = 40.0;
  sc.metrics.window_start = 35.0;
  sc.integrator.rtol = 1e-10;
  sc.integrator.atol = 1e-10;
  struct Sink final : SampleSink {
    TraceSample s;
    void on_sample(const TraceSample& x) override { s = x; }
  } last;
  const auto r = simulate(sc, &last);
  ASSERT_TRUE(r.ok()) << r.reason;
  const Mat3 Rs = Quat(last.s.q[0], last.s.q[1], last.s.q[2], last.s.q[3]).toRotationMatrix();
  const Vec3 b3 = Rs.col(2);
  // Converged to ~1e-6 after 40 s (slowest mode e^{-0.5 t}): tilt within 1e-5 rad, force 1e-5 N.
  EXPECT_NEAR(std::acos(b3.z()), std::asin(s), 1e-5);
  EXPECT_NEAR(b3.y(), s, 1e-5);
  EXPECT_NEAR(last.s.plant.thrust, T, 1e-4);
  const Vec3 a_plane = w * std::cos(phi) * Vec3(0.0, std::cos(phi), std::sin(phi));
  EXPECT_LT((last.s.plant.d_f - kh * T * a_plane).norm(), 1e-4);
}
