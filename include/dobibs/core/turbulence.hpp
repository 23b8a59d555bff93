// Dryden and von Karman turbulence (MIL-F-8785C / MIL-HDBK-1797 low-altitude forms), realised as
// linear shaping filters driven by white noise and discretised exactly (docs/disturbances.md).
#pragma once

#include <vector>

#include "dobibs/core/random.hpp"
#include "dobibs/core/scenario.hpp"

namespace dobibs {

/// Intensities sigma = (sigma_u, sigma_v, sigma_w) [m/s] and scale lengths L = (L_u, L_v, L_w) [m].
struct TurbulenceScales {
  Vec3 sigma;
  Vec3 length;
};

/// MIL-F-8785C low-altitude model (h in ft, 10 <= h <= 1000; h is clamped to that range):
///   L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2,
///   sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4,
/// W20 (wind speed at 20 ft) = 15 / 30 / 45 kt for light / moderate / severe.
TurbulenceScales low_altitude_scales(double altitude_m, TurbulenceParams::Severity severity);
/// The scales a config asks for: the low-altitude ones, overridden by sigma / scale_length.
TurbulenceScales resolve_scales(const TurbulenceParams& p);
/// The airspeed V that maps the spatial spectrum to time (frozen turbulence, Taylor): the given
/// airspeed, else max(|W|, airspeed_floor) for a vehicle that hovers in the mean wind W.
double turbulence_airspeed(const TurbulenceParams& p, const Vec3& mean);

enum class TurbulenceForm { kDryden, kVonKarman };

/// Shape G(T s) = num(T s) / den(T s), coefficients ascending in powers of (T s), T = L / V.
struct RationalShape {
  std::vector<double> num, den;
};
/// Dryden's exact rational forms; von Karman's standard rational approximations
/// (MIL-HDBK-1797, written for the MIL-F-8785C scale lengths). Longitudinal (u) or the
/// lateral/vertical form (v, w).
RationalShape turbulence_shape(TurbulenceForm form, bool longitudinal);

/// Analytic one-sided PSDs Phi(omega) [(m/s)^2 s/rad] of MIL-F-8785C, omega in rad/s,
/// with int_0^inf Phi d omega = sigma^2:
///   Dryden u: sigma^2 (2L/(pi V)) / (1 + (L omega/V)^2)
///   Dryden v,w: sigma^2 (L/(pi V)) (1 + 3 (L omega/V)^2) / (1 + (L omega/V)^2)^2
///   von Karman u: sigma^2 (2L/(pi V)) / (1 + (1.339 L omega/V)^2)^(5/6)
///   von Karman v,w: sigma^2 (L/(pi V)) (1 + 8/3 (1.339 L omega/V)^2) / (1 + (1.339 L
///   omega/V)^2)^(11/6)
double turbulence_psd(TurbulenceForm form, bool longitudinal, double sigma, double L, double V,
                      double omega);

/// A standard normal from the stream by Marsaglia & Tsang's 128-layer ziggurat (one 64-bit word
/// per draw 98.8 % of the time, no transcendental function on that path): the turbulence filters
/// draw 5 (Dryden) or 8 (von Karman) normals per step, and Box-Muller would make a step 2-3x
/// the OU step. Exactness is unaffected (the draws are N(0, 1); tests/test_turbulence.cpp).
double ziggurat_normal(RandomStream& rng);

/// y = C x with dx/dtau = A x + B n (controllable canonical form of K G(s') in the normalised
/// time tau = t / T, s' = T s), n white of unit intensity, K chosen so that the stationary
/// variance of y is exactly sigma^2. Discretised exactly on the step h = Delta / T:
/// x_{k+1} = Phi x_k + e_k, Phi = e^{A h}, e_k ~ N(0, Q), Q = int_0^h e^{A s} B B^T e^{A^T s} ds
/// (Van Loan's matrix exponential), so the samples y_k have exactly the autocovariance of the
/// continuous process at lags k Delta. In tau every matrix has O(1) entries whatever T (in
/// seconds they span T^-n .. 1 and the Lyapunov solve fails for T far from 1 s).
class ShapingFilter {
 public:
  static constexpr int kMax = 3;
  ShapingFilter(const RationalShape& shape, double T, double sigma, double step);
  double output() const {
    double y = 0.0;
    for (int i = 0; i < n_; ++i) y += c_[i] * x_[i];
    return y;
  }
  void step(RandomStream& rng) {
    double xi[kMax], x[kMax];
    for (int i = 0; i < n_; ++i) xi[i] = ziggurat_normal(rng);
    for (int i = 0; i < n_; ++i) {
      double s = 0.0;
      for (int j = 0; j < n_; ++j) s += phi_[i][j] * x_[j];
      for (int j = 0; j <= i; ++j) s += sq_[i][j] * xi[j];
      x[i] = s;
    }
    for (int i = 0; i < n_; ++i) x_[i] = x[i];
  }
  /// x ~ N(0, P_inf), the stationary law.
  void draw_stationary(RandomStream& rng);
  /// One-sided PSD of the continuous filter's output, |C (i omega - A)^-1 B|^2 / pi.
  double psd(double omega) const;
  /// Autocovariance of the output at lag tau >= 0: C e^{A tau} P_inf C^T.
  double autocovariance(double tau) const;
  int order() const { return n_; }

 private:
  int n_;
  double T_;                // the time scale [s]: the filter runs in tau = t / T
  double a_[kMax];          // companion coefficients in tau (monic denominator, ascending)
  double c_[kMax];          // output row
  double phi_[kMax][kMax];  // e^{A Delta}
  double sq_[kMax][kMax];   // lower-triangular square root of Q
  double p_[kMax][kMax];    // P_inf
  double x_[kMax] = {0.0, 0.0, 0.0};
};

/// Three independent filters (u, v, w) on the wind axes: u along the horizontal mean wind (north
/// when it is zero), v to its right (n3 x u), w down (n3).
class Turbulence {
 public:
  Turbulence(TurbulenceForm form, const TurbulenceParams& p, const Vec3& mean, double step);
  void step(RandomStream& rng) {
    for (auto& f : f_) f.step(rng);
  }
  void draw_stationary(RandomStream& rng);
  /// Turbulent velocity in N [m/s].
  Vec3 velocity() const { return axes_ * Vec3(f_[0].output(), f_[1].output(), f_[2].output()); }
  const ShapingFilter& filter(int i) const { return f_[static_cast<size_t>(i)]; }
  const Mat3& axes() const { return axes_; }

 private:
  std::vector<ShapingFilter> f_;
  Mat3 axes_;
};

}  // namespace dobibs
