#include "dobibs/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "dobibs/core/closed_loop.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/core/random.hpp"
#include "dobibs/core/sensors.hpp"
#include "dobibs/core/wind.hpp"
#include "dobibs/sim/sitl_hook.hpp"

namespace dobibs {

const char* to_string(RunStatus s) {
  switch (s) {
    case RunStatus::kOk:
      return "ok";
    case RunStatus::kSolverFailure:
      return "solver_failure";
    case RunStatus::kNonFinite:
      return "non_finite";
    case RunStatus::kControllerGuard:
      return "controller_guard";
    case RunStatus::kTiltLimit:
      return "tilt_limit";
    case RunStatus::kGround:
      return "ground";
    case RunStatus::kDiverged:
      return "diverged";
    case RunStatus::kInterrupted:
      return "interrupted";
  }
  return "?";
}

namespace {

// Two event times closer than this are the same instant (all grids are multiples of >= 1e-6 s).
constexpr double kTimeEps = 1e-9;

/// A periodic stream of stop times: t_k = offset + k / rate.
struct Stream {
  enum class Kind { kWind = 0, kSample = 1, kVisible = 2, kTick = 3 };
  Kind kind;
  double rate;
  double offset;
  long k;
  int channel;
  double next() const { return offset + static_cast<double>(k) / rate; }
};

class Run {
 public:
  Run(const Scenario& sc, SampleSink* sink, const std::atomic<bool>* cancel)
      : sc_(sc),
        sink_(sink),
        cancel_(cancel ? cancel : &interrupt_flag()),
        plant_(sc.vehicle, sc.actuator, sc.disturbance),
        ctrl_(make_controller(sc.controller, sc.vehicle)),
        traj_(make_trajectory(sc.trajectory)),
        wind_(sc.wind, derive_seed(sc.seed, "wind")),
        sensors_(sc.sensors, derive_seed(sc.seed, "sensors")),
        sitl_(SitlHook::make(sc)),
        continuous_(sc.controller.mode == ControllerParams::Mode::kContinuous),
        n_plant_(plant_.layout().size()),
        n_ctrl_(ctrl_->state_size()),
        n_(n_plant_ + (continuous_ ? n_ctrl_ : 0)),
        guards_(ctrl_->guards()),
        metrics_(sc.metrics.window_start, sc.metrics.window_end.value_or(sc.duration),
                 sc.actuator.model == ActuatorParams::Model::kRotors ? sc.actuator.max_rotor_thrust
                                                                     : 0.0),
        solver_(make_integrator(n_, sc.integrator, &Run::rhs, this,
                                kPlantRoots + static_cast<int>(guards_.size()), &Run::roots,
                                absolute_tolerances())) {
    result_.controller_channels = ctrl_->log_channels();
  }

  RunResult execute();

 private:
  static int rhs(double t, const double* y, double* ydot, void* self);
  std::vector<double> absolute_tolerances() const {
    std::vector<double> a(n_, sc_.integrator.atol);
    if (plant_.layout().rotors)
      for (int i = 0; i < 4; ++i) a[PlantLayout::kF + i] = sc_.integrator.atol_rotor;
    return a;
  }
  static int roots(double t, const double* y, double* g, void* self);
  static constexpr int kPlantRoots = 2;  // tilt limit, ground; then the controller's guards
  std::string guard_reason() const {
    std::string r;
    for (const auto& g : guards_) r += (r.empty() ? "" : "; ") + g.name + ": " + g.description;
    return r.empty() ? "controller law undefined at this state" : r;
  }

  Measurement truth(const double* y) const { return measurement_from_state(y); }
  /// Continuous mode: sampled channels are held from the last stop, exact ones follow y.
  Measurement measure(const double* y) const {
    Measurement m = truth(y);
    if (sensors_.exact()) return m;
    if (sensors_.sampled(SensorSuite::kPosition)) m.p = held_meas_.p;
    if (sensors_.sampled(SensorSuite::kVelocity)) m.v = held_meas_.v;
    if (sensors_.sampled(SensorSuite::kAttitude)) m.R = held_meas_.R;
    if (sensors_.sampled(SensorSuite::kBodyRate)) m.omega = held_meas_.omega;
    return m;
  }
  /// p_d and its derivatives at t, evaluated once per distinct t (a stop's tick, state check
  /// and output sample share one evaluation).
  const ReferenceSample& reference(double t) {
    // The replica's procedure: the hover point before switch-on, then the trajectory shifted
    // to the first active loop (SitlHook::reference).
    const bool switched = sitl_ && sitl_->switched_on();
    if (t != ref_t_ || switched != ref_switched_) {
      ref_ = sitl_ ? sitl_->reference(t, *traj_) : traj_->evaluate(t);
      ref_t_ = t;
      ref_switched_ = switched;
    }
    return ref_;
  }
  double next_event_time() const;
  bool process_events(double t);
  bool tick(double t);
  void record(double t, const double* y);
  bool bad_sample_ = false;  // a recorded sample held a non-finite value: the run ends there
  void fail(RunStatus s, std::string reason, double t) {
    if (result_.status != RunStatus::kOk) return;
    result_.status = s;
    result_.reason = std::move(reason);
    result_.t_end = t;
  }
  bool cancelled() const { return cancel_->load(std::memory_order_relaxed); }
  bool check_state(double t, const double* y);
  bool handle(Integrator::Outcome o);

  const Scenario& sc_;
  SampleSink* sink_;
  const std::atomic<bool>* cancel_;
  Plant plant_;
  std::unique_ptr<Controller> ctrl_;
  std::unique_ptr<Trajectory> traj_;
  WindProcess wind_;
  SensorSuite sensors_;
  std::unique_ptr<SitlHook> sitl_;  // the SITL replica's pipeline, or null
  bool continuous_;
  int n_plant_, n_ctrl_, n_;
  std::vector<RunGuard> guards_;
  MetricsAccumulator metrics_;
  std::unique_ptr<Integrator> solver_;
  std::vector<Stream> streams_;
  std::vector<double> breakpoints_;
  std::vector<double> y_;                          // full state at stop times
  std::vector<double> xc_, xc_dot_, xc_dot_prev_;  // sampled mode controller state
  bool have_prev_ = false;
  ControlCommand held_cmd_;
  ControllerLog held_log_;
  Measurement held_meas_;
  std::vector<double> scratch_;
  ReferenceSample ref_;
  double ref_t_ = std::numeric_limits<double>::quiet_NaN();
  bool ref_switched_ = false;
  RunResult result_;
};

int Run::rhs(double t, const double* y, double* ydot, void* self) {
  auto& r = *static_cast<Run*>(self);
  // An interrupt stops a long solver call between two evaluations: an unrecoverable RHS
  // failure makes CVODE/ARKODE return at once; handle() reports it as interrupted.
  if (r.cancelled()) return -1;
  const std::span<const double> ys(y, static_cast<size_t>(r.n_));
  const std::span<double> yd(ydot, static_cast<size_t>(r.n_));
  if (r.continuous_) {
    const ClosedLoop loop{r.plant_, *r.ctrl_, *r.traj_, r.wind_.current()};
    const Measurement m = r.measure(y);
    // Guards (e.g. u <= u_min) are caught by root functions; a non-finite input makes the
    // step fail.
    if (loop.derivative(t, ys, yd, &m) == ControllerStatus::kNonFiniteInput) return 1;
  } else if (r.sitl_) {
    r.plant_.derivative_rotors(ys, r.sitl_->rotor_commands(), r.wind_.current(), yd);
  } else {
    r.plant_.derivative(ys, ActuatorInput{r.held_cmd_.thrust, r.held_cmd_.torque},
                        r.wind_.current(), yd);
  }
  for (int i = 0; i < r.n_; ++i)
    if (!std::isfinite(ydot[i])) return 1;
  return 0;
}

int Run::roots(double, const double* y, double* g, void* self) {
  auto& r = *static_cast<Run*>(self);
  const double* q = y + PlantLayout::kQ;
  const double qn2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  const double b3z = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]) / qn2;  // n3^T R n3
  g[0] = b3z - std::cos(r.sc_.limits.max_tilt);
  g[1] = r.sc_.limits.ground_z ? *r.sc_.limits.ground_z - y[PlantLayout::kP + 2] : 1.0;
  // The controller's guards act on its states, which are in y only in continuous mode (in
  // sampled mode they are checked at the tick).
  const auto ng = r.guards_.size();
  if (r.continuous_ && ng > 0)
    r.ctrl_->guard_values({y + r.n_plant_, static_cast<size_t>(r.n_ctrl_)}, {g + kPlantRoots, ng});
  else
    std::fill(g + kPlantRoots, g + kPlantRoots + ng, 1.0);
  return 0;
}

double Run::next_event_time() const {
  double t = sc_.duration;
  for (const auto& s : streams_) t = std::min(t, s.next());
  for (double b : breakpoints_) t = std::min(t, b);
  if (sitl_) t = std::min(t, sitl_->next_event_time());
  return t;
}

bool Run::tick(double t) {
  const Measurement m = sensors_.read(t, truth(y_.data()));
  const ReferenceSample& ref = reference(t);
  ControlCommand cmd;
  ControllerLog log;
  const auto st = ctrl_->evaluate(t, m, ref, xc_, xc_dot_, cmd, &log);
  ++result_.controller_ticks;
  if (st == ControllerStatus::kNonFiniteInput) {
    fail(RunStatus::kNonFinite, "controller input not finite", t);
    return false;
  }
  if (st == ControllerStatus::kGuardViolated) {
    fail(RunStatus::kControllerGuard, guard_reason(), t);
    return false;
  }
  held_cmd_ = cmd;
  held_log_ = std::move(log);
  if (ctrl_->state_update() == StateUpdate::kNextState) {
    // A discrete law computed its next state itself (filters, held set-points).
    xc_ = xc_dot_;
    ctrl_->project_state(xc_);
    return true;
  }
  // Discretisation of the controller's states (docs/model.md): forward Euler as in PX4, or
  // second-order Adams-Bashforth, on the tick period h.
  const double h = 1.0 / sc_.controller.rate;
  const bool ab2 =
      sc_.controller.discretisation == ControllerParams::Discretisation::kAdamsBashforth2 &&
      have_prev_;
  for (int i = 0; i < n_ctrl_; ++i)
    xc_[i] += h * (ab2 ? 1.5 * xc_dot_[i] - 0.5 * xc_dot_prev_[i] : xc_dot_[i]);
  xc_dot_prev_ = xc_dot_;
  have_prev_ = true;
  ctrl_->project_state(xc_);
  return true;
}

bool Run::process_events(double t) {
  // Order at one instant: the wind steps, sensors sample, delayed samples become visible,
  // then the controller ticks on what is visible.
  for (int kind = 0; kind <= 3; ++kind) {
    for (auto& s : streams_) {
      if (static_cast<int>(s.kind) != kind || s.next() > t + kTimeEps) continue;
      switch (s.kind) {
        case Stream::Kind::kWind:
          wind_.step();
          break;
        case Stream::Kind::kSample:
          sensors_.sample(s.channel, t, truth(y_.data()));
          break;
        case Stream::Kind::kVisible:
          break;
        case Stream::Kind::kTick:
          if (!tick(t)) return false;
          break;
      }
      ++s.k;
    }
    if (kind == 2 && continuous_ && !sensors_.exact())
      held_meas_ = sensors_.read(t, truth(y_.data()));
  }
  // The SITL replica after the wind step (jMAVSim: wind, then MAVLink I/O, then the vehicle).
  if (sitl_ && sitl_->next_event_time() <= t + kTimeEps) {
    const ControllerStatus st = sitl_->advance(t, plant_, y_.data(), wind_.current());
    if (st != ControllerStatus::kOk) {
      if (st == ControllerStatus::kNonFiniteInput)
        fail(RunStatus::kNonFinite, "controller input not finite", t);
      else
        fail(RunStatus::kControllerGuard, guard_reason(), t);
      return false;
    }
    held_cmd_ = sitl_->command();
    held_log_ = sitl_->log();
    result_.controller_ticks = sitl_->controller_calls();
  }
  breakpoints_.erase(std::remove_if(breakpoints_.begin(), breakpoints_.end(),
                                    [&](double b) { return b <= t + kTimeEps; }),
                     breakpoints_.end());
  return true;
}

/// The first recorded quantity of a sample that is not finite, or nullptr.
const char* non_finite_part(const TraceSample& s) {
  if (!s.wind.allFinite()) return "wind";
  if (!std::isfinite(s.command.thrust) || !s.command.torque.allFinite()) return "command";
  for (const auto& d : s.ref.d)
    if (!d.allFinite()) return "reference";
  if (!s.plant.rotor_command.allFinite() || !s.plant.rotor_thrust.allFinite() ||
      !std::isfinite(s.plant.thrust) || !s.plant.torque.allFinite() || !s.plant.d_f.allFinite())
    return "plant output";
  if (!s.euler.allFinite() || !s.q.allFinite()) return "attitude";
  for (double v : s.log)
    if (!std::isfinite(v)) return "controller log";
  return nullptr;
}

void Run::record(double t, const double* y) {
  TraceSample s;
  s.t = t;
  const Measurement tr = truth(y);
  s.p = tr.p;
  s.v = tr.v;
  s.omega = tr.omega;
  s.q = Eigen::Map<const Vec4>(y + PlantLayout::kQ).normalized();
  s.euler = euler_zyx(tr.R);
  s.ref = reference(t);
  s.wind = wind_.current();
  scratch_.resize(n_);
  if (continuous_) {
    const ClosedLoop loop{plant_, *ctrl_, *traj_, s.wind};
    const Measurement m = measure(y);
    loop.derivative(t, {y, static_cast<size_t>(n_)}, scratch_, &m, &s.command, &s.log, &s.plant);
  } else {
    s.command = held_cmd_;
    s.log = held_log_;
    if (sitl_)
      plant_.derivative_rotors({y, static_cast<size_t>(n_plant_)}, sitl_->rotor_commands(), s.wind,
                               scratch_, &s.plant);
    else
      plant_.derivative({y, static_cast<size_t>(n_plant_)}, {s.command.thrust, s.command.torque},
                        s.wind, scratch_, &s.plant);
  }
  s.state = {y, static_cast<size_t>(n_)};
  metrics_.on_sample(s);
  if (sink_) sink_->on_sample(s);
  // A recorded value that is not finite (a wind or command that overflowed while the state
  // stayed finite) ends the run: its outputs would not be a valid result with status ok.
  if (const char* what = non_finite_part(s); what && result_.status == RunStatus::kOk) {
    fail(RunStatus::kNonFinite, std::string("recorded ") + what + " not finite", t);
    bad_sample_ = true;
  }
}

bool Run::check_state(double t, const double* y) {
  for (int i = 0; i < n_; ++i) {
    if (!std::isfinite(y[i])) {
      fail(RunStatus::kNonFinite, "state not finite", t);
      return false;
    }
  }
  const Vec3 e = Eigen::Map<const Vec3>(y) - reference(t).d[0];
  if (e.norm() > sc_.limits.max_position_error) {
    fail(RunStatus::kDiverged, "||p - p_d|| = " + std::to_string(e.norm()) + " m", t);
    return false;
  }
  return true;
}

bool Run::handle(Integrator::Outcome o) {
  const double t = solver_->time();
  switch (o) {
    case Integrator::Outcome::kReachedTout:
    case Integrator::Outcome::kReachedStop:
      return check_state(t, solver_->state().data());
    case Integrator::Outcome::kRoot: {
      const auto r = solver_->roots();
      if (r[0])
        fail(RunStatus::kTiltLimit, "tilt beyond " + std::to_string(sc_.limits.max_tilt) + " rad",
             t);
      else if (r[1])
        fail(RunStatus::kGround, "vehicle below ground", t);
      else
        fail(RunStatus::kControllerGuard, guard_reason(), t);
      return false;
    }
    case Integrator::Outcome::kFailure: {
      if (cancelled()) {
        fail(RunStatus::kInterrupted, "interrupted", t);
        return false;
      }
      const auto y = solver_->state();
      const bool finite =
          std::all_of(y.begin(), y.end(), [](double v) { return std::isfinite(v); });
      fail(finite ? RunStatus::kSolverFailure : RunStatus::kNonFinite, solver_->failure_message(),
           t);
      return false;
    }
  }
  return false;
}

RunResult Run::execute() {
  const auto& ic = sc_.initial;
  // The replica's procedure starts before switch-on (t0 < 0) from its own start position.
  const double t0 = sitl_ ? sitl_->start_time() : 0.0;
  y_.assign(n_, 0.0);
  // Hover before switch-on: rotors at the plant's hover thrust m g / 4 each.
  plant_.make_state(sitl_ ? sitl_->start_position(ic.position) : ic.position, ic.velocity,
                    rotation_from_euler_zyx(ic.euler), ic.body_rate, ActuatorInput{}, y_);
  if (plant_.layout().rotors)
    for (int i = 0; i < 4; ++i)
      y_[PlantLayout::kF + i] =
          std::min(sc_.vehicle.mass * sc_.vehicle.gravity / 4.0, sc_.actuator.max_rotor_thrust);
  xc_.assign(n_ctrl_, 0.0);
  xc_dot_.assign(n_ctrl_, 0.0);
  ctrl_->initial_state(0.0, truth(y_.data()), xc_);
  if (continuous_) std::copy(xc_.begin(), xc_.end(), y_.begin() + n_plant_);
  held_meas_ = truth(y_.data());

  // Stop-time streams.
  if (wind_.is_stochastic())
    streams_.push_back({Stream::Kind::kWind, 1.0 / sc_.wind.step, t0, 1, -1});
  for (int c = 0; c < SensorSuite::kChannels; ++c) {
    if (sitl_ || !sensors_.sampled(c)) continue;  // the replica has its own sensors
    const double rate = 1.0 / sensors_.period(c);
    streams_.push_back({Stream::Kind::kSample, rate, 0.0, 0, c});
    if (continuous_ && sensors_.delay(c) > 0)
      streams_.push_back({Stream::Kind::kVisible, rate, sensors_.delay(c), 0, c});
  }
  if (sitl_)
    sitl_->init(t0, plant_, y_.data(), wind_.current());
  else if (!continuous_)
    streams_.push_back({Stream::Kind::kTick, sc_.controller.rate, 0.0, 0, -1});
  for (double b : traj_->breakpoints())
    if (b > kTimeEps && b < sc_.duration - kTimeEps) breakpoints_.push_back(b);

  const double out_rate = sc_.output.rate;
  long out_k = static_cast<long>(std::ceil(t0 * out_rate - 1e-9));  // samples at k / rate
  auto out_time = [&](long k) { return static_cast<double>(k) / out_rate; };
  auto record_due = [&](double t, const double* y) {
    while (!bad_sample_ && out_time(out_k) <= t + kTimeEps &&
           out_time(out_k) <= sc_.duration + kTimeEps) {
      record(out_time(out_k), y);
      ++out_k;
    }
  };

  double t = t0;
  if (!process_events(t0)) {
    record(t0, y_.data());
    result_.stats = solver_->stats();
    return result_;
  }
  solver_->reinit(t0, y_);
  record_due(t0, y_.data());
  bool alive = true;
  while (alive && !bad_sample_ && t < sc_.duration - kTimeEps) {
    if (cancelled()) {
      fail(RunStatus::kInterrupted, "interrupted", t);
      break;
    }
    const double t_next = next_event_time();
    while (alive && out_time(out_k) < t_next - kTimeEps) {
      if (cancelled()) {
        fail(RunStatus::kInterrupted, "interrupted", solver_->time());
        alive = false;
        break;
      }
      alive = handle(solver_->advance(out_time(out_k), t_next));
      if (alive) {
        record(out_time(out_k), solver_->state().data());
        ++out_k;
        alive = !bad_sample_;
      }
    }
    if (alive && solver_->time() < t_next - kTimeEps)
      alive = handle(solver_->advance(t_next, t_next));
    if (!alive) break;
    t = t_next;
    const auto y = solver_->state();
    std::copy(y.begin(), y.end(), y_.begin());
    if (t >= sc_.duration - kTimeEps) {
      record_due(t, y_.data());
      break;
    }
    plant_.project(y_);
    if (continuous_) ctrl_->project_state({y_.data() + n_plant_, static_cast<size_t>(n_ctrl_)});
    if (!process_events(t)) break;
    solver_->reinit(t, y_);
    record_due(t, y_.data());
  }
  if (result_.status != RunStatus::kOk && !bad_sample_) {
    // The last sample shows where the run ended.
    const auto y = solver_->state();
    record(result_.t_end, y.data());
  } else {
    result_.t_end = t;
  }
  result_.stats = solver_->stats();
  result_.metrics = metrics_.result();
  return result_;
}

}  // namespace

RunResult simulate(const Scenario& scenario, SampleSink* sink, const std::atomic<bool>* cancel) {
  Run run(scenario, sink, cancel);
  return run.execute();
}

}  // namespace dobibs
