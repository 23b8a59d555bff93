// The LPE-like position estimator (sitl/lpe.hpp).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstdlib>
#include <fstream>

#include "dobibs/sitl/lpe.hpp"

using namespace dobibs;
using namespace dobibs::sitl;

namespace {

constexpr int kP = LocalPositionEstimator::kP, kV = LocalPositionEstimator::kV,
              kB = LocalPositionEstimator::kB, kT = LocalPositionEstimator::kT;

/// Accelerometer reading (B) of a kinematic acceleration a_N at attitude R with LPE's g.
Vec3 specific_force(const Mat3& R, const Vec3& a_N, double g) {
  return R.transpose() * (a_N - g * kN3);
}

template <typename M>
void write_matrix(std::ofstream& out, const char* name, const M& m) {
  out << name << ' ' << m.rows() << ' ' << m.cols() << '\n';
  out.precision(17);
  for (int i = 0; i < m.rows(); ++i)
    for (int j = 0; j < m.cols(); ++j) out << m(i, j) << (j + 1 == m.cols() ? '\n' : ' ');
}

struct SteadyState {
  LpeMat P_prior;                      ///< covariance just before the GPS correction
  LpeMat P_prior_previous;             ///< the same one cycle earlier
  Eigen::Matrix<double, 10, 6> K_gps;  ///< gain of that correction
};

/// Iterate the covariance with a fixed schedule: per cycle one prediction over dt, then a GPS
/// correction (p, v), then a baro correction. The gain does not depend on the residuals.
SteadyState iterate_to_steady_state(const LpeParams& params, double dt, int cycles) {
  LocalPositionEstimator lpe(params);
  lpe.init(0.0, Vec3::Zero(), Vec3::Zero());
  SteadyState ss{};
  const Mat3 R = Mat3::Identity();
  const Vec3 a = specific_force(R, Vec3::Zero(), params.gravity);
  for (int k = 1; k <= cycles; ++k) {
    const double t = k * dt;
    lpe.predict(dt, R, a, Vec3::Zero());
    ss.P_prior_previous = ss.P_prior;
    ss.P_prior = lpe.covariance();
    lpe.correct_gps(t, {Vec3::Zero(), Vec3::Zero()}, Vec3::Zero());
    lpe.correct_baro(0.0, Vec3::Zero());
    lpe.save_history(t);
  }
  Eigen::Matrix<double, 6, 10> C = Eigen::Matrix<double, 6, 10>::Zero();
  C.block<3, 3>(0, kP).setIdentity();
  C.block<3, 3>(3, kV).setIdentity();
  ss.K_gps =
      ss.P_prior * C.transpose() * (C * ss.P_prior * C.transpose() + lpe.gps_noise()).inverse();
  return ss;
}

}  // namespace

// Writes the steady-state covariance and gain of the Phi-form iteration, and the matrices of
// the equivalent discrete Riccati equation, for tests/cli/sitl_riccati.py (scipy) to check.
// With DOBIBS_SITL_RICCATI_OUT unset it still checks that the iteration has converged.
TEST(SitlLpeRiccati, SteadyStateIterationConvergesAndIsDumped) {
  LpeParams p;
  p.covariance_phi_form = true;
  // 1000 s of 50 Hz cycles: the slowest mode (the accelerometer bias, whose Q is 1e-6) settles
  // with a time constant of ~50 s in the covariance, so the iteration is at its fixed point to
  // round-off (measured: the change per cycle falls below 1e-16 by 1000 s).
  const double dt = 0.02;
  const SteadyState a = iterate_to_steady_state(p, dt, 50000);
  // Terrain is unobserved (its variance grows); the other nine states reach a fixed point.
  const Eigen::Matrix<double, 9, 9> Pa = a.P_prior.topLeftCorner(9, 9);
  const Eigen::Matrix<double, 9, 9> Pb = a.P_prior_previous.topLeftCorner(9, 9);
  EXPECT_LT((Pa - Pb).norm(), 1e-12 * Pa.norm());
  EXPECT_EQ(a.K_gps.row(kT).norm(), 0.0);

  LpeParams euler = p;
  euler.covariance_phi_form = false;
  const SteadyState e = iterate_to_steady_state(euler, dt, 50000);

  const char* path = std::getenv("DOBIBS_SITL_RICCATI_OUT");
  if (!path) return;
  LocalPositionEstimator lpe(p);
  const LpeMat A = LocalPositionEstimator::dynamics_matrix(Mat3::Identity());
  const LpeMat Phi = LpeMat::Identity() + A * dt;
  LpeMat Qc = lpe.process_noise(LpeVec::Zero());
  Qc.block<3, 3>(kV, kV) += lpe.input_noise();
  Eigen::Matrix<double, 7, 10> H = Eigen::Matrix<double, 7, 10>::Zero();
  H.block<3, 3>(0, kP).setIdentity();
  H.block<3, 3>(3, kV).setIdentity();
  H(6, kP + 2) = -1.0;
  Eigen::Matrix<double, 7, 7> Rm = Eigen::Matrix<double, 7, 7>::Zero();
  Rm.topLeftCorner<6, 6>() = lpe.gps_noise();
  Rm(6, 6) = p.bar_z * p.bar_z;
  std::ofstream out(path);
  write_matrix(out, "Phi", Phi.topLeftCorner<9, 9>().eval());
  write_matrix(out, "Qd", (Qc * dt).topLeftCorner<9, 9>().eval());
  write_matrix(out, "H", H.leftCols<9>().eval());
  write_matrix(out, "R", Rm);
  write_matrix(out, "P_prior", a.P_prior.topLeftCorner<9, 9>().eval());
  write_matrix(out, "K_gps", a.K_gps.topRows<9>().eval());
  write_matrix(out, "P_prior_euler", e.P_prior.topLeftCorner<9, 9>().eval());
  write_matrix(out, "K_gps_euler", e.K_gps.topRows<9>().eval());
}

// The Euler covariance step is P + (A P + P A^T + B R_u B^T + Q) dt, entry by entry.
TEST(SitlLpe, EulerCovarianceStepByHand) {
  LpeParams p;
  LocalPositionEstimator lpe(p);
  lpe.init(0.0, Vec3::Zero(), Vec3(1.0, 0.0, 0.0));  // |v_xy| = 1: terrain noise 0.001 + 0.01
  const LpeMat P0 = lpe.covariance();
  const double dt = 0.01;
  lpe.predict(dt, Mat3::Identity(), specific_force(Mat3::Identity(), Vec3::Zero(), p.gravity),
              Vec3::Zero());
  const LpeMat& P = lpe.covariance();
  // P0 = diag(8, 8, 8, 0.18, 0.18, 0.18, 1e-6, 1e-6, 1e-6, 8).
  EXPECT_NEAR(P(0, 0), 8.0 + 0.01 * dt, 1e-15);                     // + pn_p^2 dt
  EXPECT_NEAR(P(0, 3), 0.18 * dt, 1e-15);                           // A_pv P_vv dt
  EXPECT_NEAR(P(3, 3), 0.18 + (0.012 * 0.012 + 0.01) * dt, 1e-15);  // (R_u + pn_v^2) dt
  EXPECT_NEAR(P(5, 5), 0.18 + (0.02 * 0.02 + 0.01) * dt, 1e-15);
  EXPECT_NEAR(P(3, 6), -1e-6 * dt, 1e-18);  // A_vb = -R
  EXPECT_NEAR(P(6, 6), 1e-6 + 1e-6 * dt, 1e-18);
  EXPECT_NEAR(P(9, 9), 8.0 + 0.011 * 0.011 * dt, 1e-15);
  EXPECT_NEAR(P(0, 6), 0.0, 1e-18);
  (void)P0;
}

// A delayed GPS correction, by hand. History saved at t = 0, 0.1, 0.2, 0.3, 0.4 with
// p = (t, 2t, -3t); at t = 0.5 the first saved state older than 0.29 s is the one of t = 0.2.
// P = diag(1, 1, 1, 1/16, 1/16, 1/16, 1e-6 x3, 8), R = diag(1, 1, 9, 1/16 x3), so the gain is
// diagonal: 0.5 (x, y), 0.1 (z), 0.5 (velocity), 0 (bias, terrain).
TEST(SitlLpe, DelayedCorrectionByHand) {
  LocalPositionEstimator lpe;
  auto state_at = [](double t) {
    LpeVec x = LpeVec::Zero();
    x.segment<3>(kP) = Vec3(t, 2 * t, -3 * t);
    return x;
  };
  lpe.init(0.0, Vec3::Zero(), Vec3::Zero());
  for (double t : {0.1, 0.2, 0.3, 0.4}) {
    lpe.set_state(state_at(t));
    lpe.save_history(t);
  }
  LpeVec x = LpeVec::Zero();
  x.segment<3>(kP) = Vec3(0.5, 1.0, -1.5);
  x.segment<3>(kV) = Vec3(1.0, 1.0, 1.0);
  lpe.set_state(x);
  LpeMat P = LpeMat::Zero();
  P.diagonal() << 1, 1, 1, 0.0625, 0.0625, 0.0625, 1e-6, 1e-6, 1e-6, 8;
  lpe.set_covariance(P);
  const LpeCorrection c =
      lpe.correct_gps(0.5, {Vec3(1.0, 2.0, -3.0), Vec3(0.1, 0.2, 0.3)}, Vec3::Zero());
  ASSERT_TRUE(c.applied);
  EXPECT_NEAR(c.delay_used, 0.3, 1e-12);
  // r = y - x(0.2) = (0.8, 1.6, -2.4, 0.1, 0.2, 0.3); dx = K r added to the current state.
  LpeVec expected = x;
  expected.head<6>() +=
      (Eigen::Matrix<double, 6, 1>() << 0.4, 0.8, -0.24, 0.05, 0.1, 0.15).finished();
  EXPECT_LT((lpe.state() - expected).norm(), 1e-12);
  // beta = sum r_i^2 / S_i = 0.32 + 1.28 + 0.576 + 0.08 + 0.32 + 0.72.
  EXPECT_NEAR(c.beta, 3.296, 1e-12);
  EXPECT_FALSE(c.chi2_flag);
  // P -= K C P: (1 - 0.5), (1 - 0.1), 0.0625 (1 - 0.5).
  EXPECT_NEAR(lpe.covariance()(0, 0), 0.5, 1e-15);
  EXPECT_NEAR(lpe.covariance()(2, 2), 0.9, 1e-15);
  EXPECT_NEAR(lpe.covariance()(4, 4), 0.03125, 1e-15);
  EXPECT_EQ(lpe.covariance()(9, 9), 8.0);
}

TEST(SitlLpe, HistoryKeepsTenStatesSavedMoreThanFiftyMsApart) {
  LocalPositionEstimator lpe;
  lpe.init(0.0, Vec3::Zero(), Vec3::Zero());
  for (int k = 1; k <= 200; ++k) lpe.save_history(0.007 * k);  // every 7 ms
  ASSERT_EQ(lpe.history().size(), 10u);
  for (std::size_t i = 0; i + 1 < lpe.history().size(); ++i)
    EXPECT_NEAR(lpe.history()[i].t - lpe.history()[i + 1].t, 0.056, 1e-9);  // first > 50 ms
  // No saved state is old enough beyond DELAY_MAX: the correction is skipped.
  LocalPositionEstimator fresh;
  fresh.init(0.0, Vec3::Zero(), Vec3::Zero());
  EXPECT_FALSE(fresh.correct_gps(0.6, {Vec3::Ones(), Vec3::Zero()}, Vec3::Zero()).applied);
}

// A velocity residual drives the bias through a velocity-bias covariance; the bias is clamped
// to +-0.1 m/s^2, and frozen while |omega| > 1 rad/s.
TEST(SitlLpe, BiasClampAndRateLock) {
  auto run = [](const Vec3& omega) {
    LocalPositionEstimator lpe;
    lpe.init(0.0, Vec3::Zero(), Vec3::Zero());
    LpeMat P = LpeMat::Identity();
    for (int i = 0; i < 3; ++i) P(kV + i, kB + i) = P(kB + i, kV + i) = 0.5;
    lpe.set_covariance(P);
    lpe.correct_gps(0.3, {Vec3::Zero(), Vec3(10.0, -10.0, 0.01)}, omega);
    return lpe.state();
  };
  const LpeVec slow = run(Vec3(0.5, 0.0, 0.0));
  EXPECT_EQ(slow(kB + 0), 0.1);  // 0.5 / (1 + 0.0625 - 0.25...) * 10 >> 0.1: clamped
  EXPECT_EQ(slow(kB + 1), -0.1);
  EXPECT_GT(std::abs(slow(kB + 2)), 0.0);
  EXPECT_LT(std::abs(slow(kB + 2)), 0.1);        // small residual: not clamped
  const LpeVec fast = run(Vec3(0.8, 0.7, 0.0));  // |omega| = 1.063 > 1
  EXPECT_EQ(fast.segment<3>(kB), Vec3::Zero());
  EXPECT_EQ(fast.segment<3>(kV), slow.segment<3>(kV));  // velocity corrected all the same
}

TEST(SitlLpe, ChiSquareFlagsButApplies) {
  LocalPositionEstimator lpe;
  lpe.init(0.0, Vec3::Zero(), Vec3::Zero());
  LpeMat P = LpeMat::Zero();
  P.diagonal() << 1, 1, 1, 0.0625, 0.0625, 0.0625, 1e-6, 1e-6, 1e-6, 8;
  lpe.set_covariance(P);
  // beta = 6.3^2 / 2 = 19.845 > 19.6466 on x alone.
  const LpeCorrection big = lpe.correct_gps(0.3, {Vec3(6.3, 0, 0), Vec3::Zero()}, Vec3::Zero());
  EXPECT_NEAR(big.beta, 19.845, 1e-12);
  EXPECT_TRUE(big.chi2_flag);
  EXPECT_NEAR(lpe.state()(kP), 3.15, 1e-12);  // applied anyway
  LocalPositionEstimator lpe2;
  lpe2.init(0.0, Vec3::Zero(), Vec3::Zero());
  lpe2.set_covariance(P);
  const LpeCorrection ok = lpe2.correct_gps(0.3, {Vec3(6.2, 0, 0), Vec3::Zero()}, Vec3::Zero());
  EXPECT_NEAR(ok.beta, 19.22, 1e-12);
  EXPECT_FALSE(ok.chi2_flag);
  // Baro: beta = r^2 / (P_zz + 9) with 8.8205 the threshold.
  LocalPositionEstimator lpe3;
  lpe3.init(0.0, Vec3::Zero(), Vec3::Zero());
  lpe3.set_covariance(P);
  EXPECT_TRUE(lpe3.correct_baro(9.4, Vec3::Zero()).chi2_flag);  // 88.36 / 10 = 8.836
  EXPECT_NEAR(lpe3.state()(kP + 2), -0.94, 1e-12);
}

// No noise, the GPS delay equal to the assumed one (the saved state the residual is taken
// against is exactly as old as the measurement), the IMU exact: from a wrong initial estimate
// (1.5 m, 0.4 m/s) the estimate converges to the truth. The slowest error mode is the
// accelerometer bias (tiny P and Q, so a tiny gain): measured 1.0e-5 m left at 30 s, decaying
// with a time constant of ~100 s, so after 600 s the error is < 1e-6 m. Truth with constant
// acceleration, so that LPE's RK4 step with the input held over dt is exact and the only error left
// is the initial one.
TEST(SitlLpe, ZeroNoiseMatchedDelayConvergesToTruth) {
  LpeParams p;
  p.gps_delay = 0.29;
  p.hist_step = 0.045;  // saves every 5th 10 ms loop: saved states at multiples of 0.05 s
  LocalPositionEstimator lpe(p);
  const Vec3 p0(0.5, 0.5, -1.0), v0(0.2, -0.1, 0.05), a(0.03, 0.02, -0.01);
  auto truth_p = [&](double t) { return Vec3(p0 + v0 * t + 0.5 * a * t * t); };
  auto truth_v = [&](double t) { return Vec3(v0 + a * t); };
  const Mat3 R = Eigen::AngleAxisd(0.2, Vec3(1, 2, 0).normalized()).toRotationMatrix();
  const double dt = 0.01, true_delay = 0.30;  // saved at t - 0.30 (age 0.30 > 0.29 > 0.25)
  lpe.init(0.0, p0 + Vec3(1.0, -1.0, 0.5), v0 + Vec3(0.3, 0.2, -0.2));
  double err_30 = 0.0;
  for (int k = 1; k <= 60000; ++k) {
    const double t = k * dt;
    LpeGps gps{truth_p(t - true_delay), truth_v(t - true_delay)};
    const bool gps_now = k % 20 == 0 && t > 0.5;  // 5 Hz
    const double h = -truth_p(t).z();
    lpe.update(t, dt, R, specific_force(R, a, p.gravity), Vec3::Zero(), &h,
               gps_now ? &gps : nullptr);
    if (k == 3000) err_30 = (lpe.state().head<3>() - truth_p(t)).norm();
  }
  const double t_end = 600.0;
  const double err_p = (lpe.state().segment<3>(kP) - truth_p(t_end)).norm();
  const double err_v = (lpe.state().segment<3>(kV) - truth_v(t_end)).norm();
  EXPECT_LT(err_p, 1e-6) << "err at 30 s " << err_30;
  EXPECT_LT(err_v, 1e-6);
  EXPECT_LT(lpe.state().segment<3>(kB).norm(), 1e-6);
  // The published (5 Hz low-passed) velocity lags a ramp by about 1/(2 pi 5) s.
  const double b = 2 * M_PI * 5 * dt, lag = (1 + b) / b * dt - dt;  // discrete first-order lag
  EXPECT_NEAR((truth_v(t_end) - lpe.velocity()).norm(), a.norm() * lag, err_v + 1e-12);
}

// The schedule the authors' SITL had: LPE every 12 ms (baro every loop), GPS on every 17th loop
// (~4.9 Hz). The steady GPS gains are the small ones of docs/implementation-facts.md (LPE,
// inferred): position 0.063 on the position residual, velocity 0.16 on the velocity residual
// (measured 0.0638, 0.1640).
TEST(SitlLpe, SteadyGainsOnTheSitlScheduleAreTheNotesValues) {
  LpeParams p;
  LocalPositionEstimator lpe(p);
  lpe.init(0.0, Vec3::Zero(), Vec3::Zero());
  const Vec3 a = specific_force(Mat3::Identity(), Vec3::Zero(), p.gravity);
  const double dt = 0.012, h = 0.0;
  const LpeGps gps{Vec3::Zero(), Vec3::Zero()};
  Eigen::Matrix<double, 10, 6> K;
  for (int k = 1; k <= 17 * 1500; ++k) {  // 306 s, five times the covariance's slowest time
    const double t = k * dt;
    const bool gps_now = k % 17 == 0;
    if (gps_now) {
      lpe.predict(dt, Mat3::Identity(), a, Vec3::Zero());
      Eigen::Matrix<double, 6, 10> C = Eigen::Matrix<double, 6, 10>::Zero();
      C.block<3, 3>(0, kP).setIdentity();
      C.block<3, 3>(3, kV).setIdentity();
      const LpeMat& P = lpe.covariance();
      K = P * C.transpose() * (C * P * C.transpose() + lpe.gps_noise()).inverse();
      lpe.correct_gps(t, gps, Vec3::Zero());
      lpe.correct_baro(h, Vec3::Zero());
      lpe.save_history(t);
    } else {
      lpe.update(t, dt, Mat3::Identity(), a, Vec3::Zero(), &h, nullptr);
    }
  }
  EXPECT_NEAR(K(0, 0), 0.063, 0.0015);
  EXPECT_NEAR(K(3, 3), 0.16, 0.005);
  EXPECT_NEAR(K(1, 1), K(0, 0), 1e-12);
}
