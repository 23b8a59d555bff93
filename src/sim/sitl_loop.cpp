// The SITL replica as a control loop: the replica's pipeline (sensors, estimators, the law in
// its module, the output module and the mixer; sitl/replica.hpp) between the plant's true state
// and per-rotor thrust commands, with the pipeline's events as the loop's events. The plant
// integrates with the rotor commands held from one event to the next.
#include <cmath>
#include <limits>
#include <optional>

#include "dobibs/core/closed_loop.hpp"
#include "dobibs/core/random.hpp"
#include "dobibs/sitl/replica.hpp"
#include "loops.hpp"

namespace dobibs {

namespace {

/// PX4's cascade of the procedure: the px4 controller ticked on every simulator step (rate and
/// attitude loops at 1 / sim_step), the position loop at procedure.position_rate, the model's
/// mass and g as the law's (the hover thrust m g / (4 T_max) it normalises with).
std::unique_ptr<Controller> make_hover_cascade(const Scenario& sc) {
  if (!sc.sitl.procedure.enabled) return nullptr;
  ControllerParams cp = sc.controller;
  cp.select(ControllerParams::Type::kPX4);
  cp.mode = ControllerParams::Mode::kSampled;
  cp.px4() = sc.sitl.procedure.px4;
  cp.rate = 1.0 / sitl::resolved_pipeline(sc.sitl).sim_step;
  cp.loop_rates.position = sc.sitl.procedure.position_rate;
  cp.loop_rates.attitude = cp.rate;
  return make_controller(cp, sc.vehicle);
}

/// The loop's channels, in the order sample() writes them.
ChannelLayout sitl_layout() {
  ChannelLayout c;
  c.add<3>("seen_position", "m",
           "position the law was fed at its last loop: LPE's, 5 Hz low-passed (N)");
  c.add<3>("seen_velocity", "m/s",
           "velocity the law was fed at its last loop: LPE's, low-passed (N)");
  c.add<3>("seen_euler", "rad",
           "ZYX Euler angles of the attitude the law was fed at its last loop "
           "(attitude_estimator_q)");
  c.add<3>("seen_body_rate", "rad/s",
           "body rate the law was fed at its last loop: filtered gyro + bias (B)");
  c.add<1>("seen_time", "s", "time of the law's last loop (NaN before the first)");
  c.add<3>("estimate_error", "m",
           "p^ - p_d at the law's last loop: the estimate against the reference at that loop (N)");
  c.add<3>("lpe_position", "m", "LPE's position state before its output low-pass (N)");
  c.add<3>("lpe_velocity", "m/s", "LPE's velocity state before its output low-pass (N)");
  c.add<3>("lpe_accel_bias", "m/s^2", "LPE's accelerometer bias state (B)");
  c.add<1>("lpe_terrain", "m", "LPE's terrain state");
  c.add("lpe_covariance", 10, "SI",
        "diagonal of LPE's covariance P: position [m^2] (3), velocity [m^2/s^2] (3), "
        "accelerometer bias [m^2/s^4] (3), terrain [m^2]");
  c.add<3>("attitude_euler", "rad",
           "ZYX Euler angles of attitude_estimator_q's output at the sample");
  c.add<3>("attitude_rates", "rad/s", "attitude_estimator_q's published rates at the sample (B)");
  c.add<1>("gps_age", "s",
           "age of the last GPS sample LPE fused, at that fusion (fusion time - jMAVSim's "
           "sample time; NaN before the first)");
  c.add<1>("gps_state_age", "s",
           "age of the saved LPE state the last GPS residual was taken against (LPE's assumed "
           "delay, rounded up to its history; NaN before the first fusion)");
  return c;
}

class SitlLoop final : public ControlLoop {
 public:
  SitlLoop(const Scenario& sc, const Plant& plant, const LoopOptions& options)
      : plant_(plant), traj_(make_trajectory(sc.trajectory)), procedure_(sc.sitl.procedure) {
    ControllerParams cp = sc.controller;
    // The authors' code divides by whatever u it holds (2019: 2-4 N, negative for large upward
    // errors); the torque clamps decide. Only the paper's law stops at u_min.
    BacksteppingParams* bs = std::get_if<BacksteppingParams>(&cp.law);
    if (sc.sitl.code.enabled && bs) bs->min_thrust = -std::numeric_limits<double>::infinity();
    auto law = build_law(options, sc, &cp);
    law_ = law.get();
    guards_ = law->guards();
    channels_ = law->log_channels();
    const double mass = sc.controller.model.mass.value_or(sc.vehicle.mass);
    loop_channels_ = sitl_layout().channels();
    replica_ = std::make_unique<sitl::SitlReplica>(
        sc.sitl, derive_seed(sc.seed, "sitl"), std::move(law), make_trajectory(sc.trajectory),
        bs ? bs->gains.k_df : 0.0, mass, make_hover_cascade(sc), options.record_log);
  }

  double start_time() const override {
    return replica_->procedure() ? -procedure_.hover_duration : 0.0;
  }
  Vec3 start_position(const Vec3& configured) const override {
    if (!replica_->procedure()) return configured;
    if (procedure_.start) return *procedure_.start;
    const Vec3& h = procedure_.hover_point;
    return {h.x(), h.y(), -procedure_.start_height};
  }
  void start(double t0, std::span<double> y, const Vec3& wind) override {
    replica_->init(t0, truth(y.data(), wind));
  }

  double next_event_time() const override { return replica_->next_event_time(); }
  LoopOutcome on_events(double t, std::span<double> y, const Vec3& wind) override {
    if (replica_->next_event_time() > t + kLoopTimeEps) return {};
    replica_->advance(t, truth(y.data(), wind));
    if (replica_->status() != ControllerStatus::kOk)
      return controller_outcome(replica_->status(), guards_, law_);
    held_cmd_ = replica_->command();
    const auto log = replica_->log();
    held_log_.assign(log.begin(), log.end());
    ticks_ = replica_->pipeline().controller_calls();
    return {};
  }
  bool derivative(double, std::span<const double> y, const Vec3& wind,
                  std::span<double> y_dot) override {
    plant_.derivative_rotors(y, replica_->rotor_commands(), wind, y_dot);
    return true;
  }

  const ReferenceSample& reference(double t) override {
    // The procedure: the hover point before switch-on, then the trajectory shifted to the
    // first active loop; re-evaluated when t or the switch-on changes.
    const bool switched = replica_->switched_on();
    if (t != ref_t_ || switched != ref_switched_) {
      if (!replica_->procedure())
        ref_ = traj_->evaluate(t);
      else if (!switched)
        ref_ = sitl::hold_reference(procedure_.hover_point);
      else
        ref_ = traj_->evaluate(t - replica_->switch_on_time());
      ref_t_ = t;
      ref_switched_ = switched;
    }
    return ref_;
  }
  std::vector<double> breakpoints() const override { return traj_->breakpoints(); }

  void sample(double, std::span<const double> y, const Vec3& wind, TraceSample& s) override {
    s.command = held_cmd_;
    s.log = held_log_;
    seen(s);
    scratch_.resize(y.size());
    plant_.derivative_rotors(y, replica_->rotor_commands(), wind, scratch_, &s.plant);
  }

  /// The module's loops up to the last event that went well.
  long controller_ticks() const override { return ticks_; }
  const std::vector<Channel>& log_channels() const override { return channels_; }
  const std::vector<Channel>& loop_channels() const override { return loop_channels_; }

 private:
  /// What the law saw at its last loop, and the estimators now: the sample's loop channels and
  /// its estimate error p^ - p_d (against the reference at that loop).
  void seen(TraceSample& s) {
    const Measurement& m = replica_->seen();
    const double t_seen = replica_->seen_time();
    const sitl::SitlPipeline& pl = replica_->pipeline();
    Vec3 e = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    if (std::isfinite(t_seen) && replica_->switched_on()) {
      const double t_ref = replica_->procedure() ? t_seen - replica_->switch_on_time() : t_seen;
      e = m.p - traj_->evaluate(t_ref).d[0];
    }
    s.estimate_error = e;
    auto& out = s.loop_log;
    out.clear();
    auto put = [&out](const auto& v) {
      for (Eigen::Index k = 0; k < v.size(); ++k) out.push_back(v[k]);
    };
    put(m.p);
    put(m.v);
    put(euler_zyx(m.R));
    put(m.omega);
    out.push_back(t_seen);
    put(e);
    const auto& x = pl.lpe().state();
    put(x);  // p, v, accelerometer bias, terrain (LocalPositionEstimator's order)
    put(pl.lpe().covariance().diagonal());
    put(euler_zyx(pl.attitude().quaternion().toRotationMatrix()));
    put(pl.attitude().rates());
    out.push_back(pl.gps_age_at_fusion());
    const sitl::LpeCorrection& g = pl.lpe().last_gps_correction();
    out.push_back(g.applied ? g.delay_used : std::numeric_limits<double>::quiet_NaN());
  }

  /// p, v, a_N (the plant derivative at t under the held rotor commands), R_NB, omega_B.
  sitl::SensorTruth truth(const double* y, const Vec3& wind) {
    const Measurement m = measurement_from_state(y);
    dx_.resize(static_cast<std::size_t>(plant_.layout().size()));
    plant_.derivative_rotors({y, dx_.size()}, replica_->rotor_commands(), wind, dx_);
    sitl::SensorTruth s;
    s.p_N = m.p;
    s.v_N = m.v;
    s.a_N = Eigen::Map<const Vec3>(dx_.data() + PlantLayout::kV);
    s.R_NB = m.R;
    s.omega_B = m.omega;
    return s;
  }

  const Plant& plant_;
  std::unique_ptr<Trajectory> traj_;
  sitl::ProcedureParams procedure_;
  std::unique_ptr<sitl::SitlReplica> replica_;
  std::vector<RunGuard> guards_;
  const Controller* law_ = nullptr;  ///< the law inside the replica (why it failed)
  std::vector<Channel> channels_, loop_channels_;
  ControlCommand held_cmd_;
  ControllerLog held_log_;
  std::vector<double> scratch_, dx_;
  long ticks_ = 0;
  ReferenceSample ref_;
  double ref_t_ = std::numeric_limits<double>::quiet_NaN();
  bool ref_switched_ = false;
};

}  // namespace

std::vector<Channel> sitl_loop_channels() { return sitl_layout().channels(); }

std::unique_ptr<ControlLoop> make_sitl_loop(const Scenario& sc, const Plant& plant,
                                            const LoopOptions& options) {
  return std::make_unique<SitlLoop>(sc, plant, options);
}

}  // namespace dobibs
