// The cross-field checks of a loaded scenario: what no single key's range can say (windows
// within the run, sampled channels, discrete laws in sampled mode, the SITL replica's
// requirements, and the checks each wind model declares beside its struct). Each error names
// the key and where it was read.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "dobibs/core/controller_registry.hpp"
#include "dobibs/core/trajectory.hpp"
#include "dobibs/core/turbulence.hpp"
#include "dobibs/io/config.hpp"
#include "schema.hpp"

namespace dobibs {

namespace schema {

namespace {

[[noreturn]] void cross_error(const Locations& loc, const std::string& key,
                              const std::string& msg) {
  auto it = loc.find(key);
  const bool known = it != loc.end() && !it->second.empty();
  throw ConfigError((known ? it->second + ": " : std::string()) + key + ": " + msg);
}

/// The checks of the chosen alternative of a choice section at `path` (those that declare a
/// `check(alternative, section)` beside their struct), reported at the key they name.
template <class Section, class Variant>
void check_alternative(const Section& section, const Variant& alternative, const char* path,
                       const Locations& loc) {
  try {
    std::visit(
        [&](const auto& a) {
          if constexpr (requires { check(a, section); }) check(a, section);
        },
        alternative);
  } catch (const ParamError& e) {
    cross_error(loc, std::string(path) + "." + e.key(), e.what());
  }
}

/// The metrics are taken over the output samples t_k = k / output.rate (k = 0, 1, ...,
/// t_k <= duration) that fall in the closed window [a, b] with 1e-9 s slack (MetricsAccumulator,
/// src/core/metrics.cpp; b defaults to the duration). A window between two samples has none, and
/// its RMSE would be NaN: say so now, before any run.
void check_metrics_window_has_samples(const Scenario& s, const Locations& loc) {
  constexpr double kSlack = 1e-9;  // the accumulator's and the simulator's sample-time slack
  const double rate = s.output.rate;
  if (!(rate > 0.0) || !std::isfinite(rate)) return;  // the key's own range check reports it
  const double a = s.metrics.window_start, b = s.metrics.window_end.value_or(s.duration);
  // The first sample at or after a - slack, computed as the simulator computes sample times.
  double k = std::max(0.0, std::ceil((a - kSlack) * rate) - 1.0);
  while (k / rate < a - kSlack) k += 1.0;
  const double t = k / rate;
  if (t <= b + kSlack && t <= s.duration + kSlack) return;
  const bool end_set = s.metrics.window_end.has_value();
  cross_error(loc, end_set ? "metrics.window_end" : "metrics.window_start",
              "the metrics window [" + format_double(a) + ", " + format_double(b) +
                  "] s holds no output sample (output.rate " + format_double(rate) +
                  " Hz samples every " + format_double(1.0 / rate) + " s; the next after " +
                  format_double(a) + " s is at " + format_double(t) +
                  " s): widen the window or raise output.rate");
}

// limits.max_work: the estimate's sum against the limit; the message names the dominant term's
// key and how to raise the limit.
void check_work(const Scenario& s, const Locations& loc) {
  const auto terms = work_estimate(s);
  double total = 0.0;
  const WorkTerm* top = nullptr;
  for (const auto& t : terms) {
    total += t.work();
    if (!top || t.work() > top->work()) top = &t;
  }
  if (!(total > s.limits.max_work) || !top) return;
  // The suggested limit: the estimate rounded up to two significant digits.
  const double unit = std::pow(10.0, std::floor(std::log10(total)) - 1.0);
  const double suggest = std::ceil(total / unit) * unit;
  const bool hover = s.sitl.enabled && s.sitl.procedure.enabled;
  char buf[640];
  std::snprintf(buf, sizeof buf,
                "the run's work estimate is %.3g units, above limits.max_work = %.3g; most of it "
                "is %.3g %s (%s and duration%s, %.3g units each). Lower %s or duration, or raise "
                "the limit: --set limits.max_work=%.2g (docs/configuration.md, Limits on input)",
                total, s.limits.max_work, top->count, top->events.c_str(), top->key.c_str(),
                hover ? " + sitl.procedure.hover_duration: the take-off hover counts" : "",
                top->weight, top->key.c_str(), suggest);
  cross_error(loc, top->key, buf);
}

// integrator.method rk4 has no error control, so its step must lie inside RK4's stability
// interval on the negative real axis, h |lambda| <= 2.785 (the boundary is at 2.7853), for the
// stiffest decaying mode of the integrated system: the rotor lag, lambda = -1 / tau_m, and in
// continuous mode the backstepping laws' error dynamics, whose rates are bounded by the largest
// gain (the baselines integrate no controller state). h is the longest step the run can take:
// integrator.max_step if set, and never more than a stop interval, which is at most a controller
// tick (sampled), a wind step (wind models that step) or a sensor sample period (the
// simulator's stop streams, sim/simulator.cpp).
void check_rk4_step(const Scenario& s, const Locations& loc) {
  constexpr double kRk4RealStability = 2.785;
  const bool continuous = s.controller.mode == ControllerParams::Mode::kContinuous;
  double lambda = 0.0;
  std::string mode;
  if (s.actuator.model == ActuatorParams::Model::kRotors) {
    lambda = 1.0 / s.actuator.time_constant;
    mode = "the rotor lag 1 / actuator.time_constant";
  }
  const auto* bs = std::get_if<BacksteppingParams>(&s.controller.law);
  if (continuous && bs) {
    const auto& k = bs->gains;
    const double kmax = std::max({k.k1, k.k2, k.k3, k.k4, k.k5, k.k_df});
    if (kmax > lambda) {
      lambda = kmax;
      mode = "the largest controller gain";
    }
  }
  if (lambda <= 0.0) return;
  double h = s.duration;
  std::string bound = "the run";
  auto at_most = [&](double v, const char* what) {
    if (v > 0.0 && v < h) {
      h = v;
      bound = what;
    }
  };
  if (!continuous && !s.sitl.enabled) at_most(1.0 / s.controller.rate, "a controller tick");
  if (s.wind.changes_in_time()) at_most(s.wind.step, "wind.step");
  if (!s.sitl.enabled)
    for (const SensorChannel* c :
         {&s.sensors.position, &s.sensors.velocity, &s.sensors.attitude, &s.sensors.body_rate})
      if (c->rate > 0.0) at_most(1.0 / c->rate, "a sensor sample period");
  at_most(s.integrator.max_step, "integrator.max_step");
  const double limit = kRk4RealStability / lambda;
  if (h > limit)
    cross_error(loc, "integrator.max_step",
                "expected a step of at most " + format_double(limit) +
                    " s for integrator.method rk4 (its stability limit 2.785 / |lambda|, "
                    "|lambda| = " +
                    format_double(lambda) + " 1/s from " + mode + "), got a longest step of " +
                    format_double(h) + " s (" + bound +
                    "); set integrator.max_step <= " + format_double(limit));
}

/// A [lo, hi] pair of one parameter set must be ordered (a clamp with lo > hi is undefined:
/// std::clamp's precondition), and a value that must lie in it must.
void check_ordered(const Locations& loc, const std::string& lo_key, double lo,
                   const std::string& hi_key, double hi) {
  if (!(lo < hi))
    cross_error(loc, lo_key,
                "expected a value below " + hi_key + " = " + format_double(hi) + ", got " +
                    format_double(lo) + " (the pair is a [min, max] range)");
}
void check_within(const Locations& loc, const std::string& key, double v, const std::string& lo_key,
                  double lo, const std::string& hi_key, double hi) {
  if (!(v >= lo && v <= hi))
    cross_error(loc, key,
                "expected a value in [" + lo_key + ", " + hi_key + "] = [" + format_double(lo) +
                    ", " + format_double(hi) + "], got " + format_double(v));
}

void check_px4_limits(const Px4Params& p, const std::string& at, const Locations& loc) {
  check_ordered(loc, at + ".MPC_THR_MIN", p.MPC_THR_MIN, at + ".MPC_THR_MAX", p.MPC_THR_MAX);
  if (p.MPC_THR_HOVER)
    check_within(loc, at + ".MPC_THR_HOVER", *p.MPC_THR_HOVER, at + ".MPC_THR_MIN", p.MPC_THR_MIN,
                 at + ".MPC_THR_MAX", p.MPC_THR_MAX);
}

/// The SITL replica's values that no single key's range can check: ordered clamps, and clocks
/// that tick, with positive periods, within the run.
void check_sitl(const Scenario& s, const Locations& loc) {
  const auto& p = s.sitl.pipeline;
  const auto& o = p.output;
  check_ordered(loc, "sitl.output.thrust_min", o.thrust_min, "sitl.output.thrust_max",
                o.thrust_max);
  check_within(loc, "sitl.output.hover_normalised", o.hover_normalised, "sitl.output.thrust_min",
               o.thrust_min, "sitl.output.thrust_max", o.thrust_max);
  // The output clock's shortest period: the jitter's lowest value (a uniform spread of std
  // `spread` reaches mean - sqrt(3) spread), rounded down to the quantum, then at least
  // min_period. At 0 the clock stops: ticks repeat at one instant.
  const auto& c = p.output_clock;
  double shortest = c.mean - std::sqrt(3.0) * c.spread;
  if (c.quantum > 0.0) shortest = c.quantum * std::floor(shortest / c.quantum + 1e-9);
  shortest = std::max(shortest, c.min_period);
  if (!(shortest > 0.0))
    cross_error(loc, c.min_period > 0.0 ? "sitl.output_clock.min_period" : "sitl.output_clock",
                "expected a clock whose every period is positive: mean " + format_double(c.mean) +
                    " s with spread " + format_double(c.spread) + " s and quantum " +
                    format_double(c.quantum) +
                    " s can draw a period of 0 (set min_period > 0, or a smaller spread or "
                    "quantum)");
  // Every clock must tick within the run (the take-off hover included): a controller, an
  // estimator or an output stage that never runs is not the replica.
  const double run =
      s.duration + (s.sitl.procedure.enabled ? s.sitl.procedure.hover_duration : 0.0);
  const std::pair<const char*, double> periods[] = {
      {"sitl.sim_step", p.sim_step},
      {"sitl.lpe_interval", p.lpe_interval},
      {"sitl.controller_interval", p.controller_interval},
      {c.min_period > c.mean ? "sitl.output_clock.min_period" : "sitl.output_clock.mean",
       std::max(c.mean, c.min_period)},
      {"sitl.sensors.gps_interval", p.sensors.gps_interval}};
  for (const auto& [key, period] : periods)
    if (!(period < run))
      cross_error(
          loc, key,
          "expected a period shorter than the run's " + format_double(run) + " s (" +
              (s.sitl.procedure.enabled ? "duration + sitl.procedure.hover_duration" : "duration") +
              "), got " + format_double(period) + " s: the clock would not tick in it");
  check_px4_limits(s.sitl.procedure.px4, "sitl.procedure.px4", loc);
}

/// The vehicle's geometry (controllability, inertia, limits: check_vehicle), at load rather than
/// at the first run.
void check_vehicle_geometry(const Scenario& s, const Locations& loc) {
  if (s.vehicle.geometry) {
    try {
      check_vehicle(resolve_vehicle(s));
    } catch (const VehicleError& e) {
      auto it = loc.find("vehicle");
      // check_vehicle names fields of the vehicle ("rotors[2].axis"); resolve_vehicle names keys.
      const std::string what = e.what();
      throw ConfigError((it != loc.end() && !it->second.empty() ? it->second + ": " : "") +
                        (what.starts_with("vehicle.") ? what : "vehicle." + what));
    }
    if (s.sitl.enabled)
      cross_error(loc, "sitl.enabled",
                  "the SITL replica flies the paper's quadrotor (its mixer, rotor order and "
                  "limits): expected a vehicle without geometry keys (layout, rotor, rotors, "
                  "motor, aero, a 3 x 3 inertia)");
  }
}

/// The reference's construction (waypoints, times, samples: what no single alternative's check
/// sees), at load rather than at the first run.
void check_reference(const Scenario& s, const Locations& loc) {
  try {
    make_trajectory(s.trajectory);
  } catch (const std::invalid_argument& e) {
    cross_error(loc, "trajectory", e.what());
  }
}

}  // namespace

void check_scenario_at(const Scenario& s, const Locations& loc) {
  check_vehicle_geometry(s, loc);
  const double T = s.duration;
  if (s.metrics.window_start >= T)
    cross_error(
        loc, "metrics.window_start",
        "expected a time before the end of the run (duration " + format_double(T) + " s), got " +
            format_double(s.metrics.window_start) +
            (loc.count("metrics.window_start") ? "" : " (the default; set metrics.window_start)"));
  if (s.metrics.window_end) {
    if (*s.metrics.window_end > T + 1e-9)
      cross_error(loc, "metrics.window_end",
                  "expected a time within the run (<= duration " + format_double(T) + " s), got " +
                      format_double(*s.metrics.window_end));
    if (*s.metrics.window_end <= s.metrics.window_start)
      cross_error(loc, "metrics.window_end", "expected a time after metrics.window_start");
  }
  check_metrics_window_has_samples(s, loc);
  const SensorChannel* ch[4] = {&s.sensors.position, &s.sensors.velocity, &s.sensors.attitude,
                                &s.sensors.body_rate};
  const char* names[4] = {"position", "velocity", "attitude", "body_rate"};
  for (int i = 0; i < 4; ++i) {
    const std::string base = std::string("sensors.") + names[i];
    if (ch[i]->rate == 0.0 &&
        (ch[i]->noise_std.maxCoeff() > 0.0 || ch[i]->delay > 0.0 || ch[i]->lowpass_cutoff > 0.0))
      cross_error(loc, base + ".rate",
                  "expected a positive sample rate when noise, delay or low-pass is set (white "
                  "noise and delay need a sampled channel), got 0");
    if (ch[i]->rate > 0.0 && ch[i]->lowpass_cutoff >= ch[i]->rate / 2.0)
      cross_error(loc, base + ".lowpass_cutoff", "expected a cutoff below half the sample rate");
  }
  if (std::holds_alternative<PluginParams>(s.controller.law)) {
    // The plug-in's own verdict on its parameters and model (its create), at load time.
    try {
      make_controller(s.controller, s.vehicle);
    } catch (const std::exception& e) {
      cross_error(loc, "controller.plugin.params", e.what());
    }
  }
  if (s.controller.mode == ControllerParams::Mode::kContinuous &&
      make_controller(s.controller, s.vehicle)->state_update() == StateUpdate::kNextState)
    cross_error(loc, "controller.mode",
                std::string("expected sampled: controller.type ") + to_string(s.controller.type) +
                    " is a discrete law (it computes its next state per tick), got continuous");
  if (s.limits.ground_z && s.initial.position.z() >= *s.limits.ground_z)
    cross_error(loc, "initial.position",
                "expected a start above the ground (z < limits.ground_z = " +
                    format_double(*s.limits.ground_z) + " in NED)");
  check_work(s, loc);
  if (s.output.path.empty()) cross_error(loc, "output.path", "expected a file name, got ''");
  if (s.sitl.enabled && s.controller.mode != ControllerParams::Mode::kSampled)
    cross_error(loc, "sitl.enabled",
                "the SITL replica runs the controller in its pipeline: "
                "expected controller.mode: sampled");
  if (s.sitl.enabled && s.sitl.code.enabled &&
      !std::holds_alternative<BacksteppingParams>(s.controller.law))
    cross_error(loc, "controller.type",
                "the authors' code as flown (sitl.code, on in the 2019/2020 presets) wraps the "
                "backstepping law: expected controller.type bs, dob_bs, ibs or dob_ibs, or "
                "sitl.code.enabled: false to fly " +
                    std::string(to_string(s.controller.type)) + " in the replica's pipeline");
  if (s.metrics.error == MetricsParams::Error::kEstimate && !s.sitl.enabled)
    cross_error(loc, "metrics.error",
                "the estimate error p^ - p_d is what the SITL replica's law is fed: expected "
                "truth, or sitl.enabled: true");
  if (s.sitl.enabled && s.actuator.model != ActuatorParams::Model::kRotors)
    cross_error(loc, "sitl.enabled",
                "the SITL replica drives rotors: expected actuator.model: rotors");
  if (s.sitl.enabled && s.actuator.allocation != ActuatorParams::Allocation::kClip)
    cross_error(loc, "actuator.allocation",
                "the SITL replica allocates with its own mixer "
                "(sitl.mixer): expected clip");
  if (s.actuator.model != ActuatorParams::Model::kRotors &&
      s.actuator.allocation != ActuatorParams::Allocation::kClip)
    cross_error(loc, "actuator.allocation",
                "an allocation applies to rotors: expected "
                "actuator.model: rotors (or allocation: clip)");
  if (const auto& pr = s.sitl.procedure; pr.enabled) {
    if (!s.sitl.enabled)
      cross_error(
          loc, "sitl.procedure.enabled",
          "the take-off/hover procedure is part of the SITL replica: expected sitl.enabled: true");
    const double z0 = pr.start ? pr.start->z() : -pr.start_height;
    if (s.limits.ground_z && !(z0 < *s.limits.ground_z))
      cross_error(loc, pr.start ? "sitl.procedure.start" : "sitl.procedure.start_height",
                  "expected a start above the ground (start z < limits.ground_z, NED)");
  }
  check_alternative(s.disturbance, s.disturbance.model, "disturbance", loc);
  check_alternative(s.wind, s.wind.params, "wind", loc);
  check_alternative(s.controller, s.controller.law, "controller", loc);
  check_alternative(s.trajectory, s.trajectory, "trajectory", loc);
  check_reference(s, loc);
  if (s.sitl.enabled) check_sitl(s, loc);
  if (const auto* px4 = std::get_if<Px4Params>(&s.controller.law))
    check_px4_limits(*px4, "controller.px4", loc);
  if (const auto* b = std::get_if<BacksteppingParams>(&s.controller.law);
      b && b->clamps.enabled && !(b->clamps.thrust > b->min_thrust))
    cross_error(
        loc, "controller.clamps.thrust",
        "expected a thrust clamp above controller.min_thrust = " + format_double(b->min_thrust) +
            " N (u is clamped to it, and a u at or below "
            "min_thrust ends the run), got " +
            format_double(b->clamps.thrust));
  if (s.integrator.method == IntegratorParams::Method::kRk4) check_rk4_step(s, loc);
  if (const auto* b = std::get_if<BacksteppingParams>(&s.controller.law);
      b && b->initial_thrust && b->initial_thrust <= b->min_thrust)
    cross_error(loc, "controller.initial_thrust",
                "expected a thrust above controller.min_thrust (default: the controller model's "
                "m g), got " +
                    format_double(*b->initial_thrust));
}

}  // namespace schema

void check_scenario(const Scenario& s) { schema::check_scenario_at(s, schema::Locations{}); }

namespace {

// Costs of the events a run processes, in work units of about 40 ns of CPU on the reference
// 2-core VM (the paper scenario's cost per unit), measured by bench/work_estimate.cpp on runs
// dominated by one kind of event (docs/configuration.md, "Limits on input", has the table). A
// stop time (a wind step, a sensor sample or its visibility, a controller tick, a replica step
// or output tick) ends the solver's interval and re-initialises it: that restart, with the first
// steps after it, is most of an event's cost; in continuous mode every right-hand side also
// evaluates the law, so a restart costs more.
constexpr double kRestart = 85.0;
constexpr double kRestartContinuous = 200.0;
constexpr double kWindDraws = 1.0;        // a wind step's own random draws
constexpr double kSensorSample = 1.0;     // a sensor sample's own noise and delay line
constexpr double kControllerTick = 15.0;  // evaluating the law at a tick
constexpr double kOutputSample = 115.0;   // a traced output sample (dense output, the trace)
constexpr double kForcedStep = 55.0;      // a solver step forced by integrator.max_step
constexpr double kSitlStep = 27.0;        // a replica simulator step: sensors, attitude filter
constexpr double kSitlEstimator = 95.0;   // an LPE update
constexpr double kSitlController = 10.0;  // a call of the authors' controller
constexpr double kSitlOutputTick = 1.0;   // an output tick of the replica (mixer, output path)

/// A periodic stream of stop times t = offset + k period from the run's start.
struct StopStream {
  std::string key, events;
  double period, offset;
  bool on_grid;  // false: jittered times, which never coincide with another stream's
  double own;    // the event's own cost [units]
  double count;
};

}  // namespace

std::vector<WorkTerm> work_estimate(const Scenario& s) {
  const bool sitl = s.sitl.enabled;
  const bool continuous = s.controller.mode == ControllerParams::Mode::kContinuous;
  // The replica's take-off procedure starts the run at t0 = -hover_duration (SitlHook).
  const double hover = sitl && s.sitl.procedure.enabled ? s.sitl.procedure.hover_duration : 0.0;
  const double t0 = -hover;
  const double T = s.duration - t0;  // the simulated time, from the start of the run
  std::vector<StopStream> stops;
  const auto stream = [&](std::string key, std::string events, double period, double offset,
                          bool on_grid, double own) {
    if (!(period > 0.0) || !std::isfinite(period)) return;
    stops.push_back(
        {std::move(key), std::move(events), period, offset, on_grid, own, std::floor(T / period)});
  };
  if (s.wind.changes_in_time())  // WindProcess::is_stochastic
    stream("wind.step", "wind steps", s.wind.step, t0, true, kWindDraws);
  const SensorChannel* ch[4] = {&s.sensors.position, &s.sensors.velocity, &s.sensors.attitude,
                                &s.sensors.body_rate};
  const char* names[4] = {"position", "velocity", "attitude", "body_rate"};
  for (int i = 0; i < 4 && !sitl; ++i) {
    if (!(ch[i]->rate > 0.0)) continue;
    const std::string key = std::string("sensors.") + names[i] + ".rate";
    stream(key, std::string(names[i]) + " sensor samples", 1.0 / ch[i]->rate, 0.0, true,
           kSensorSample);
    // A delayed channel in continuous mode adds a stream of the instants its samples appear.
    if (continuous && ch[i]->delay > 0.0)
      stream(key, std::string(names[i]) + " samples becoming visible (delay)", 1.0 / ch[i]->rate,
             ch[i]->delay, true, 0.0);
  }
  if (!sitl && !continuous)
    stream("controller.rate", "controller ticks", 1.0 / s.controller.rate, 0.0, true,
           kControllerTick);
  if (sitl) {
    const auto& p = s.sitl.pipeline;
    stream("sitl.sim_step",
           hover > 0.0 ? "replica simulator steps (the take-off hover included)"
                       : "replica simulator steps",
           p.sim_step, t0, !(p.sim_step_jitter > 0.0), kSitlStep);
    const auto& c = p.output_clock;
    stream("sitl.output_clock.mean", "replica output ticks", c.mean, t0,
           !(c.spread > 0.0) && !(c.quantum > 0.0), kSitlOutputTick);
  }
  // Restarts: a stream whose times all lie on a denser stream's (its period a multiple of the
  // other's, the offsets a whole number of the other's periods apart) shares that stream's.
  std::stable_sort(stops.begin(), stops.end(),
                   [](const StopStream& a, const StopStream& b) { return a.period < b.period; });
  const auto whole = [](double x) {
    return std::abs(x - std::round(x)) <= 1e-6 * std::max(1.0, x);
  };
  std::vector<WorkTerm> out;
  std::vector<const StopStream*> charged;
  for (const auto& st : stops) {
    bool shared = false;
    for (const StopStream* c : charged)
      shared = shared || (st.on_grid && c->on_grid && whole(st.period / c->period) &&
                          whole(std::abs(st.offset - c->offset) / c->period));
    const double restart = shared ? 0.0 : 1.0;
    if (!shared) charged.push_back(&st);
    if (st.count > 0.0)
      out.push_back({st.key, st.events + (shared ? "" : " (each a solver restart)"), st.count,
                     st.own + restart * (continuous ? kRestartContinuous : kRestart), restart});
  }
  const auto add = [&](std::string key, std::string events, double count, double weight) {
    if (count > 0.0) out.push_back({std::move(key), std::move(events), count, weight});
  };
  add("output.rate", "output samples", std::floor(T * s.output.rate), kOutputSample);
  if (s.integrator.max_step > 0.0)
    add("integrator.max_step", "solver steps (at least duration / max_step)",
        std::floor(T / s.integrator.max_step), kForcedStep);
  if (sitl) {
    const auto& p = s.sitl.pipeline;
    add("sitl.lpe_interval", "replica estimator updates",
        std::floor(T / std::max(p.lpe_interval, p.sim_step)), kSitlEstimator);
    add("sitl.controller_interval", "replica controller calls",
        std::floor(T / std::max(p.controller_interval, p.sim_step)), kSitlController);
  }
  return out;
}

}  // namespace dobibs
