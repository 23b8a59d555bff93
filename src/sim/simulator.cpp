#include "dobibs/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "dobibs/core/closed_loop.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/core/random.hpp"
#include "dobibs/core/wind.hpp"
#include "dobibs/sim/control_loop.hpp"
#include "loops.hpp"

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
    case RunStatus::kControllerError:
      return "controller_error";
  }
  return "?";
}

namespace {

constexpr double kTimeEps = kLoopTimeEps;

/// The rotor thrust counted as saturated in the metrics: T_max of the paper's rotors, the
/// smallest T_max of a vehicle's rotors; 0 (no count) without rotors.
double saturation_thrust(const Scenario& sc, const Plant& plant) {
  if (!plant.layout().rotors) return 0.0;
  if (!sc.vehicle.geometry) return sc.actuator.max_rotor_thrust;
  double f = std::numeric_limits<double>::infinity();
  for (const RotorParams& r : plant.model().rotors) f = std::min(f, r.max_thrust);
  return f;
}

/// One run: the plant (and the states the control loop adds) integrated between events, with
/// every discontinuity a solver stop followed by a restart (docs/model.md): the wind's steps,
/// the reference's breakpoints and the control loop's events. Run knows no execution mode: it
/// integrates, detects roots, and asks the loop what happens next.
class Run {
 public:
  Run(const Scenario& sc, SampleSink* sink, const std::atomic<bool>* cancel,
      const ControllerFactory& factory)
      : sc_(sc),
        sink_(sink),
        cancel_(cancel ? cancel : &interrupt_flag()),
        plant_(make_plant(sc)),
        loop_(make_control_loop(sc, plant_,
                                {.record_log = sink != nullptr && sink->wants_controller_log(),
                                 .make_controller = factory})),
        wind_(sc.wind, derive_seed(sc.seed, "wind")),
        n_plant_(plant_.layout().size()),
        n_(n_plant_ + loop_->integrated_size()),
        metrics_(sc.metrics.window_start, sc.metrics.window_end.value_or(sc.duration),
                 saturation_thrust(sc, plant_),
                 sc.metrics.error == MetricsParams::Error::kEstimate),
        solver_(make_integrator(n_, sc.integrator, &Run::rhs, this,
                                kPlantRoots + loop_->root_count(), &Run::roots,
                                absolute_tolerances())) {
    result_.controller_channels = loop_->log_channels();
  }

  RunResult execute();

 private:
  static int rhs(double t, const double* y, double* ydot, void* self);
  static int roots(double t, const double* y, double* g, void* self);
  static constexpr int kPlantRoots = 2;  // tilt limit, ground; then the loop's
  std::vector<double> absolute_tolerances() const {
    std::vector<double> a(static_cast<std::size_t>(n_), sc_.integrator.atol);
    if (plant_.layout().rotors)
      for (int i = 0; i < plant_.layout().n_rotors; ++i)
        a[PlantLayout::kF + i] = sc_.integrator.atol_rotor;
    return a;
  }
  /// The wind's next step (+inf when it is constant in time).
  double next_wind_time() const {
    if (!wind_.is_stochastic()) return std::numeric_limits<double>::infinity();
    return wind_offset_ + static_cast<double>(wind_k_) / (1.0 / wind_.step_size());
  }
  /// The wind's step due at t, if any.
  void step_wind(double t) {
    if (next_wind_time() > t + kTimeEps) return;
    wind_.step();
    ++wind_k_;
  }
  double next_event_time() const;
  bool process_events(double t);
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
  std::unique_ptr<ControlLoop> loop_;
  WindProcess wind_;
  int n_plant_, n_;
  MetricsAccumulator metrics_;
  std::unique_ptr<Integrator> solver_;
  double wind_offset_ = 0.0;  ///< the wind steps at wind_offset_ + k Delta
  long wind_k_ = 1;
  std::vector<double> breakpoints_;
  std::vector<double> y_;  // full state at stop times
  TraceSample sample_;     // reused: its log keeps its storage
  std::vector<double> scratch_;
  RunResult result_;
};

int Run::rhs(double t, const double* y, double* ydot, void* self) {
  auto& r = *static_cast<Run*>(self);
  // An interrupt stops a long solver call between two evaluations: an unrecoverable RHS
  // failure makes CVODE/ARKODE return at once; handle() reports it as interrupted.
  if (r.cancelled()) return -1;
  const auto n = static_cast<std::size_t>(r.n_);
  if (!r.loop_->derivative(t, {y, n}, r.wind_.current(), {ydot, n}))
    return r.loop_->failure().ok() ? 1 : -1;
  // One pass: x * 0 is 0 for a finite x and NaN otherwise, so the sums are 0 exactly when
  // every component of y' is finite (four independent sums, so the pass is not one long chain).
  double a[4] = {0.0, 0.0, 0.0, 0.0};
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4)
    for (std::size_t k = 0; k < 4; ++k) a[k] += ydot[i + k] * 0.0;
  for (; i < n; ++i) a[0] += ydot[i] * 0.0;
  return a[0] + a[1] + a[2] + a[3] == 0.0 ? 0 : 1;
}

int Run::roots(double, const double* y, double* g, void* self) {
  auto& r = *static_cast<Run*>(self);
  const double* q = y + PlantLayout::kQ;
  const double qn2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  const double b3z = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]) / qn2;  // n3^T R n3
  g[0] = b3z - std::cos(r.sc_.limits.max_tilt);
  g[1] = r.sc_.limits.ground_z ? *r.sc_.limits.ground_z - y[PlantLayout::kP + 2] : 1.0;
  const auto nl = static_cast<std::size_t>(r.loop_->root_count());
  if (nl > 0) r.loop_->roots({y, static_cast<std::size_t>(r.n_)}, {g + kPlantRoots, nl});
  return 0;
}

double Run::next_event_time() const {
  double t = std::min({sc_.duration, loop_->next_event_time(), next_wind_time()});
  for (double b : breakpoints_) t = std::min(t, b);
  return t;
}

bool Run::process_events(double t) {
  // Order at one instant: the wind steps, then the loop's events (sensor samples, delayed
  // samples becoming visible, controller ticks, the SITL pipeline's events).
  step_wind(t);
  const LoopOutcome o = loop_->on_events(t, y_, wind_.current());
  if (!o.ok()) {
    fail(o.status, o.reason, t);
    return false;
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
  TraceSample& s = sample_;
  s.t = t;
  const Measurement tr = measurement_from_state(y);
  s.p = tr.p;
  s.v = tr.v;
  s.omega = tr.omega;
  s.q = Eigen::Map<const Vec4>(y + PlantLayout::kQ).normalized();
  s.euler = euler_zyx(tr.R);
  s.ref = loop_->reference(t);
  s.wind = wind_.current();
  s.state = {y, static_cast<size_t>(n_)};
  s.command = {};
  s.plant = {};
  s.estimate_error = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  loop_->sample(t, s.state, s.wind, s);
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
  const Vec3 e = Eigen::Map<const Vec3>(y) - loop_->reference(t).d[0];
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
      else {
        const LoopOutcome lo = loop_->root_outcome();
        fail(lo.status, lo.reason, t);
      }
      return false;
    }
    case Integrator::Outcome::kFailure: {
      if (cancelled()) {
        fail(RunStatus::kInterrupted, "interrupted", t);
        return false;
      }
      if (const LoopOutcome lf = loop_->failure(); !lf.ok()) {
        fail(lf.status, lf.reason, t);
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
  // A loop that flies a procedure before switch-on starts at t0 < 0 from its own position.
  const double t0 = loop_->start_time();
  y_.assign(static_cast<std::size_t>(n_), 0.0);
  plant_.make_state(loop_->start_position(ic.position), ic.velocity,
                    rotation_from_euler_zyx(ic.euler), ic.body_rate, ActuatorInput{}, y_);
  // Hover before switch-on: rotors at the plant's hover thrust (m g / 4 each for the paper's).
  if (plant_.layout().rotors && sc_.vehicle.geometry)
    plant_.set_rotor_thrusts(plant_.hover_rotor_thrusts(), y_);
  else if (plant_.layout().rotors)
    for (int i = 0; i < 4; ++i)
      y_[PlantLayout::kF + i] =
          std::min(sc_.vehicle.mass * sc_.vehicle.gravity / 4.0, sc_.actuator.max_rotor_thrust);
  wind_offset_ = t0;
  loop_->start(t0, y_, wind_.current());
  for (double b : loop_->breakpoints())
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
    result_.controller_ticks = loop_->controller_ticks();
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
      // The last sample shows the wind of t = duration too (a step due now is taken; the
      // loop's events at the end would act on nothing that follows).
      step_wind(t);
      record_due(t, y_.data());
      break;
    }
    plant_.project(y_);
    loop_->project(y_);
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
  result_.controller_ticks = loop_->controller_ticks();
  return result_;
}

}  // namespace

RunResult simulate(const Scenario& scenario, SampleSink* sink, const std::atomic<bool>* cancel,
                   const ControllerFactory& factory) {
  Run run(scenario, sink, cancel, factory);
  return run.execute();
}

}  // namespace dobibs
