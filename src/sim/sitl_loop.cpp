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
    guards_ = law->guards();
    channels_ = law->log_channels();
    const double mass = sc.controller.model.mass.value_or(sc.vehicle.mass);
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
      return controller_outcome(replica_->status(), guards_);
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
    scratch_.resize(y.size());
    plant_.derivative_rotors(y, replica_->rotor_commands(), wind, scratch_, &s.plant);
  }

  /// The module's loops up to the last event that went well.
  long controller_ticks() const override { return ticks_; }
  const std::vector<Channel>& log_channels() const override { return channels_; }

 private:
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
  std::vector<Channel> channels_;
  ControlCommand held_cmd_;
  ControllerLog held_log_;
  std::vector<double> scratch_, dx_;
  long ticks_ = 0;
  ReferenceSample ref_;
  double ref_t_ = std::numeric_limits<double>::quiet_NaN();
  bool ref_switched_ = false;
};

}  // namespace

std::unique_ptr<ControlLoop> make_sitl_loop(const Scenario& sc, const Plant& plant,
                                            const LoopOptions& options) {
  return std::make_unique<SitlLoop>(sc, plant, options);
}

}  // namespace dobibs
