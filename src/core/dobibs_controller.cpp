#include "dobibs/core/dobibs_controller.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "dobibs/core/controller_registry.hpp"

namespace dobibs {

namespace {

bool all_finite(const Measurement& y) {
  return y.p.allFinite() && y.v.allFinite() && y.R.allFinite() && y.omega.allFinite();
}

}  // namespace

namespace backstepping {

void frame(BacksteppingTerms& t) {
  t.b1 = t.R.col(0);
  t.b2 = t.R.col(1);
  t.b3 = t.R.col(2);
  t.b3_dot = t.R * Vec3(t.omega.y(), -t.omega.x(), 0.0);  // R S(omega) n3, eq. (1c)
  t.P = Mat3::Identity() - t.b3 * t.b3.transpose();
}

void observer(const BacksteppingLaw& L, BacksteppingTerms& t) {
  const double m = L.model.m, g = L.model.g;
  // Eq. (2): d^ = z + k_df m v,  z' = -k_df d^ - k_df F,  F = m g n3 - u b3.
  t.F = m * g * kN3 - t.u * t.b3;
  t.d_hat = L.o * (t.z + L.k.k_df * m * t.v);
  t.z_dot = -L.k.k_df * t.d_hat - L.k.k_df * t.F;
}

void steps_1_2(const BacksteppingLaw& L, BacksteppingTerms& t) {
  const double i = L.iota, m = L.model.m;
  const auto& k = L.k;
  // Step 1: alpha1 = p_d - k1 delta1, delta2 = p - alpha1.
  t.e = t.p - t.pd[0];
  t.e_v = t.v - t.pd[1];
  t.delta1_dot = i * t.e;
  t.alpha1 = t.pd[0] - i * k.k1 * t.delta1;
  t.delta2 = t.e + i * k.k1 * t.delta1;
  t.delta2_dot = t.e_v + i * k.k1 * t.e;
  // Step 2: alpha2 = -delta1 - k1 (p - p_d) + p_d' - k2 delta2, delta3 = m v - m alpha2.
  t.alpha2 = t.pd[1] - i * t.delta1 - i * k.k1 * t.e - k.k2 * t.delta2;
  t.delta3 = m * (t.v - t.alpha2);
}

void step_3(const BacksteppingLaw& L, BacksteppingTerms& t) {
  const double i = L.iota, m = L.model.m, g = L.model.g;
  const auto& k = L.k;
  // alpha3 = delta2/m + k3 delta3 + m g n3 + d^ + h, with h = -m alpha2'
  // (the paper's m delta1' + m k1 (v - p_d') - m p_d'' + m k2 delta2'); delta4 = alpha3 - u b3.
  t.h = m * i * t.e + m * i * k.k1 * t.e_v - m * t.pd[2] + m * k.k2 * t.delta2_dot;
  t.alpha3 = t.delta2 / m + k.k3 * t.delta3 + m * g * kN3 + t.d_hat + t.h;
  t.delta4 = t.alpha3 - t.u * t.b3;
  // beta: alpha3' with d_f -> d^ (eq. (5) corrected by errata 1): alpha3' = beta + c4 d~.
  t.a_hat = (t.F + t.d_hat) / m;
  t.delta3_dot_h = t.F + t.d_hat + t.h;
  t.beta = t.delta2_dot / m + k.k3 * t.delta3_dot_h + m * i * (1.0 + k.k1 * k.k2) * t.e_v +
           m * (i * k.k1 + k.k2) * (t.a_hat - t.pd[2]) - m * t.pd[3];
}

void step_4(const BacksteppingLaw& L, BacksteppingTerms& t) {
  // Eq. (7): u' = b3^T (beta + delta3 + k4 delta4); alpha4 = P (...); delta5 = alpha4 - u b3'.
  t.q = t.beta + t.delta3 + L.k.k4 * t.delta4;
  t.u_dot = t.b3.dot(t.q);
  t.alpha4 = t.q - t.u_dot * t.b3;
  t.delta5 = t.alpha4 - t.u * t.b3_dot;
}

void hat_derivatives(const BacksteppingLaw& L, BacksteppingTerms& t) {
  const double i = L.iota, m = L.model.m;
  const auto& k = L.k;
  // Hat derivatives along the model (errata appendix), T' = d/dt (u R n3).
  t.T_dot = t.u_dot * t.b3 + t.u * t.b3_dot;
  const Vec3 delta2_ddot_h = t.a_hat - t.pd[2] + i * k.k1 * t.e_v;
  const Vec3 h_dot_h = m * i * (1.0 + k.k1 * k.k2) * t.e_v +
                       m * (i * k.k1 + k.k2) * (t.a_hat - t.pd[2]) - m * t.pd[3];
  const Vec3 delta3_ddot_h = -t.T_dot + h_dot_h;
  t.beta_dot_h = delta2_ddot_h / m + k.k3 * delta3_ddot_h +
                 m * i * (1.0 + k.k1 * k.k2) * (t.a_hat - t.pd[2]) +
                 m * (i * k.k1 + k.k2) * (-t.T_dot / m - t.pd[3]) - m * t.pd[4];
  const Vec3 delta4_dot_h = t.beta - t.T_dot;
  t.q_dot_h = t.beta_dot_h + t.delta3_dot_h + k.k4 * delta4_dot_h;
  // Eq. (8): alpha4'_hat = -(b3' b3^T + b3 b3'^T) q + P q'_hat.
  t.alpha4_dot_h =
      -(t.b3_dot * t.b3.transpose() + t.b3 * t.b3_dot.transpose()) * t.q + t.P * t.q_dot_h;
}

void step_5(const BacksteppingLaw& L, BacksteppingTerms& t) {
  // Eqs. (9)-(10): u R S(omega') n3 = r, solved for omega1', omega2'.
  const Vec3 S2n3(t.omega.x() * t.omega.z(), t.omega.y() * t.omega.z(),
                  -(t.omega.x() * t.omega.x() + t.omega.y() * t.omega.y()));  // S(omega)^2 n3
  t.r = t.alpha4_dot_h + t.delta4 + L.k.k5 * t.delta5 - t.u_dot * t.b3_dot - t.u * (t.R * S2n3);
  t.omega_dot.x() = -t.b2.dot(t.r) / t.u;  // (10a)
  t.omega_dot.y() = t.b1.dot(t.r) / t.u;   // (10b)
  t.omega_dot.z() = 0.0;                   // the paper: yaw uncontrolled
}

}  // namespace backstepping

DobibsController::DobibsController(bool integral, bool observer, const BacksteppingGains& gains,
                                   const DobibsModel& model, const YawParams& yaw,
                                   const ControllerClamps& clamps, double initial_thrust,
                                   double min_thrust)
    : iota_(integral),
      obs_(observer),
      gains_(gains),
      model_(model),
      yaw_(yaw),
      clamps_(clamps),
      u0_(initial_thrust),
      u_min_(min_thrust),
      n_((integral ? 3 : 0) + (observer ? 3 : 0) + 1) {
  // State [delta1; z; u] (each part only in the variants that have it).
  if (iota_) delta1_ = state_.add<3>("delta1", "m s", "integral of the position error p - p_d");
  if (obs_) z_ = state_.add<3>("z", "N", "observer state z_df, eq. (2b)");
  u_ = state_.add<1>("u", "N", "thrust state u, eq. (7)");
  // The same log channels for the four variants (zero where a variant has no such term), so
  // their traces share one layout (docs/hdf5-layout.md).
  ids_.d_hat = log_.add<3>("d_hat", "N", "disturbance estimate d_f^ in N, eq. (2a)");
  ids_.z = log_.add<3>("z", "N", "observer state z_df in N, eq. (2b)");
  static const char* const kDeltaUnits[5] = {"m s", "m", "N s", "N", "N/s"};
  static const char* const kDeltaText[5] = {"integral of the position error", "p - alpha1",
                                            "m (v - alpha2)", "alpha3 - u b3", "alpha4 - u b3'"};
  for (int k = 0; k < 5; ++k)
    ids_.delta[static_cast<std::size_t>(k)] = log_.add<3>(
        "delta" + std::to_string(k + 1), kDeltaUnits[k],
        "backstepping error delta" + std::to_string(k + 1) + " = " + kDeltaText[k] + ", in N");
  static const char* const kAlphaUnits[4] = {"m", "m/s", "N", "N/s"};
  for (int k = 0; k < 4; ++k)
    ids_.alpha[static_cast<std::size_t>(k)] =
        log_.add<3>("alpha" + std::to_string(k + 1), kAlphaUnits[k],
                    "virtual control alpha" + std::to_string(k + 1) + " in N");
  ids_.beta = log_.add<3>("beta", "N/s", "beta, estimate of alpha3' in N");
  ids_.omega_dot =
      log_.add<3>("omega_dot", "rad/s^2", "assigned angular acceleration in B, eq. (10)");
  ids_.u = log_.add<1>("u", "N", "thrust state u");
  ids_.u_dot = log_.add<1>("u_dot", "N/s", "thrust rate u', eq. (7)");
  ids_.V5 =
      log_.add<1>("V5", "mixed",
                  "Lyapunov function 0.5 sum_i ||delta_i||^2 over the SI values of delta1..delta5");
}

std::string DobibsController::name() const {
  if (iota_) return obs_ ? "DOB-IBS" : "IBS";
  return obs_ ? "DOB-BS" : "BS";
}

std::vector<std::pair<std::string, double>> DobibsController::constants() const {
  return {{"c4", c4()}, {"c_beta", c_beta()}, {"k", k_const()}};
}

std::vector<RunGuard> DobibsController::guards() const {
  return {{"thrust_positive",
           "thrust state u <= " + std::to_string(u_min_) + " N (the law divides by u, eq. (10))"}};
}

void DobibsController::guard_values(std::span<const double> x, std::span<double> g) const {
  g[0] = x[static_cast<size_t>(u_offset())] - u_min_;
}

void DobibsController::initial_state(double, const Measurement&, std::span<double> x0) const {
  // Switch-on as in the authors' procedure: delta1 = 0, z = 0 (so d^ = k_df m v), u = u0.
  std::fill(x0.begin(), x0.end(), 0.0);
  x0[u_offset()] = u0_;
}

double DobibsController::c4() const {
  const double i = iota_, o = obs_;
  const auto& k = gains_;
  return i * k.k1 + k.k2 + k.k3 + o * k.k_df;  // errata 4 and eq. (6)
}

double DobibsController::c_beta() const {
  const double i = iota_, o = obs_, m = model_.m;
  const auto& k = gains_;
  // errata 2: 1/m^2 + k3 (i k1 + k2 + o k_df) + o k_df (i k1 + k2) + i (1 + k1 k2)
  return 1.0 / (m * m) + k.k3 * (i * k.k1 + k.k2 + o * k.k_df) + o * k.k_df * (i * k.k1 + k.k2) +
         i * (1.0 + k.k1 * k.k2);
}

double DobibsController::k_const() const { return c_beta() + 1.0 + gains_.k4 * c4(); }  // errata 3

void DobibsController::project_state(std::span<double> x) const {
  if (!clamps_.enabled) return;
  if (iota_)
    for (int i = 0; i < 3; ++i) x[i] = std::clamp(x[i], -clamps_.delta1, clamps_.delta1);
  if (obs_)
    for (int i = 0; i < 3; ++i)
      x[z_offset() + i] = std::clamp(x[z_offset() + i], -clamps_.z, clamps_.z);
  x[u_offset()] = std::clamp(x[u_offset()], -clamps_.thrust, clamps_.thrust);
}

ControllerStatus DobibsController::evaluate(double, const Measurement& y,
                                            const ReferenceSample& ref, std::span<const double> x,
                                            std::span<double> x_dot, ControlCommand& cmd,
                                            ChannelValues* log) const {
  BacksteppingLog typed;
  const auto st = evaluate_terms(y, ref, x, x_dot, cmd, log ? &typed : nullptr);
  if (!log) return st;
  if (st == ControllerStatus::kNonFiniteInput) {
    // evaluate_terms() returned before computing any term: zeros, as the contract asks.
    log->set_all_zero();
    return st;
  }
  log->set(ids_.d_hat, typed.d_hat);
  log->set(ids_.z, typed.z);
  for (std::size_t k = 0; k < 5; ++k) log->set(ids_.delta[k], typed.delta[k]);
  for (std::size_t k = 0; k < 4; ++k) log->set(ids_.alpha[k], typed.alpha[k]);
  log->set(ids_.beta, typed.beta);
  log->set(ids_.omega_dot, typed.omega_dot);
  log->set(ids_.u, typed.u);
  log->set(ids_.u_dot, typed.u_dot);
  log->set(ids_.V5, typed.V5);
  return st;
}

ControllerStatus DobibsController::evaluate_terms(const Measurement& y, const ReferenceSample& ref,
                                                  std::span<const double> x,
                                                  std::span<double> x_dot, ControlCommand& cmd,
                                                  BacksteppingLog* log) const {
  std::fill(x_dot.begin(), x_dot.end(), 0.0);
  cmd = ControlCommand{};
  bool finite = all_finite(y);
  for (double xi : x) finite = finite && std::isfinite(xi);
  for (const auto& d : ref.d) finite = finite && d.allFinite();
  if (!finite) return ControllerStatus::kNonFiniteInput;

  const BacksteppingLaw L{double(iota_), double(obs_), gains_, model_};
  BacksteppingTerms t;
  t.p = y.p;
  t.v = y.v;
  t.R = y.R;
  t.omega = y.omega;
  t.pd = ref.d;
  backstepping::frame(t);

  // Controller state, clamped as the authors' integrators were (when enabled). The caller
  // passes state_size() values (checked in debug builds; never more are read).
  assert(x.size() == static_cast<std::size_t>(n_) && x_dot.size() == x.size());
  std::array<double, 7> storage{};
  const std::span<double> xs(storage.data(), std::min(x.size(), storage.size()));
  std::copy_n(x.begin(), xs.size(), xs.begin());
  project_state(xs);
  if (iota_) t.delta1 = get(xs, delta1_);
  if (obs_) t.z = get(xs, z_);
  t.u = get(xs, u_);
  // The law divides by u (10); below u_min it is evaluated at u_min to stay finite and the
  // status tells the caller to end the run.
  const bool thrust_ok = t.u > u_min_;
  if (!thrust_ok) t.u = u_min_;

  backstepping::observer(L, t);
  backstepping::steps_1_2(L, t);
  backstepping::step_3(L, t);
  backstepping::step_4(L, t);
  backstepping::hat_derivatives(L, t);
  backstepping::step_5(L, t);
  if (yaw_.law == YawParams::Law::kRegulate) {
    // Optional yaw regulation; omega3' does not enter (9), so the translational loop is unchanged.
    const double psi = std::atan2(t.R(1, 0), t.R(0, 0));
    t.omega_dot.z() = -yaw_.k_psi * wrap_pi(psi - yaw_.psi_d) - yaw_.k_r * t.omega.z();
  }

  // Eq. (11): tau = J omega' + omega x J omega.
  const Vec3 Jw = model_.J.cwiseProduct(t.omega);
  cmd.thrust = t.u;
  cmd.torque = model_.J.cwiseProduct(t.omega_dot) + t.omega.cross(Jw);
  cmd.angular_acceleration = t.omega_dot;

  // State derivative [delta1'; z'; u'], with clamped integrators holding at their bounds.
  auto put_dot = [&](int off, const Vec3& d, double bound) {
    for (int j = 0; j < 3; ++j) {
      double dj = d[j];
      if (clamps_.enabled &&
          ((xs[off + j] >= bound && dj > 0) || (xs[off + j] <= -bound && dj < 0)))
        dj = 0.0;
      x_dot[off + j] = dj;
    }
  };
  if (iota_) put_dot(delta1_offset(), t.delta1_dot, clamps_.delta1);
  if (obs_) put_dot(z_offset(), t.z_dot, clamps_.z);
  double ud = t.u_dot;
  if (clamps_.enabled && t.u >= clamps_.thrust && ud > 0) ud = 0.0;
  x_dot[u_offset()] = ud;

  if (log) {
    log->d_hat = t.d_hat;
    log->z = t.z;
    log->delta = {t.delta1, t.delta2, t.delta3, t.delta4, t.delta5};
    log->alpha = {t.alpha1, t.alpha2, t.alpha3, t.alpha4};
    log->beta = t.beta;
    log->beta_dot_hat = t.beta_dot_h;
    log->alpha4_dot_hat = t.alpha4_dot_h;
    log->omega_dot = t.omega_dot;
    log->u = t.u;
    log->u_dot = t.u_dot;
    log->V5 = 0.5 * (t.delta1.squaredNorm() + t.delta2.squaredNorm() + t.delta3.squaredNorm() +
                     t.delta4.squaredNorm() + t.delta5.squaredNorm());
  }
  return thrust_ok ? ControllerStatus::kOk : ControllerStatus::kGuardViolated;
}

std::unique_ptr<DobibsController> make_dobibs_controller(const ControllerParams& p,
                                                         const VehicleParams& plant) {
  const DobibsModel model = resolve_model(p, plant);
  const BacksteppingParams& b = p.backstepping();
  const double u0 = b.initial_thrust.value_or(model.m * model.g);
  using T = ControllerParams::Type;
  const bool integral = p.type == T::kIBS || p.type == T::kDobIBS;
  const bool observer = p.type == T::kDobBS || p.type == T::kDobIBS;
  return std::make_unique<DobibsController>(integral, observer, b.gains, model, b.yaw, b.clamps, u0,
                                            b.min_thrust);
}

}  // namespace dobibs
