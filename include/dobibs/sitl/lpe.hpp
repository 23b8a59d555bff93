// A position estimator like PX4 v1.5.5's local_position_estimator (LPE), as the authors' SITL
// ran it (docs/implementation-facts.md §2). Facts read from that module; the implementation is
// dobibs' own.
//
// State x (10): p (N, m), v (N, m/s), accelerometer bias b (B, m/s^2), terrain height t (m).
// Input u = R(q_hat) a_meas + (0, 0, g_lpe) with the raw accelerometer a_meas (B, specific
// force) and the attitude estimate: p' = v, v' = u - R b, b' = 0, t' = 0.
// Predict: one RK4 step of the (linear) dynamics over the measured dt; covariance by Euler,
// P += (A P + P A^T + B R_u B^T + Q) dt. Corrections: baro every loop (altitude = -p_z), GPS
// (p, v) against the state saved at least gps_delay ago, with the gain from the *current* P,
// added to the *current* state (no re-propagation). A chi^2 test flags but does not reject.
// Output: first-order low-pass at x_lp Hz of the predicted state (the controller's p and v).
#pragma once

#include <Eigen/Core>
#include <deque>

#include "dobibs/core/math.hpp"

namespace dobibs::sitl {

using LpeVec = Eigen::Matrix<double, 10, 1>;
using LpeMat = Eigen::Matrix<double, 10, 10>;

struct LpeParams {
  double acc_xy = 0.012;             ///< LPE_ACC_XY, accelerometer noise xy [m/s^2]
  double acc_z = 0.02;               ///< LPE_ACC_Z, accelerometer noise z [m/s^2]
  double bar_z = 3.0;                ///< LPE_BAR_Z, baro noise [m]
  double gps_delay = 0.29;           ///< LPE_GPS_DELAY, assumed GPS delay [s]
  double gps_xy = 1.0;               ///< LPE_GPS_XY, GPS horizontal position noise [m]
  double gps_z = 3.0;                ///< LPE_GPS_Z, GPS vertical position noise [m]
  double gps_vxy = 0.25;             ///< LPE_GPS_VXY, GPS horizontal velocity noise [m/s]
  double gps_vz = 0.25;              ///< LPE_GPS_VZ, GPS vertical velocity noise [m/s]
  double pn_p = 0.1;                 ///< LPE_PN_P, position process noise density
  double pn_v = 0.1;                 ///< LPE_PN_V, velocity process noise density
  double pn_b = 1e-3;                ///< LPE_PN_B, bias process noise density
  double pn_t = 1e-3;                ///< LPE_PN_T, terrain process noise density
  double t_max_grade = 1.0;          ///< LPE_T_MAX_GRADE [%], terrain noise grows with |v_xy|
  double x_lp = 5.0;                 ///< LPE_X_LP, output low-pass cut-off [Hz]
  double gravity = 9.81;             ///< g added to the vertical input (the module's literal)
  int hist_len = 10;                 ///< HIST_LEN, saved states
  double hist_step = 0.05;           ///< HIST_STEP, minimum time between saves [s]
  double delay_max = 0.5;            ///< DELAY_MAX, older delayed data is dropped [s]
  double bias_max = 0.1;             ///< BIAS_MAX, clamp of each bias component [m/s^2]
  double bias_rate_max = 1.0;        ///< no bias update when |omega| > this [rad/s]
  double p_max = 1e6;                ///< P_MAX: a diagonal entry above this stops propagating
  double beta_gps = 19.6465647819;   ///< BETA_TABLE[6], chi^2 flag threshold of the GPS
  double beta_baro = 8.82050518214;  ///< BETA_TABLE[1], chi^2 flag threshold of the baro
  /// Covariance discretisation: Euler as in LPE (default), or P = Phi P Phi^T + Q_c dt with
  /// Phi = I + A dt — not in LPE; it exists so that the gain can be checked against a standard
  /// discrete Riccati equation.
  bool covariance_phi_form = false;
  /// Which saved state a GPS residual is taken against. LPE's: the newest one older than
  /// gps_delay, on average ~half a HIST_STEP older than gps_delay. The ablations (not in LPE):
  /// the one whose age is nearest gps_delay (`sitl.delays: nearest`), or nearest the fix's own
  /// age (`sitl.delays: per_fix`, an oracle: LPE does not know a fix's age).
  enum class HistoryPick { kNewestOlderThanDelay, kNearestDelay, kNearestFixAge };
  HistoryPick history_pick = HistoryPick::kNewestOlderThanDelay;
};

/// One GPS fix as LPE reads it: local position (N, m) and velocity (N, m/s).
struct LpeGps {
  Vec3 p;
  Vec3 v;
  double age = 0.0;  ///< the fix's age at fusion [s] (read by HistoryPick::kNearestFixAge only)
};

/// Diagnostics of the last correction.
struct LpeCorrection {
  bool applied = false;
  bool chi2_flag = false;  ///< beta = r^T S^-1 r above the table value (flag only)
  double beta = 0.0;
  double delay_used = 0.0;  ///< age of the state the residual was taken against [s]
};

class LocalPositionEstimator {
 public:
  static constexpr int kP = 0, kV = 3, kB = 6, kT = 9, kN = 10;

  explicit LocalPositionEstimator(const LpeParams& params = {});

  /// Start at time t with position p, velocity v, zero bias and terrain and LPE's initP: twice
  /// the "valid" variances, 2 (2 m)^2 on position and terrain, 2 (LPE_VXY_PUB = 0.3 m/s)^2 on
  /// velocity, 1e-6 on the bias. The output low-pass starts at this state.
  void init(double t, const Vec3& p, const Vec3& v);

  /// One LPE loop at time t, in the module's order: predict over dt with the attitude estimate
  /// R_NB_hat, the raw accelerometer a_B and the estimated body rate omega_B (bias lock), then the
  /// GPS correction (when gps is non-null), the baro correction (altitude above the origin,
  /// h = -p_z, when baro_alt is non-null), then the history save.
  void update(double t, double dt, const Mat3& R_NB_hat, const Vec3& a_B, const Vec3& omega_B,
              const double* baro_alt, const LpeGps* gps);

  // The steps, public for tests.
  void predict(double dt, const Mat3& R_NB_hat, const Vec3& a_B, const Vec3& omega_B);
  LpeCorrection correct_baro(double h, const Vec3& omega_B);
  LpeCorrection correct_gps(double t, const LpeGps& gps, const Vec3& omega_B);
  void save_history(double t);

  /// Continuous dynamics matrix A (10x10) for attitude R_NB_hat.
  static LpeMat dynamics_matrix(const Mat3& R_NB_hat);
  /// Input covariance R_u and process noise power Q (Q depends on |v_xy| through the terrain).
  Eigen::Matrix3d input_noise() const;
  LpeMat process_noise(const LpeVec& x) const;
  /// Measurement noise of the GPS (6x6).
  Eigen::Matrix<double, 6, 6> gps_noise() const;

  const LpeVec& state() const { return x_; }
  const LpeVec& filtered_state() const { return x_lp_; }
  const LpeMat& covariance() const { return P_; }
  /// The last GPS correction (applied false before the first).
  const LpeCorrection& last_gps_correction() const { return last_gps_; }
  Vec3 position() const { return x_lp_.segment<3>(kP); }
  Vec3 velocity() const { return x_lp_.segment<3>(kV); }
  void set_state(const LpeVec& x) { x_ = x; }
  void set_covariance(const LpeMat& P) { P_ = P; }
  /// The saved states, newest first: (time saved, state).
  struct Saved {
    double t;
    LpeVec x;
  };
  const std::deque<Saved>& history() const { return history_; }
  const LpeParams& params() const { return params_; }

 private:
  /// LPE's correctionLogic: no bias change while rotating fast; bias clamp.
  void limit_correction(LpeVec& dx, const Vec3& omega_B) const;

  LpeParams params_;
  LpeVec x_ = LpeVec::Zero();
  LpeVec x_lp_ = LpeVec::Zero();
  LpeCorrection last_gps_;
  LpeMat P_ = LpeMat::Identity();
  std::deque<Saved> history_;
  double t_last_save_ = 0.0;
  bool saved_once_ = false;
};

}  // namespace dobibs::sitl
