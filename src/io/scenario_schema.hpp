// The schema of the Scenario structs whose visits are not beside them (the "one of N" sections
// disturbance, wind and trajectory have theirs in core/*_params.hpp): the enum names used in
// configs, one visit per struct and the top-level key order. Private to scenario_io.cpp, which
// loads and dumps scenarios with it; the cross-field checks are in scenario_checks.cpp.
#pragma once

#include <yaml-cpp/yaml.h>

#include <array>
#include <filesystem>
#include <variant>

#include "dobibs/core/controller_registry.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/reference_csv.hpp"
#include "dobibs/io/wind_csv.hpp"
#include "plugin_schema.hpp"
#include "schema.hpp"
#include "sitl_schema.hpp"

namespace dobibs::schema {

class Digest;  // schema_digest.hpp

// Enum names used in configs.
const Names<ActuatorParams::Model> kActuatorModels = {{"ideal", ActuatorParams::Model::kIdeal},
                                                      {"rotors", ActuatorParams::Model::kRotors}};
const Names<ActuatorParams::Allocation> kAllocations = {
    {"clip", ActuatorParams::Allocation::kClip},
    {"thrust_priority", ActuatorParams::Allocation::kThrustPriority}};
// Controller names come from the registry (core/controller_registry.cpp), as --help's and a
// sweep's do, each selecting its law family's alternative of ControllerLaw; the docs' lists are
// checked against it (tests/cli/doc_console.py).
const Names<ControllerParams::Type> kControllerTypes = [] {
  Names<ControllerParams::Type> n;
  for (const auto& e : controller_registry()) n.emplace_back(e.name, e.type);
  return n;
}();
const Choice<ControllerParams::Type> kControllerChoice = [] {
  Choice<ControllerParams::Type> c;
  for (const auto& e : controller_registry())
    c.options.push_back({e.name, e.type, e.law().index()});
  // Each family's struct names itself in messages (kFamily), in ControllerLaw's order.
  [&]<class... P>(std::variant<P...>*) {
    c.labels = {P::kFamily...};
  }(static_cast<ControllerLaw*>(nullptr));
  return c;
}();
const Names<ControllerParams::Mode> kModes = {{"continuous", ControllerParams::Mode::kContinuous},
                                              {"sampled", ControllerParams::Mode::kSampled}};
const Names<ControllerParams::Discretisation> kDiscretisations = {
    {"forward_euler", ControllerParams::Discretisation::kForwardEuler},
    {"adams_bashforth2", ControllerParams::Discretisation::kAdamsBashforth2}};
const Names<YawParams::Law> kYawLaws = {{"none", YawParams::Law::kNone},
                                        {"regulate", YawParams::Law::kRegulate}};
const Names<IntegratorParams::Method> kMethods = {
    {"adams", IntegratorParams::Method::kAdams},
    {"bdf", IntegratorParams::Method::kBdf},
    {"dp54", IntegratorParams::Method::kDormandPrince54},
    {"bs32", IntegratorParams::Method::kBogackiShampine32},
    {"rk4", IntegratorParams::Method::kRk4}};

const Names<RotorLayout> kLayouts = {{"quad_x", RotorLayout::kQuadX},
                                     {"quad_plus", RotorLayout::kQuadPlus},
                                     {"hexa_x", RotorLayout::kHexaX},
                                     {"hexa_plus", RotorLayout::kHexaPlus},
                                     {"octo_x", RotorLayout::kOctoX}};
const Names<MotorModel> kMotorModels = {{"thrust_lag", MotorModel::kThrustLag},
                                        {"rotor_speed", MotorModel::kRotorSpeed}};

template <class V>
void visit(V& v, RotorSpec& p) {
  v("position", p.position, range(-100.0, 100.0));
  v("axis", p.axis, range(-1.0, 1.0));
  v("spin", p.spin);
  v("max_thrust", p.max_thrust, positive());
  v("min_thrust", p.min_thrust, nonneg());
  v("max_speed", p.max_speed, positive());
  v("min_speed", p.min_speed, nonneg());
  v("torque_ratio", p.torque_ratio, nonneg());
  v("thrust_coefficient", p.thrust_coefficient, positive());
  v("torque_coefficient", p.torque_coefficient, nonneg());
  v("time_constant", p.time_constant, range(1e-5, 10.0));
  v("time_constant_down", p.time_constant_down, range(1e-5, 10.0));
}
template <class V>
void visit(V& v, VehicleMotorParams& p) {
  v.choice("model", p.model, kMotorModels);
}
template <class V>
void visit(V& v, RotorAeroParams& p) {
  v("rotor_drag", p.rotor_drag, range(0.0, 10.0));
  v("induced_inflow", p.induced_inflow, range(0.0, 10.0));
  v("translational_lift", p.translational_lift, range(0.0, 100.0));
  v("flapping", p.flapping, range(0.0, 10.0));
  v("frame_drag", p.frame_drag, range(0.0, 100.0));
}

/// The keys that describe a vehicle by its geometry (VehicleParams::geometry).
inline constexpr std::array<const char*, 5> kGeometryKeys = {"layout", "rotor", "rotors", "motor",
                                                             "aero"};

// inertia: 3 principal moments or a 3 x 3 tensor (which makes the vehicle a geometry one).
template <class V>
void visit(V& v, VehicleParams& p) {
  v("mass", p.mass, range(1e-3, 1e4));
  v("inertia", p.inertia, p.inertia_tensor, range(1e-7, 1e4));
  v("gravity", p.gravity, range(0.0, 100.0));
  v("arm_length", p.arm_length, range(1e-3, 100.0));
  if constexpr (std::is_same_v<V, Reader>) {
    for (const char* k : kGeometryKeys)
      if (v.node().find(k)) p.geometry = true;
    if (p.inertia_tensor) p.geometry = true;
  }
  // The geometry keys are written (and digested) only for a vehicle described by them, so that
  // dumps and sweep record hashes of the paper's vehicle are unchanged.
  if constexpr (std::is_same_v<V, Writer> || std::is_same_v<V, Digest>)
    if (!p.geometry) return;
  v.choice("layout", p.layout, kLayouts);
  v.section("rotor", p.rotor);
  v.list("rotors", p.rotors);
  v.section("motor", p.motor);
  v.section("aero", p.aero);
}
template <class V>
void visit(V& v, ActuatorParams& p) {
  v.choice("model", p.model, kActuatorModels);
  v("time_constant", p.time_constant, range(1e-5, 10.0));
  v("max_rotor_thrust", p.max_rotor_thrust, positive());
  v("max_reaction_torque", p.max_reaction_torque, positive());
  v("thrust_scale", p.thrust_scale, range(1e-3, 100.0));
  v("thrust_bias", p.thrust_bias, finite());
  v("reaction_from_command", p.reaction_from_command);
  v.choice("allocation", p.allocation, kAllocations);
}
template <class V>
void visit(V& v, SensorChannel& p) {
  v("noise_std", p.noise_std, nonneg());
  v("rate", p.rate, range(0.0, 1e5));
  v("delay", p.delay, range(0.0, 10.0));
  v("lowpass_cutoff", p.lowpass_cutoff, range(0.0, 1e5));
}
template <class V>
void visit(V& v, SensorParams& p) {
  v.section("position", p.position);
  v.section("velocity", p.velocity);
  v.section("attitude", p.attitude);
  v.section("body_rate", p.body_rate);
}
template <class V>
void visit(V& v, BacksteppingGains& p) {
  v("k1", p.k1, positive());
  v("k2", p.k2, positive());
  v("k3", p.k3, positive());
  v("k4", p.k4, positive());
  v("k5", p.k5, positive());
  v("k_df", p.k_df, positive());
}
template <class V>
void visit(V& v, ControllerClamps& p) {
  v("enabled", p.enabled);
  v("delta1", p.delta1, positive());
  v("thrust", p.thrust, positive());
  v("z", p.z, positive());
}
template <class V>
void visit(V& v, YawParams& p) {
  v.choice("law", p.law, kYawLaws);
  v("k_psi", p.k_psi, positive());
  v("k_r", p.k_r, positive());
  v("psi_d", p.psi_d, range(-M_PI, M_PI));
}
template <class V>
void visit(V& v, ControllerModel& p) {
  v("mass", p.mass, range(1e-3, 1e4));
  v("inertia", p.inertia, range(1e-7, 1e4));
  v("gravity", p.gravity, range(0.0, 100.0));
}
// A plug-in's keys (controller.plugin): its library and the parameters its schema declares;
// reading loads the library and checks the parameters against it (plugin_schema.cpp).
template <class V>
void visit(V& v, std::vector<PluginParamValue>& params) {
  for (auto& q : params) {
    if (q.kind == PluginParamValue::Kind::kBoolean) {
      bool b = q.value != 0.0;
      v(q.name.c_str(), b);
    } else if (q.kind == PluginParamValue::Kind::kInteger) {
      long n = static_cast<long>(q.value);
      v(q.name.c_str(), n);
    } else {
      v(q.name.c_str(), q.value);
    }
  }
}
template <class V>
void visit(V& v, PluginParams& p) {
  if constexpr (std::is_same_v<V, Reader>) {
    read_plugin(v, p);
  } else {
    v("library", p.library);
    v.section("params", p.params);
  }
}
template <class V>
void visit(V& v, ControllerParams::LoopRates& p) {
  v("position", p.position, range(1e-3, 1e5));
  v("attitude", p.attitude, range(1e-3, 1e5));
}
// The backstepping family's keys sit flat in controller: (the paper's configs).
template <class V>
void visit(V& v, BacksteppingParams& p) {
  v.section("gains", p.gains);
  v.section("clamps", p.clamps);
  v.section("yaw", p.yaw);
  v("initial_thrust", p.initial_thrust, positive());
  v("min_thrust", p.min_thrust, positive());
}
// A plug-in's keys in controller.plugin (plugin_schema.hpp).
template <class V>
void visit_alternative(V& v, PluginParams& p) {
  v.section("plugin", p);
  if constexpr (std::is_same_v<V, Reader>) require_plugin_library(v, p);
}

// type selects the law family's alternative; the control loop's keys and the law's model are
// common to every law.
template <class V>
void visit(V& v, ControllerParams& p) {
  v.one_of("type", p.type, p.law, kControllerChoice);
  v.choice("mode", p.mode, kModes);
  v("rate", p.rate, range(1e-3, 1e5));
  v.choice("discretisation", p.discretisation, kDiscretisations);
  v.section("loop_rates", p.loop_rates);
  v.section("model", p.model);
}
template <class V>
void visit(V& v, InitialState& p) {
  v("position", p.position, finite());
  v("velocity", p.velocity, finite());
  v("euler", p.euler, range(-M_PI, M_PI));
  v("body_rate", p.body_rate, finite());
}
template <class V>
void visit(V& v, IntegratorParams& p) {
  v.choice("method", p.method, kMethods);
  v("rtol", p.rtol, range(1e-14, 1e-1));
  v("atol", p.atol, range(1e-16, 1.0));
  v("atol_rotor", p.atol_rotor, range(1e-16, 10.0));
  v("max_step", p.max_step, nonneg());
  v("max_steps", p.max_steps, range(1, 1e9));
}
template <class V>
void visit(V& v, OutputParams& p) {
  v("rate", p.rate, range(1e-3, 1e6));
  v("path", p.path);
  v("reference_derivatives", p.reference_derivatives);
}
template <class V>
void visit(V& v, LimitsParams& p) {
  v("max_tilt", p.max_tilt, range(1e-3, M_PI));
  v("ground_z", p.ground_z, finite());
  v("max_position_error", p.max_position_error, positive());
  v("max_work", p.max_work, range(1.0, 1e18));
}
const Names<MetricsParams::Error> kMetricErrors = {{"truth", MetricsParams::Error::kTruth},
                                                   {"estimate", MetricsParams::Error::kEstimate}};
template <class V>
void visit(V& v, MetricsParams& p) {
  v("window_start", p.window_start, nonneg());
  v("window_end", p.window_end, positive());
  v.choice("error", p.error, kMetricErrors);
}

/// Every section but `sitl:` (read preset-first and written only when on: sitl_schema.hpp).
template <class V>
void visit_scenario(V& v, Scenario& s) {
  v("name", s.name);
  v("seed", s.seed);
  v("duration", s.duration, range(1e-3, 1e5));
  v.section("vehicle", s.vehicle);
  v.section("actuator", s.actuator);
  v.section("disturbance", s.disturbance);
  v.section("wind", s.wind);
  v.section("sensors", s.sensors);
  v.section("controller", s.controller);
  v.section("trajectory", s.trajectory);
  v.section("initial", s.initial);
  v.section("integrator", s.integrator);
  v.section("output", s.output);
  v.section("limits", s.limits);
  v.section("metrics", s.metrics);
}
/// The `sitl:` section is written only when on, so that dumps of other scenarios are unchanged.
void write_sitl(Writer& w, Scenario& s) {
  if (s.sitl.enabled) w.section("sitl", s.sitl);
}

}  // namespace dobibs::schema
