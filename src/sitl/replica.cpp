#include "dobibs/sitl/replica.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace dobibs::sitl {

namespace {
constexpr double kTimeEps = 1e-9;  // s

/// The values in which the two histories differ in the same places (the rest of each history
/// is its own diff below).
struct History {
  const char* name;
  JmavsimSensorParams sensors;       ///< that history's jMAVSim (sitl-replica.md §5)
  Vec3 inertia;                      ///< J of tau = J omega_dot (2019 §1.6, 2020 §2.3)
  AuthorsCodeParams::Reset reset;    ///< 2019 §1.2, 2020 §2.2
  AuthorsCodeParams::ULaw u_in_law;  ///< 2019 u_{k-1} (§1.2), 2020 "mixed" (§2.2)
  AuthorsCodeParams::ObserverGate observer_gate;  ///< 2019 active_only (§1.3), 2020 always (§2.2)
};

/// What both histories share: mc_att_control's torque clamps, the PWM output module at its
/// default 50 Hz "every 20-25 ms" (sitl-replica.md §1: uniform 20-25 ms, whole milliseconds),
/// LPE on a 10 ms and mc_dobibs_control on a 20 ms subscription interval, gpssim's 200 ms hold;
/// then the history's row.
SitlReplicaParams history_preset(const History& h) {
  SitlReplicaParams p;
  p.enabled = true;
  p.preset = h.name;
  p.pipeline.output_clock = {0.0225, 0.005 / std::sqrt(12.0), 0.001, 0.001};
  p.pipeline.sensors = h.sensors;
  p.pipeline.output.inertia = h.inertia;
  p.code.enabled = true;
  p.code.integrate_then_use = true;  // BlockIntegral::update returns the new value
  p.code.authors_yaw = true;         // §0 yaw law, k_psi1 = 1.5, k_psi2 = 2.3
  p.code.integrator_reset = h.reset;
  p.code.u_in_law = h.u_in_law;
  p.code.observer_gate = h.observer_gate;
  return p;
}
}  // namespace

SitlReplicaParams sitl_preset_2019() {
  using P = AuthorsCodeParams;
  SitlReplicaParams p = history_preset({"2019", JmavsimSensorParams::history2019(),
                                        Vec3(0.005, 0.0045, 0.08), P::Reset::kEveryLoopAfterUse,
                                        P::ULaw::kStored, P::ObserverGate::kActiveOnly});
  auto& c = p.code;
  c.dhat_clamp = Vec3(2.0, 2.0, 7.0);                           // §1.3
  c.z_stop = Vec3(1.5, 1.5, 6.0);                               // §1.3
  c.thrust_output = AuthorsCodeParams::ThrustOutput::kPid2019;  // §1.5
  c.torque_extras = true;                                       // §1.7
  auto& pr = p.procedure;                                       // used when procedure.enabled
  pr.hover_point = Vec3(0.0, 0.0, -1.0);  // mc_pos_control's hold point (CAF §1.9)
  pr.hover_integrates = true;             // the module runs in hover mode (CAF §0, §1.9)
  pr.hover_u0 = 10.0;                     // _iop's initial value (CAF §1.2)
  return p;
}

SitlReplicaParams sitl_preset_2020() {
  using P = AuthorsCodeParams;
  SitlReplicaParams p =
      history_preset({"2020", JmavsimSensorParams::master(), Vec3(0.01, 0.01, 0.05),
                      P::Reset::kBeforeSwitchOn, P::ULaw::kUpdated, P::ObserverGate::kAlways});
  auto& c = p.code;
  c.clamp_delta1 = 2.0;  // §2.2
  c.clamp_u = 30.0;
  c.clamp_z = 12.0;
  auto& pr = p.procedure;                 // used when procedure.enabled
  pr.hover_point = Vec3(0.5, 0.5, -1.0);  // mc_pos_control's hold point (CAF §2.5)
  pr.hover_integrates = true;             // runs, but resets every hover loop (CAF §2.2)
  return p;
}

double matched_gps_delay(const SitlPipelineParams& p) {
  const double step = p.sim_step;
  // GPS ticks fall on the step grid: the interval rounds up to whole steps; the delay line
  // releases the newest sample at least gps_delay old, seen at GPS ticks.
  const double interval = std::ceil(p.sensors.gps_interval / step - 1e-9) * step;
  const double line = std::ceil(p.sensors.gps_delay / interval - 1e-9) * interval;
  const double lpe_period = std::max(step, std::ceil(p.lpe_interval / step - 1e-9) * step);
  return line + p.gps_driver.sleep + 0.5 * interval + 0.5 * lpe_period;
}

SitlPipelineParams resolved_pipeline(const SitlReplicaParams& params) {
  SitlPipelineParams p = params.pipeline;
  if (params.delays != SitlReplicaParams::Delays::kAuthors) p.lpe.gps_delay = matched_gps_delay(p);
  using Pick = LpeParams::HistoryPick;
  p.lpe.history_pick = params.delays == SitlReplicaParams::Delays::kNearest ? Pick::kNearestDelay
                       : params.delays == SitlReplicaParams::Delays::kPerFix
                           ? Pick::kNearestFixAge
                           : Pick::kNewestOlderThanDelay;
  if (params.rates == SitlReplicaParams::Rates::k250Hz) {
    p.lpe_interval = 0.0;
    p.controller_interval = 0.0;
    p.output_clock = {p.sim_step, 0.0, 0.0, 0.0};
  }
  return p;
}

SitlReplica::SitlReplica(const SitlReplicaParams& params, std::uint64_t seed,
                         std::unique_ptr<Controller> law, std::unique_ptr<Trajectory> reference,
                         double k_df, double mass, std::unique_ptr<Controller> hover_cascade,
                         bool record_log)
    : params_(params),
      law_(std::move(law), std::move(reference), params.code, k_df, mass, record_log) {
  params_.pipeline = resolved_pipeline(params);
  pipeline_ = std::make_unique<SitlPipeline>(
      params_.pipeline, seed,
      [this](double t, double dt, const SitlEstimate& est) { return control(t, dt, est); });
  const ProcedureParams& pr = params_.procedure;
  if (pr.enabled) {
    if (!hover_cascade) throw std::invalid_argument("SitlReplica: the procedure needs a cascade");
    hover_ =
        std::make_unique<Px4Hover>(std::move(hover_cascade), pr.hover_point,
                                   params_.pipeline.max_rotor_thrust, params_.pipeline.sim_step);
    hover_law_ref_ = hold_reference(pr.hover_reference);
  }
}

SitlControl SitlReplica::control(double t, double dt, const SitlEstimate& est) {
  const Measurement y{est.p, est.v, est.R, est.omega};
  if (!switched_) {
    if (t < -kTimeEps) {
      // Hover mode: PX4's cascade flies; the authors' module runs (or not) and is ignored.
      if (params_.procedure.hover_integrates) law_.hover_step(t, dt, y, hover_law_ref_);
      return {};
    }
    // The first active loop (t0 of the authors' reference, CAF §0).
    switched_ = true;
    t_switch_ = t;
    pipeline_->set_step_controller({});
    if (!params_.procedure.hover_integrates) law_.init(0.0, y);
  }
  seen_ = y;
  seen_t_ = t;
  const AuthorsCodeOutput out = law_.step(t - t_switch_, dt, y);
  if (out.status != ControllerStatus::kOk && status_ == ControllerStatus::kOk) status_ = out.status;
  command_ = out.command;
  SitlControl c(out.u, out.omega_dot);
  c.thrust_normalised = out.thrust_normalised;
  c.torque_extra = out.torque_extra;
  c.torque = out.command.torque;
  return c;
}

void SitlReplica::init(double t0, const SensorTruth& truth) {
  const Measurement y{truth.p_N, truth.v_N, truth.R_NB, truth.omega_B};
  law_.init(t0, y);
  command_ = {};
  status_ = ControllerStatus::kOk;
  switched_ = hover_ == nullptr;
  t_switch_ = 0.0;
  seen_t_ = std::numeric_limits<double>::quiet_NaN();
  if (hover_) {
    // The module starts before arming (CAF §0): its states start here.
    if (params_.procedure.hover_u0) law_.set_thrust_state(*params_.procedure.hover_u0);
    hover_->init(y);
    pipeline_->set_step_controller([this](double, const SitlEstimate& e) {
      return hover_->step(Measurement{e.p, e.v, e.R, e.omega});
    });
  }
  pipeline_->init(t0, truth);
  read_ = applied_ = pipeline_->rotor_thrusts();
}

void SitlReplica::advance(double t, const SensorTruth& truth) {
  const bool step = t + kTimeEps >= pipeline_->next_step_time();
  pipeline_->advance(t, truth);
  if (hover_ && hover_->status() != ControllerStatus::kOk && status_ == ControllerStatus::kOk)
    status_ = hover_->status();
  if (!params_.one_step_latency) {
    applied_ = pipeline_->rotor_thrusts();
    return;
  }
  // jMAVSim step k: the vehicle integrates with the command read at step k - 1, then stores
  // the command read now (sitl-replica.md §1). Between steps the plant's command is held.
  if (step) {
    applied_ = read_;
    read_ = pipeline_->rotor_thrusts();
  }
}

}  // namespace dobibs::sitl
