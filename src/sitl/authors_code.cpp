#include "dobibs/sitl/authors_code.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace dobibs::sitl {

namespace {

// §1.5: the 2019 altitude PID and normalisation constants.
constexpr double kPidGain = 4.0, kPidP = 8.1, kPidD = 4.5, kPidI = 4.5;
constexpr double kPid2019Offset = 15.68, kPid2019Gain = 110.0, kPid2019Hover = 0.63;
// §1.7: the 2019 extra torque terms.
constexpr double kEbGain = 3.0, kEvGain = 0.5, kEvEb = 0.2;
constexpr double kD1Gain = 0.008, kD1Max = 0.48, kD2Gain = 0.006, kD2Max = 0.65;
constexpr double kWFreeze = 0.5, kWMax = 0.7;
constexpr double kW0Weight = -0.007, kW1Weight = 0.025, kWpsiWeight = 0.02;

double clamp_sym(double v, double c) { return std::clamp(v, -c, c); }

}  // namespace

Vec3 TorqueExtras2019::step(double dt, const Mat3& R, const Vec3& e, const Vec3& e_v,
                            const Vec3& omega, bool reset) {
  const Vec3 eb = kEbGain * R.transpose() * e;
  const Vec3 ev = kEvGain * R.transpose() * e_v + kEvEb * eb;
  const double psi = euler_zyx(R).z();
  const Vec3 input(eb.y(), eb.x(), psi);
  if (reset) I.setZero();
  for (int j = 0; j < 3; ++j) {
    // Conditional integration on the previous loop's W.
    const bool frozen = std::abs(W_prev[j]) > kWFreeze && input[j] * W_prev[j] > 0.0;
    if (!frozen) I[j] += dt * input[j];
  }
  const Vec3 W(I[0] + ev.y(), I[1] + ev.x(), I[2] + psi + omega.z());
  double D1 = 0.0, D2 = 0.0;
  if (has_prev && dt > 0.0) {
    D1 = clamp_sym(kD1Gain * (omega_prev.x() - omega.x()) / dt, kD1Max);
    D2 = clamp_sym(kD2Gain * (omega_prev.y() - omega.y()) / dt, kD2Max);
  }
  W_prev = W;
  omega_prev = omega;
  has_prev = true;
  return {D1 + kW0Weight * clamp_sym(W[0], kWMax), D2 + kW1Weight * clamp_sym(W[1], kWMax),
          kWpsiWeight * clamp_sym(W[2], kWMax)};
}

double authors_yaw_acceleration(const Mat3& R, const Vec3& omega, double omega2_dot, double k_psi1,
                                double k_psi2) {
  const Vec3 eul = euler_zyx(R);
  const double phi = eul.x(), theta = eul.y(), psi = eul.z();
  const double w1 = omega.x(), w2 = omega.y(), w3 = omega.z();
  const double cf = std::cos(phi), sf = std::sin(phi), ct = std::cos(theta), st = std::sin(theta);
  const double e_psi = psi;                   // psi_d = 0
  const double e_psi2 = w3 + k_psi1 * e_psi;  // omega3 - alpha_psi, alpha_psi = -k_psi1 e_psi
  // Time derivative of the Euler-rate factors with phi' ~ omega1, theta' ~ omega2.
  const double N = (cf * w1 / ct + sf * st * w2 / (ct * ct)) * w2 +
                   (-sf * w1 / ct + cf * st * w2 / (ct * ct)) * w3;
  return (ct / cf) * (-k_psi1 * w3 - e_psi - k_psi2 * e_psi2 - N - (sf / ct) * omega2_dot);
}

AuthorsCodeLaw::AuthorsCodeLaw(std::unique_ptr<Controller> law,
                               std::unique_ptr<Trajectory> reference,
                               const AuthorsCodeParams& params, double k_df, double mass,
                               bool record_log)
    : law_(std::move(law)), ref_(std::move(reference)), p_(params), k_df_(k_df), mass_(mass) {
  backstepping_ = dynamic_cast<const DobibsController*>(law_.get());
  if (p_.enabled && !backstepping_)
    throw std::invalid_argument(
        "the authors' code as flown (sitl.code) wraps the backstepping "
        "law; controller '" +
        law_->name() + "' is another law");
  if (backstepping_) {
    for (int j = 0; j < 3; ++j) {
      const auto k = static_cast<std::size_t>(j);
      if (backstepping_->delta1_offset() >= 0) i_delta1_[k] = backstepping_->delta1_offset() + j;
      if (backstepping_->z_offset() >= 0) i_z_[k] = backstepping_->z_offset() + j;
    }
    i_u_ = backstepping_->u_offset();
  }
  if (record_log) log_.emplace(law_->log_layout());
  x_.assign(static_cast<std::size_t>(law_->state_size()), 0.0);
  x_dot_.assign(x_.size(), 0.0);
}

std::span<const double> AuthorsCodeLaw::log() const {
  return log_ ? log_->values() : std::span<const double>{};
}

Vec3 AuthorsCodeLaw::log_vec3(const std::string& name) const {
  const Channel* c = law_->log_layout().find(name);
  if (!log_ || !c || c->size != 3) return Vec3::Constant(NAN);
  return get(log_->values(), ChannelId<3>{0, c->offset});
}

double AuthorsCodeLaw::log_scalar(const std::string& name) const {
  const Channel* c = law_->log_layout().find(name);
  if (!log_ || !c || c->size != 1) return NAN;
  return get(log_->values(), ChannelId<1>{0, c->offset});
}

void AuthorsCodeLaw::init(double t, const Measurement& y) {
  law_->initial_state(t, y, x_);
  if (p_.enabled)
    for (int j = 0; j < 3; ++j)
      if (i_z_[static_cast<std::size_t>(j)] >= 0)
        x_[static_cast<std::size_t>(i_z_[static_cast<std::size_t>(j)])] = p_.z_carry_over[j];
  u_next_ = u0_ = i_u_ >= 0 ? x_[static_cast<std::size_t>(i_u_)] : 0.0;
  I_z_ = 0.0;
  extras_ = {};
  if (log_) {
    log_->begin();
    log_->set_all_zero();
  }
}

ControllerStatus AuthorsCodeLaw::eval(double t, const Measurement& y, const ReferenceSample& ref,
                                      const std::vector<double>& x, ControlCommand& cmd,
                                      bool with_log) {
  ChannelValues* log = with_log && log_ ? &*log_ : nullptr;
  if (log) log->begin();
  const ControllerStatus st = law_->evaluate(t, y, ref, x, x_dot_, cmd, log);
  if (log && !log->complete()) log_contract_violation(*law_, *log);
  return st;
}

AuthorsCodeOutput AuthorsCodeLaw::step(double t, double dt, const Measurement& y) {
  const ReferenceSample ref = ref_->evaluate(t);
  return p_.enabled ? flown_step(t, dt, y, ref) : paper_step(t, dt, y, ref);
}

AuthorsCodeOutput AuthorsCodeLaw::paper_step(double t, double dt, const Measurement& y,
                                             const ReferenceSample& ref) {
  // Exactly the simulator's sampled tick: evaluate at the stored state, output it, then one
  // forward-Euler step over dt (or the discrete law's next state) and the law's own projection
  // (its clamps, when configured).
  AuthorsCodeOutput out;
  out.status = eval(t, y, ref, x_, out.command, true);
  if (law_->state_update() == StateUpdate::kNextState)
    x_ = x_dot_;
  else
    for (std::size_t i = 0; i < x_.size(); ++i) x_[i] += dt * x_dot_[i];
  law_->project_state(x_);
  out.u = out.command.thrust;
  out.omega_dot = out.command.angular_acceleration;
  if (i_u_ >= 0) u_next_ = x_[static_cast<std::size_t>(i_u_)];
  return out;
}

AuthorsCodeOutput AuthorsCodeLaw::flown_step(double t, double dt, const Measurement& y,
                                             const ReferenceSample& ref) {
  using P = AuthorsCodeParams;
  // The 2019 reset acts in active loops (§1.2); 2020's before each non-active loop (§2.2).
  const bool reset = p_.integrator_reset == P::Reset::kEveryLoopAfterUse && active_;
  const bool gated = p_.observer_gate == P::ObserverGate::kActiveOnly && !active_;
  const auto iu = static_cast<std::size_t>(i_u_);
  if (p_.integrator_reset == P::Reset::kBeforeSwitchOn && !active_) {
    for (int i : i_delta1_)
      if (i >= 0) x_[static_cast<std::size_t>(i)] = 0.0;
    for (int i : i_z_)
      if (i >= 0) x_[static_cast<std::size_t>(i)] = 0.0;
    x_[iu] = u_next_ = u0_;
  }
  AuthorsCodeOutput out;
  std::vector<double> xs = x_;  // integrator values this loop

  // delta1: BlockIntegral::update returns the new value (integrate, then use). Its derivative
  // e = p - p_d does not depend on the state, so one evaluation gives it.
  if (p_.integrate_then_use && i_delta1_[0] >= 0) {
    ControlCommand scratch;
    eval(t, y, ref, xs, scratch, false);
    for (int i : i_delta1_) {
      const auto k = static_cast<std::size_t>(i);
      xs[k] = clamp_abs(xs[k] + dt * x_dot_[k], p_.clamp_delta1);
    }
  }
  // What the law sees: u from the previous loop, d^ = sat(z + obs k_df m v) as a shifted z
  // (obs = 0 when gated, §1.3).
  std::vector<double> xl = xs;
  xl[iu] = u_next_;
  if ((p_.dhat_clamp || gated) && i_z_[0] >= 0) {
    for (int j = 0; j < 3; ++j) {
      const auto k = static_cast<std::size_t>(i_z_[static_cast<std::size_t>(j)]);
      const double kmv = k_df_ * mass_ * y.v[j];
      const double d_hat = xs[k] + (gated ? 0.0 : kmv);
      xl[k] = (p_.dhat_clamp ? clamp_sym(d_hat, (*p_.dhat_clamp)[j]) : d_hat) - kmv;
    }
  }
  out.status = eval(t, y, ref, xl, out.command, true);
  const double u_dot = x_dot_[iu];
  const double u_k = clamp_abs(xs[iu] + dt * u_dot, p_.clamp_u);
  if (p_.u_in_law == P::ULaw::kUpdated) {
    xl[iu] = u_k;
    out.status = eval(t, y, ref, xl, out.command, true);
  }
  const double u_out = p_.integrate_then_use ? u_k : u_next_;

  // z: after use, with the conditional stop and the clamp (x_dot_ holds z' of the last eval).
  std::vector<double> x_new = xs;
  if (i_z_[0] >= 0 && !gated) {
    for (int j = 0; j < 3; ++j) {
      const auto k = static_cast<std::size_t>(i_z_[static_cast<std::size_t>(j)]);
      double h = x_dot_[k];
      if (p_.z_stop) {
        const double c = (*p_.z_stop)[j];
        if ((xs[k] > c && h > 0.0) || (xs[k] < -c && h < 0.0)) h = 0.0;
      }
      x_new[k] = clamp_abs(xs[k] + dt * h, p_.clamp_z);
    }
  }
  if (!p_.integrate_then_use && i_delta1_[0] >= 0)
    for (int i : i_delta1_) {
      const auto k = static_cast<std::size_t>(i);
      x_new[k] = clamp_abs(xs[k] + dt * x_dot_[k], p_.clamp_delta1);
    }
  x_new[iu] = u_k;

  // Outputs.
  const Vec3 e = y.p - ref.d[0], e_v = y.v - ref.d[1];
  out.u = u_out;
  Vec3 omega_dot = out.command.angular_acceleration.value_or(Vec3::Zero());
  if (p_.authors_yaw)
    omega_dot.z() = authors_yaw_acceleration(y.R, y.omega, omega_dot.y(), p_.k_psi1, p_.k_psi2);
  out.omega_dot = omega_dot;
  if (p_.thrust_output == P::ThrustOutput::kPid2019) {
    // Updated and used, then zeroed by the reset (CAF §1.2): after a hover phase the first
    // active loop still uses the hover accumulation.
    I_z_ += dt * e.z();
    const double F = u_out + kPidGain * (kPidP * e.z() + kPidD * e_v.z() + kPidI * I_z_);
    out.thrust_normalised = (F - kPid2019Offset) / kPid2019Gain + kPid2019Hover;
    if (reset) I_z_ = 0.0;
  }
  if (p_.torque_extras) out.torque_extra = extras_.step(dt, y.R, e, e_v, y.omega, reset);
  out.command.thrust = u_out;  // the law's own torque (11) stays in out.command.torque

  // The 2019 reset: delta1 and the u integrator are zeroed after use; u_k is what the next
  // loop's law sees.
  if (reset) {
    for (int i : i_delta1_)
      if (i >= 0) x_new[static_cast<std::size_t>(i)] = 0.0;
    x_new[iu] = 0.0;
  }
  x_ = std::move(x_new);
  u_next_ = u_k;
  if (log_) {
    // The log shows u and omega_dot as the loop output them.
    const auto& ids = backstepping_->log_ids();
    log_->set(ids.u, u_out);
    log_->set(ids.omega_dot, omega_dot);
  }
  return out;
}

}  // namespace dobibs::sitl
