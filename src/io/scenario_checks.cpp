// The cross-field checks of a loaded scenario: what no single key's range can say (windows
// within the run, sampled channels, discrete laws in sampled mode, the SITL replica's
// requirements, wind-model consistency). Each error names the key and where it was read.
#include <cmath>
#include <string>

#include "dobibs/core/controller_registry.hpp"
#include "dobibs/core/turbulence.hpp"
#include "dobibs/io/config.hpp"
#include "schema.hpp"

namespace dobibs {

namespace schema {

namespace {

[[noreturn]] void cross_error(const Locations& loc, const std::string& key, const std::string& msg) {
  auto it = loc.find(key);
  const bool known = it != loc.end() && !it->second.empty();
  throw ConfigError((known ? it->second + ": " : std::string()) + key + ": " + msg);
}

void check_wind_models(const WindParams& w, const Locations& loc) {
  using M = WindParams::Model;
  if (w.model == M::kCsv && w.csv.path.empty())
    cross_error(loc, "wind.csv.path", "expected a CSV file name (t,wn,we,wd) for wind.model csv");
  if (w.initial && w.model != M::kOrnsteinUhlenbeck && w.model != M::kJmavsim)
    cross_error(loc, "wind.initial", "expected null: an initial wind applies to wind.model ou and jmavsim only");
  if (w.model == M::kGust && w.gust.period > 0.0 && w.gust.shape != GustParams::Shape::kOneMinusCosine)
    cross_error(loc, "wind.gust.period", "expected 0: only the one_minus_cosine gust repeats");
  const double d = w.gust.length ? *w.gust.length / turbulence_airspeed(w.turbulence, w.mean) : w.gust.duration;
  if (w.model == M::kGust && w.gust.period > 0.0 && w.gust.period < d)
    cross_error(loc, "wind.gust.period", "expected a period of at least the gust duration (" + format_double(d) + " s)");
  if (w.model == M::kDryden || w.model == M::kVonKarman) {
    // The filters' fastest time constant is ~0.1 L / V; the exact discretisation holds for any
    // step, but a step far beyond L / V samples the gust too coarsely to mean anything.
    const TurbulenceScales sc = resolve_scales(w.turbulence);
    const double T = sc.length.minCoeff() / turbulence_airspeed(w.turbulence, w.mean);
    if (w.step > T)
      cross_error(loc, "wind.step", "expected a step below the shortest turbulence time scale L/V = " +
                                        format_double(T) + " s");
  }
}

}  // namespace

void check_scenario_at(const Scenario& s, const Locations& loc) {
  const double T = s.duration;
  if (s.metrics.window_start >= T)
    cross_error(loc, "metrics.window_start",
                "expected a time before the end of the run (duration " + format_double(T) +
                    " s), got " + format_double(s.metrics.window_start) +
                    (loc.count("metrics.window_start") ? "" : " (the default; set metrics.window_start)"));
  if (s.metrics.window_end) {
    if (*s.metrics.window_end > T + 1e-9)
      cross_error(loc, "metrics.window_end",
                  "expected a time within the run (<= duration " + format_double(T) + " s), got " +
                      format_double(*s.metrics.window_end));
    if (*s.metrics.window_end <= s.metrics.window_start)
      cross_error(loc, "metrics.window_end", "expected a time after metrics.window_start");
  }
  const SensorChannel* ch[4] = {&s.sensors.position, &s.sensors.velocity, &s.sensors.attitude,
                                &s.sensors.body_rate};
  const char* names[4] = {"position", "velocity", "attitude", "body_rate"};
  for (int i = 0; i < 4; ++i) {
    const std::string base = std::string("sensors.") + names[i];
    if (ch[i]->rate == 0.0 && (ch[i]->noise_std.maxCoeff() > 0.0 || ch[i]->delay > 0.0 ||
                               ch[i]->lowpass_cutoff > 0.0))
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
  if (s.controller.mode == ControllerParams::Mode::kSampled && s.controller.rate * T > 1e8)
    cross_error(loc, "controller.rate", "rate x duration exceeds 1e8 controller ticks");
  if (s.output.rate * T > 1e7)
    cross_error(loc, "output.rate", "rate x duration exceeds 1e7 output samples");
  if (s.output.path.empty()) cross_error(loc, "output.path", "expected a file name, got ''");
  if (s.wind.model == WindParams::Model::kJmavsim && s.wind.step >= s.wind.time_constant)
    cross_error(loc, "wind.step", "expected a step below wind.time_constant for the jmavsim recurrence");
  if (s.sitl.enabled && s.controller.mode != ControllerParams::Mode::kSampled)
    cross_error(loc, "sitl.enabled", "the SITL replica runs the controller in its pipeline: "
                                     "expected controller.mode: sampled");
  if (s.sitl.enabled && s.actuator.model != ActuatorParams::Model::kRotors)
    cross_error(loc, "sitl.enabled", "the SITL replica drives rotors: expected actuator.model: rotors");
  if (const auto& pr = s.sitl.procedure; pr.enabled) {
    if (!s.sitl.enabled)
      cross_error(loc, "sitl.procedure.enabled",
                  "the take-off/hover procedure is part of the SITL replica: expected sitl.enabled: true");
    const double z0 = pr.start ? pr.start->z() : -pr.start_height;
    if (s.limits.ground_z && !(z0 < *s.limits.ground_z))
      cross_error(loc, pr.start ? "sitl.procedure.start" : "sitl.procedure.start_height",
                  "expected a start above the ground (start z < limits.ground_z, NED)");
  }
  check_wind_models(s.wind, loc);
  if (s.controller.initial_thrust && s.controller.initial_thrust <= s.controller.min_thrust)
    cross_error(loc, "controller.initial_thrust",
                "expected a thrust above controller.min_thrust (default: the controller model's "
                "m g), got " + format_double(*s.controller.initial_thrust));
}

}  // namespace schema

void check_scenario(const Scenario& s) { schema::check_scenario_at(s, schema::Locations{}); }

}  // namespace dobibs
