// The cross-field checks of a loaded scenario: what no single key's range can say (windows
// within the run, sampled channels, discrete laws in sampled mode, the SITL replica's
// requirements, wind-model consistency). Each error names the key and where it was read.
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

void check_wind_models(const WindParams& w, const Locations& loc) {
  using M = WindParams::Model;
  if (w.model == M::kCsv && w.csv.path.empty())
    cross_error(loc, "wind.csv.path", "expected a CSV file name (t,wn,we,wd) for wind.model csv");
  if (w.initial && w.model != M::kOrnsteinUhlenbeck && w.model != M::kJmavsim)
    cross_error(loc, "wind.initial",
                "expected null: an initial wind applies to wind.model ou and jmavsim only");
  if (w.model == M::kGust && w.gust.period > 0.0 &&
      w.gust.shape != GustParams::Shape::kOneMinusCosine)
    cross_error(loc, "wind.gust.period", "expected 0: only the one_minus_cosine gust repeats");
  const double d =
      w.gust.length ? *w.gust.length / turbulence_airspeed(w.turbulence, w.mean) : w.gust.duration;
  if (w.model == M::kGust && w.gust.period > 0.0 && w.gust.period < d)
    cross_error(loc, "wind.gust.period",
                "expected a period of at least the gust duration (" + format_double(d) + " s)");
  if (w.model == M::kDryden || w.model == M::kVonKarman) {
    // The filters' fastest time constant is ~0.1 L / V; the exact discretisation holds for any
    // step, but a step far beyond L / V samples the gust too coarsely to mean anything.
    const TurbulenceScales sc = resolve_scales(w.turbulence);
    const double T = sc.length.minCoeff() / turbulence_airspeed(w.turbulence, w.mean);
    if (w.step > T)
      cross_error(loc, "wind.step",
                  "expected a step below the shortest turbulence time scale L/V = " +
                      format_double(T) + " s");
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
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "the run's work estimate is %.3g units, above limits.max_work = %.3g; most of it "
                "is %.3g %s (%s and duration, %.3g units each). Lower %s or duration, or raise "
                "the limit: --set limits.max_work=%.2g (docs/configuration.md, Limits on input)",
                total, s.limits.max_work, top->count, top->events.c_str(), top->key.c_str(),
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
  if (s.wind.model != WindParams::Model::kNone && s.wind.model != WindParams::Model::kConstant)
    at_most(s.wind.step, "wind.step");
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

/// The vehicle's geometry (controllability, inertia, limits: check_vehicle) and the reference's
/// construction (waypoints, times, samples), at load rather than at the first run.
void check_vehicle_and_reference(const Scenario& s, const Locations& loc) {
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
  if (const auto* st = std::get_if<StepParams>(&s.trajectory);
      st && st->yaw_from.has_value() != st->yaw_to.has_value())
    cross_error(loc, st->yaw_from ? "trajectory.yaw_from" : "trajectory.yaw_to",
                "expected both trajectory.yaw_from and trajectory.yaw_to, or neither");
  if (const auto* c = std::get_if<CsvReferenceParams>(&s.trajectory); c && c->path.empty())
    cross_error(loc, "trajectory.path",
                "expected a CSV file name (t,x,y,z[,yaw]...) for trajectory.type csv");
  try {
    make_trajectory(s.trajectory);
  } catch (const std::invalid_argument& e) {
    cross_error(loc, "trajectory", e.what());
  }
}

}  // namespace

void check_scenario_at(const Scenario& s, const Locations& loc) {
  check_vehicle_and_reference(s, loc);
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
  if (s.wind.model == WindParams::Model::kJmavsim && s.wind.step >= s.wind.time_constant)
    cross_error(loc, "wind.step",
                "expected a step below wind.time_constant for the jmavsim recurrence");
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
  check_wind_models(s.wind, loc);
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

std::vector<WorkTerm> work_estimate(const Scenario& s) {
  // Weights: rough costs relative to one wind step (a few random draws), chosen so that the old
  // fixed budgets (1e8 controller ticks, 1e7 output samples) are the default limit of 1e9: a
  // tick evaluates the law (~10), an output sample evaluates the loop once more and stores ~100
  // values (~100); a solver step takes several right-hand-side evaluations (~10).
  const double T = s.duration;
  std::vector<WorkTerm> out;
  const auto add = [&](std::string key, std::string events, double count, double weight) {
    if (count > 0.0) out.push_back({std::move(key), std::move(events), count, weight});
  };
  const bool sitl = s.sitl.enabled;
  const bool continuous = s.controller.mode == ControllerParams::Mode::kContinuous;
  using WM = WindParams::Model;
  if (s.wind.model != WM::kNone && s.wind.model != WM::kConstant)  // WindProcess::is_stochastic
    add("wind.step", "wind steps", std::floor(T / s.wind.step), 1.0);
  const SensorChannel* ch[4] = {&s.sensors.position, &s.sensors.velocity, &s.sensors.attitude,
                                &s.sensors.body_rate};
  const char* names[4] = {"position", "velocity", "attitude", "body_rate"};
  for (int i = 0; i < 4 && !sitl; ++i) {
    if (!(ch[i]->rate > 0.0)) continue;
    // A delayed channel in continuous mode adds a stream of the instants its samples appear.
    const double streams = continuous && ch[i]->delay > 0.0 ? 2.0 : 1.0;
    add(std::string("sensors.") + names[i] + ".rate", std::string(names[i]) + " sensor samples",
        std::floor(T * ch[i]->rate) * streams, 1.0);
  }
  if (!sitl && !continuous)
    add("controller.rate", "controller ticks", std::floor(T * s.controller.rate), 10.0);
  add("output.rate", "output samples", std::floor(T * s.output.rate), 100.0);
  if (s.integrator.max_step > 0.0)
    add("integrator.max_step", "solver steps (at least duration / max_step)",
        std::floor(T / s.integrator.max_step), 10.0);
  if (sitl) {
    const auto& p = s.sitl.pipeline;
    add("sitl.sim_step", "replica simulator steps", std::floor(T / p.sim_step), 1.0);
    add("sitl.lpe_interval", "replica estimator updates",
        std::floor(T / std::max(p.lpe_interval, p.sim_step)), 10.0);
    add("sitl.controller_interval", "replica controller calls",
        std::floor(T / std::max(p.controller_interval, p.sim_step)), 10.0);
    if (p.output_clock.mean > 0.0)
      add("sitl.output_clock.mean", "replica output ticks", std::floor(T / p.output_clock.mean),
          1.0);
  }
  return out;
}

}  // namespace dobibs
