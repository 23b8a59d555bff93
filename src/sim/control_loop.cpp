// The continuous and the sampled control loops (docs/model.md, "Execution modes"): the law, the
// reference and the sensor suite, with the sensors' sample streams as events; the sampled loop
// also ticks the law at controller.rate and holds its command.
#include <cassert>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "dobibs/core/closed_loop.hpp"
#include "dobibs/core/random.hpp"
#include "dobibs/core/sensors.hpp"
#include "loops.hpp"

namespace dobibs {

std::string guard_reason(const std::vector<RunGuard>& guards) {
  std::string r;
  for (const auto& g : guards) r += (r.empty() ? "" : "; ") + g.name + ": " + g.description;
  return r.empty() ? "controller law undefined at this state" : r;
}

LoopOutcome controller_outcome(ControllerStatus st, const std::vector<RunGuard>& guards,
                               const Controller* law) {
  if (st == ControllerStatus::kNonFiniteInput)
    return {RunStatus::kNonFinite, "controller input not finite"};
  if (st == ControllerStatus::kLawError)
    return {RunStatus::kControllerError,
            law ? "controller '" + law->name() + "': " + law->error_message() : "controller error"};
  return {RunStatus::kControllerGuard, guard_reason(guards)};
}

std::unique_ptr<Controller> build_law(const LoopOptions& options, const Scenario& sc,
                                      const ControllerParams* params) {
  const ControllerParams& p = params ? *params : sc.controller;
  auto law = options.make_controller ? options.make_controller(p, sc.vehicle)
                                     : make_controller(p, sc.vehicle);
  if (!law) throw std::logic_error("the controller factory built no law");
  return law;
}

std::vector<Channel> loop_channels(const Scenario& sc) {
  if (sc.sitl.enabled) return sitl_loop_channels();
  return {};
}

std::unique_ptr<ControlLoop> make_control_loop(const Scenario& sc, const Plant& plant,
                                               const LoopOptions& options) {
  if (sc.sitl.enabled) return make_sitl_loop(sc, plant, options);
  if (sc.controller.mode == ControllerParams::Mode::kContinuous)
    return make_continuous_loop(sc, plant, options);
  return make_sampled_loop(sc, plant, options);
}

namespace {

/// A periodic stream of events: t_k = offset + k / rate.
struct Stream {
  enum class Kind { kSample, kVisible, kTick };
  Kind kind;
  double rate;
  double offset;
  long k;
  int channel;
  double next() const { return offset + static_cast<double>(k) / rate; }
};

/// What the continuous and the sampled loops share: the law, the reference, the sensors and
/// their sample streams.
class SensedLoop : public ControlLoop {
 public:
  SensedLoop(const Scenario& sc, const Plant& plant, const LoopOptions& options)
      : plant_(plant),
        ctrl_(build_law(options, sc)),
        traj_(make_trajectory(sc.trajectory)),
        sensors_(sc.sensors, derive_seed(sc.seed, "sensors")),
        n_plant_(plant.layout().size()),
        n_ctrl_(ctrl_->state_size()),
        guards_(ctrl_->guards()) {
    if (options.record_log) log_.emplace(ctrl_->log_layout());
  }

  double next_event_time() const override {
    double t = std::numeric_limits<double>::infinity();
    for (const auto& s : streams_) t = std::min(t, s.next());
    return t;
  }
  const ReferenceSample& reference(double t) override {
    // One evaluation per distinct t: a stop's tick, state check and output sample share it.
    if (t != ref_t_) {
      ref_ = traj_->evaluate(t);
      ref_t_ = t;
    }
    return ref_;
  }
  std::vector<double> breakpoints() const override { return traj_->breakpoints(); }
  const std::vector<Channel>& log_channels() const override { return ctrl_->log_channels(); }

 protected:
  /// The streams of the sampled sensor channels; the visible-at streams of delayed channels
  /// when `visible` (continuous mode: the held measurement changes when a sample shows).
  void add_sensor_streams(bool visible) {
    for (int c = 0; c < SensorSuite::kChannels; ++c) {
      if (!sensors_.sampled(c)) continue;
      const double rate = 1.0 / sensors_.period(c);
      streams_.push_back({Stream::Kind::kSample, rate, 0.0, 0, c});
      if (visible && sensors_.delay(c) > 0)
        streams_.push_back({Stream::Kind::kVisible, rate, sensors_.delay(c), 0, c});
    }
  }
  /// Handles the due streams of one kind at t; false when a tick ended the run.
  template <class OnTick>
  bool process(Stream::Kind kind, double t, const double* y, OnTick&& on_tick) {
    std::optional<Measurement> truth;  // the true state, read once for every channel sampled
    for (auto& s : streams_) {
      if (s.kind != kind || s.next() > t + kLoopTimeEps) continue;
      if (kind == Stream::Kind::kSample) {
        if (!truth) truth = measurement_from_state(y);
        sensors_.sample(s.channel, t, *truth);
      }
      if (kind == Stream::Kind::kTick && !on_tick()) return false;
      ++s.k;
    }
    return true;
  }
  /// The log of one evaluation into `log`, checked against the law's declaration.
  void check_log(const ChannelValues& log) const {
    if (!log.complete()) log_contract_violation(*ctrl_, log);
  }
  static void copy_log(const std::optional<ChannelValues>& log, TraceSample& s) {
    if (log)
      s.log.assign(log->values().begin(), log->values().end());
    else
      s.log.clear();
  }

  const Plant& plant_;
  std::unique_ptr<Controller> ctrl_;
  std::unique_ptr<Trajectory> traj_;
  SensorSuite sensors_;
  int n_plant_, n_ctrl_;
  std::vector<RunGuard> guards_;
  std::vector<Stream> streams_;
  std::optional<ChannelValues> log_;
  ReferenceSample ref_;
  double ref_t_ = std::numeric_limits<double>::quiet_NaN();
};

/// The law ticked at controller.rate on the sensors' measurement, its command held between
/// ticks (zero-order hold); its own state advanced per tick by forward Euler or AB2 (a law of
/// kDerivative), or set to the next state it computes (kNextState).
class SampledLoop final : public SensedLoop {
 public:
  SampledLoop(const Scenario& sc, const Plant& plant, const LoopOptions& options)
      : SensedLoop(sc, plant, options),
        h_(1.0 / sc.controller.rate),
        ab2_(sc.controller.discretisation == ControllerParams::Discretisation::kAdamsBashforth2),
        rate_(sc.controller.rate),
        rotors_(plant.layout().rotors) {
    if (log_) tick_log_.emplace(ctrl_->log_layout());
    if (rotors_) held_rotors_ = plant_.rotor_thrust_commands({});
  }

  void start(double, std::span<double> y, const Vec3&) override {
    xc_.assign(static_cast<std::size_t>(n_ctrl_), 0.0);
    xc_dot_.assign(xc_.size(), 0.0);
    ctrl_->initial_state(0.0, measurement_from_state(y.data()), xc_);
    add_sensor_streams(false);
    streams_.push_back({Stream::Kind::kTick, rate_, 0.0, 0, -1});
  }

  LoopOutcome on_events(double t, std::span<double> y, const Vec3&) override {
    process(Stream::Kind::kSample, t, y.data(), [] { return true; });
    LoopOutcome out;
    process(Stream::Kind::kTick, t, y.data(), [&] {
      out = tick(t, y.data());
      return out.ok();
    });
    return out;
  }

  bool derivative(double, std::span<const double> y, const Vec3& wind,
                  std::span<double> y_dot) override {
    plant_derivative(y, wind, y_dot, nullptr);
    return true;
  }

  void sample(double, std::span<const double> y, const Vec3& wind, TraceSample& s) override {
    s.command = held_cmd_;
    copy_log(log_, s);
    scratch_.resize(y.size());
    plant_derivative(y, wind, scratch_, &s.plant);
  }

  long controller_ticks() const override { return ticks_; }

 private:
  /// The plant under the held command: its rotor commands with the rotor model.
  void plant_derivative(std::span<const double> y, const Vec3& wind, std::span<double> y_dot,
                        PlantOutputs* out) const {
    if (rotors_)
      plant_.derivative_rotor_commands(y, held_rotors_, wind, y_dot, out);
    else
      plant_.derivative(y, {held_cmd_.thrust, held_cmd_.torque}, wind, y_dot, out);
  }

  LoopOutcome tick(double t, const double* y) {
    const Measurement m = sensors_.read(t, measurement_from_state(y));
    const ReferenceSample& ref = reference(t);
    ControlCommand cmd;
    ChannelValues* log = tick_log_ ? &*tick_log_ : nullptr;
    if (log) log->begin();
    const auto st = ctrl_->evaluate(t, m, ref, xc_, xc_dot_, cmd, log);
    ++ticks_;
    if (log) check_log(*log);
    // A failed tick leaves the held command and log as they were (the last sample shows them).
    if (st != ControllerStatus::kOk) return controller_outcome(st, guards_, ctrl_.get());
    held_cmd_ = cmd;
    // The rotors' share of the held command, allocated once per tick (not per RHS call).
    if (rotors_) held_rotors_ = plant_.rotor_thrust_commands({cmd.thrust, cmd.torque});
    if (log) std::swap(*log_, *tick_log_);
    if (ctrl_->state_update() == StateUpdate::kNextState) {
      // A discrete law computed its next state itself (filters, held set-points).
      xc_ = xc_dot_;
      ctrl_->project_state(xc_);
      return {};
    }
    // Discretisation of the controller's states (docs/model.md): forward Euler as in PX4, or
    // second-order Adams-Bashforth, on the tick period h.
    const bool ab2 = ab2_ && have_prev_;
    for (std::size_t i = 0; i < xc_.size(); ++i)
      xc_[i] += h_ * (ab2 ? 1.5 * xc_dot_[i] - 0.5 * xc_dot_prev_[i] : xc_dot_[i]);
    xc_dot_prev_ = xc_dot_;
    have_prev_ = true;
    ctrl_->project_state(xc_);
    return {};
  }

  double h_;
  bool ab2_;
  double rate_;
  std::vector<double> xc_, xc_dot_, xc_dot_prev_;
  bool have_prev_ = false;
  bool rotors_;
  ControlCommand held_cmd_;
  RotorVector held_rotors_;
  std::optional<ChannelValues> tick_log_;  ///< the tick's log, the held one once it succeeds
  std::vector<double> scratch_;
  long ticks_ = 0;
};

/// The law's states join the integrator and the law is evaluated in the right-hand side, on
/// the truth for exact sensor channels and on the held samples for sampled ones.
class ContinuousLoop final : public SensedLoop {
 public:
  ContinuousLoop(const Scenario& sc, const Plant& plant, const LoopOptions& options)
      : SensedLoop(sc, plant, options) {}

  int integrated_size() const override { return n_ctrl_; }

  void start(double, std::span<double> y, const Vec3&) override {
    const std::span<double> xc = y.subspan(static_cast<std::size_t>(n_plant_));
    ctrl_->initial_state(0.0, measurement_from_state(y.data()), xc);
    held_meas_ = measurement_from_state(y.data());
    add_sensor_streams(true);
  }

  void project(std::span<double> y) override {
    ctrl_->project_state(y.subspan(static_cast<std::size_t>(n_plant_)));
  }

  LoopOutcome on_events(double t, std::span<double> y, const Vec3&) override {
    process(Stream::Kind::kSample, t, y.data(), [] { return true; });
    process(Stream::Kind::kVisible, t, y.data(), [] { return true; });
    if (!sensors_.exact()) held_meas_ = sensors_.read(t, measurement_from_state(y.data()));
    return {};
  }

  bool derivative(double t, std::span<const double> y, const Vec3& wind,
                  std::span<double> y_dot) override {
    // A law that failed (at a sample's evaluation with its log, say) ends the run here.
    if (!failure_.ok()) return false;
    const ClosedLoop loop{plant_, *ctrl_, *traj_, wind};
    const Measurement m = measure(y.data());
    // Guards (e.g. u <= u_min) are caught by root functions; a non-finite input makes the
    // step fail. The reference is shared by the calls at one t (a Runge-Kutta pair's last
    // stages, the first stage after a restart, the sample recorded there).
    const ControllerStatus st =
        loop.derivative(t, y, y_dot, &m, nullptr, nullptr, nullptr, &reference(t));
    if (st == ControllerStatus::kLawError && failure_.ok())
      failure_ = controller_outcome(st, guards_, ctrl_.get());
    return st != ControllerStatus::kNonFiniteInput && st != ControllerStatus::kLawError;
  }
  LoopOutcome failure() const override { return failure_; }

  int root_count() const override { return static_cast<int>(guards_.size()); }
  void roots(std::span<const double> y, std::span<double> g) const override {
    if (!guards_.empty()) ctrl_->guard_values(y.subspan(static_cast<std::size_t>(n_plant_)), g);
  }
  LoopOutcome root_outcome() const override {
    return {RunStatus::kControllerGuard, guard_reason(guards_)};
  }

  void sample(double t, std::span<const double> y, const Vec3& wind, TraceSample& s) override {
    const ClosedLoop loop{plant_, *ctrl_, *traj_, wind};
    const Measurement m = measure(y.data());
    scratch_.resize(y.size());
    ChannelValues* log = log_ ? &*log_ : nullptr;
    if (log) log->begin();
    const ControllerStatus st =
        loop.derivative(t, y, scratch_, &m, &s.command, log, &s.plant, &reference(t));
    if (st == ControllerStatus::kLawError && failure_.ok())
      failure_ = controller_outcome(st, guards_, ctrl_.get());
    else if (log)
      check_log(*log);
    copy_log(log_, s);
  }

  long controller_ticks() const override { return 0; }

 private:
  LoopOutcome failure_;  ///< the law's first error (it ends the run)

  /// Sampled channels are held from the last stop, exact ones follow y.
  Measurement measure(const double* y) const {
    Measurement m = measurement_from_state(y);
    if (sensors_.exact()) return m;
    if (sensors_.sampled(SensorSuite::kPosition)) m.p = held_meas_.p;
    if (sensors_.sampled(SensorSuite::kVelocity)) m.v = held_meas_.v;
    if (sensors_.sampled(SensorSuite::kAttitude)) m.R = held_meas_.R;
    if (sensors_.sampled(SensorSuite::kBodyRate)) m.omega = held_meas_.omega;
    return m;
  }

  Measurement held_meas_;
  std::vector<double> scratch_;
};

}  // namespace

std::unique_ptr<ControlLoop> make_sampled_loop(const Scenario& sc, const Plant& plant,
                                               const LoopOptions& options) {
  return std::make_unique<SampledLoop>(sc, plant, options);
}

std::unique_ptr<ControlLoop> make_continuous_loop(const Scenario& sc, const Plant& plant,
                                                  const LoopOptions& options) {
  return std::make_unique<ContinuousLoop>(sc, plant, options);
}

}  // namespace dobibs
