// The schema of every Scenario struct: the enum names used in configs, one visit per struct,
// the variant sections and the top-level key order. Private to scenario_io.cpp, which loads
// and dumps scenarios with it; the cross-field checks are in scenario_checks.cpp.
#pragma once

#include <yaml-cpp/yaml.h>

#include <array>
#include <filesystem>
#include <variant>

#include "dobibs/core/controller_registry.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/reference_csv.hpp"
#include "dobibs/io/wind_csv.hpp"
#include "schema.hpp"
#include "sitl_schema.hpp"

namespace dobibs::schema {

// Enum names used in configs.
const Names<ActuatorParams::Model> kActuatorModels = {{"ideal", ActuatorParams::Model::kIdeal},
                                                      {"rotors", ActuatorParams::Model::kRotors}};
const Names<ActuatorParams::Allocation> kAllocations = {
    {"clip", ActuatorParams::Allocation::kClip},
    {"thrust_priority", ActuatorParams::Allocation::kThrustPriority}};
const Names<DisturbanceParams::Model> kDisturbanceModels = {
    {"none", DisturbanceParams::Model::kNone},
    {"constant", DisturbanceParams::Model::kConstant},
    {"linear_drag", DisturbanceParams::Model::kLinearDrag},
    {"quadratic_drag", DisturbanceParams::Model::kQuadraticDrag}};
const Names<WindParams::Model> kWindModels = {{"none", WindParams::Model::kNone},
                                              {"constant", WindParams::Model::kConstant},
                                              {"ou", WindParams::Model::kOrnsteinUhlenbeck},
                                              {"jmavsim", WindParams::Model::kJmavsim},
                                              {"dryden", WindParams::Model::kDryden},
                                              {"von_karman", WindParams::Model::kVonKarman},
                                              {"gust", WindParams::Model::kGust},
                                              {"sinusoid", WindParams::Model::kSinusoid},
                                              {"csv", WindParams::Model::kCsv}};
const Names<TurbulenceParams::Severity> kSeverities = {
    {"light", TurbulenceParams::Severity::kLight},
    {"moderate", TurbulenceParams::Severity::kModerate},
    {"severe", TurbulenceParams::Severity::kSevere}};
const Names<GustParams::Shape> kGustShapes = {
    {"one_minus_cosine", GustParams::Shape::kOneMinusCosine},
    {"step", GustParams::Shape::kStep},
    {"ramp", GustParams::Shape::kRamp}};
// Controller names come from the registry (core/controller_registry.cpp), as --help's and a
// sweep's do; the docs' lists are checked against it (tests/cli/doc_console.py).
const Names<ControllerParams::Type> kControllerTypes = [] {
  Names<ControllerParams::Type> n;
  for (const auto& e : controller_registry()) n.emplace_back(e.name, e.type);
  return n;
}();
const Names<ControllerParams::Mode> kModes = {{"continuous", ControllerParams::Mode::kContinuous},
                                              {"sampled", ControllerParams::Mode::kSampled}};
const Names<ControllerParams::Discretisation> kDiscretisations = {
    {"forward_euler", ControllerParams::Discretisation::kForwardEuler},
    {"adams_bashforth2", ControllerParams::Discretisation::kAdamsBashforth2}};
const Names<YawParams::Law> kYawLaws = {{"none", YawParams::Law::kNone},
                                        {"regulate", YawParams::Law::kRegulate}};
const Names<Figure8Params::Phase> kFigure8Phases = {
    {"integrated", Figure8Params::Phase::kIntegrated}, {"authors", Figure8Params::Phase::kAuthors}};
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

/// vehicle.inertia: 3 principal moments or a 3 x 3 tensor (then `geometry`).
void read_inertia(Reader& r, VehicleParams& p);
void write_inertia(Writer& w, YAML::Emitter& e, VehicleParams& p);
/// vehicle.rotors: a list of rotor mappings.
void read_rotors(Reader& r, std::vector<RotorSpec>& rotors);
void write_rotors(YAML::Emitter& e, std::vector<RotorSpec>& rotors);

template <class V>
void visit(V& v, VehicleParams& p) {
  v("mass", p.mass, range(1e-3, 1e4));
  if constexpr (std::is_same_v<V, Reader>)
    read_inertia(v, p);
  else if constexpr (std::is_same_v<V, Writer>)
    write_inertia(v, v.emitter(), p);
  else
    v("inertia", p.inertia, range(1e-7, 1e4));
  v("gravity", p.gravity, range(0.0, 100.0));
  v("arm_length", p.arm_length, range(1e-3, 100.0));
  if constexpr (std::is_same_v<V, Reader>) {
    for (const char* k : kGeometryKeys)
      if (v.node().find(k)) p.geometry = true;
  }
  // The geometry keys are written only for a vehicle described by them, so that dumps of the
  // paper's vehicle are unchanged.
  if constexpr (std::is_same_v<V, Writer>)
    if (!p.geometry) return;
  v.choice("layout", p.layout, kLayouts);
  v.section("rotor", p.rotor);
  if constexpr (std::is_same_v<V, Reader>)
    read_rotors(v, p.rotors);
  else if constexpr (std::is_same_v<V, Writer>)
    write_rotors(v.emitter(), p.rotors);
  else
    v("rotors", p.rotors);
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
void visit(V& v, AeroParams& p) {
  v("parasitic_linear", p.parasitic_linear, range(0.0, 100.0));
  v("parasitic_quadratic", p.parasitic_quadratic, range(0.0, 100.0));
  v("rotor_drag", p.rotor_drag, range(0.0, 10.0));
  v("translational_lift", p.translational_lift, range(0.0, 100.0));
  v("axial_inflow", p.axial_inflow, range(0.0, 10.0));
}
template <class V>
void visit(V& v, DisturbanceParams& p) {
  v.choice("model", p.model, kDisturbanceModels);
  v("force", p.force, finite());
  v("linear_coefficient", p.linear_coefficient, nonneg());
  v("quadratic_coefficient", p.quadratic_coefficient, nonneg());
  v.section("aero", p.aero);
}
template <class V>
void visit(V& v, TurbulenceParams& p) {
  v.choice("severity", p.severity, kSeverities);
  v("altitude", p.altitude, range(0.0, 304.8));
  v("sigma", p.sigma, range(0.0, 100.0));
  v("scale_length", p.scale_length, range(1e-3, 1e5));
  v("airspeed", p.airspeed, range(0.1, 1000.0));
  v("airspeed_floor", p.airspeed_floor, range(0.1, 1000.0));
}
template <class V>
void visit(V& v, GustParams& p) {
  v.choice("shape", p.shape, kGustShapes);
  v("amplitude", p.amplitude, range(-200.0, 200.0));
  v("onset", p.onset, range(0.0, 1e5));
  v("duration", p.duration, range(1e-3, 1e5));
  v("length", p.length, range(1e-3, 1e6));
  v("period", p.period, range(0.0, 1e5));
}
template <class V>
void visit(V& v, SinusoidParams& p) {
  v("amplitude", p.amplitude, range(-200.0, 200.0));
  v("frequency", p.frequency, range(0.0, 1e4));
  v("phase", p.phase, finite());
}
/// Reads a file name at `key`; a relative name is relative to the config file that names it.
template <class V>
void file_path(V& v, const char* key, std::string& path) {
  v(key, path);
  if constexpr (std::is_same_v<V, Reader>) {
    const ConfigNode* c = v.node().find(key);
    if (c && !path.empty() && !c->file.empty() && c->file[0] != '<' &&
        std::filesystem::path(path).is_relative())
      path = (std::filesystem::path(c->file).parent_path() / path).lexically_normal().string();
  }
}
template <class V>
void visit(V& v, WindCsvParams& p) {
  file_path(v, "path", p.path);
}
template <class V>
void visit(V& v, WindParams& p) {
  v.choice("model", p.model, kWindModels);
  v("mean", p.mean, finite());
  v("time_constant", p.time_constant, positive());
  v("sigma", p.sigma, nonneg());
  v("step", p.step, range(1e-6, 100.0));
  v("initial", p.initial, finite());
  v("stationary_start", p.stationary_start);
  v.section("turbulence", p.turbulence);
  v.section("gust", p.gust);
  v.section("sinusoid", p.sinusoid);
  v.section("csv", p.csv);
  if constexpr (std::is_same_v<V, Reader>)
    if (p.model == WindParams::Model::kCsv && !p.csv.path.empty())
      p.csv.series = load_wind_csv(p.csv.path);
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
// Per-law sections (controller.<entry.section>): one visit per law's parameter struct.
template <class V>
void visit(V& v, Se3Params& p) {
  v("k_x", p.k_x, positive());
  v("k_v", p.k_v, positive());
  v("k_R", p.k_R, positive());
  v("k_Omega", p.k_Omega, positive());
  v("psi_d", p.psi_d, range(-M_PI, M_PI));
}
const Names<Px4Params::VelocityOutput> kPx4VelocityOutputs = {
    {"acceleration", Px4Params::VelocityOutput::kAcceleration},
    {"thrust", Px4Params::VelocityOutput::kThrust}};
template <class V>
void visit(V& v, Px4Params& p) {
  v.choice("velocity_output", p.velocity_output, kPx4VelocityOutputs);
  v("anti_windup", p.anti_windup);
  v("desaturate", p.desaturate);
  for (auto [key, x] : {std::pair{"MPC_XY_P", &p.MPC_XY_P},
                        {"MPC_Z_P", &p.MPC_Z_P},
                        {"MPC_XY_VEL_P_ACC", &p.MPC_XY_VEL_P_ACC},
                        {"MPC_Z_VEL_P_ACC", &p.MPC_Z_VEL_P_ACC},
                        {"MPC_VELD_LP", &p.MPC_VELD_LP},
                        {"MPC_XY_VEL_MAX", &p.MPC_XY_VEL_MAX},
                        {"MPC_Z_VEL_MAX_UP", &p.MPC_Z_VEL_MAX_UP},
                        {"MPC_Z_VEL_MAX_DN", &p.MPC_Z_VEL_MAX_DN},
                        {"MC_ROLL_P", &p.MC_ROLL_P},
                        {"MC_PITCH_P", &p.MC_PITCH_P},
                        {"MC_YAW_P", &p.MC_YAW_P},
                        {"MC_ROLLRATE_MAX", &p.MC_ROLLRATE_MAX},
                        {"MC_PITCHRATE_MAX", &p.MC_PITCHRATE_MAX},
                        {"MC_YAWRATE_MAX", &p.MC_YAWRATE_MAX},
                        {"MC_ROLLRATE_K", &p.MC_ROLLRATE_K},
                        {"MC_PITCHRATE_K", &p.MC_PITCHRATE_K},
                        {"MC_YAWRATE_K", &p.MC_YAWRATE_K},
                        {"rotor_thrust_max", &p.rotor_thrust_max},
                        {"rotor_torque_max", &p.rotor_torque_max}})
    v(key, *x, positive());
  for (auto [key, x] : {std::pair{"MPC_XY_VEL_I_ACC", &p.MPC_XY_VEL_I_ACC},
                        {"MPC_XY_VEL_D_ACC", &p.MPC_XY_VEL_D_ACC},
                        {"MPC_Z_VEL_I_ACC", &p.MPC_Z_VEL_I_ACC},
                        {"MPC_Z_VEL_D_ACC", &p.MPC_Z_VEL_D_ACC},
                        {"MC_ROLLRATE_P", &p.MC_ROLLRATE_P},
                        {"MC_ROLLRATE_I", &p.MC_ROLLRATE_I},
                        {"MC_ROLLRATE_D", &p.MC_ROLLRATE_D},
                        {"MC_ROLLRATE_FF", &p.MC_ROLLRATE_FF},
                        {"MC_RR_INT_LIM", &p.MC_RR_INT_LIM},
                        {"MC_PITCHRATE_P", &p.MC_PITCHRATE_P},
                        {"MC_PITCHRATE_I", &p.MC_PITCHRATE_I},
                        {"MC_PITCHRATE_D", &p.MC_PITCHRATE_D},
                        {"MC_PITCHRATE_FF", &p.MC_PITCHRATE_FF},
                        {"MC_PR_INT_LIM", &p.MC_PR_INT_LIM},
                        {"MC_YAWRATE_P", &p.MC_YAWRATE_P},
                        {"MC_YAWRATE_I", &p.MC_YAWRATE_I},
                        {"MC_YAWRATE_D", &p.MC_YAWRATE_D},
                        {"MC_YAWRATE_FF", &p.MC_YAWRATE_FF},
                        {"MC_YR_INT_LIM", &p.MC_YR_INT_LIM},
                        {"IMU_DGYRO_CUTOFF", &p.IMU_DGYRO_CUTOFF},
                        {"MC_YAW_TQ_CUTOFF", &p.MC_YAW_TQ_CUTOFF}})
    v(key, *x, nonneg());
  v("MPC_TILTMAX_AIR", p.MPC_TILTMAX_AIR, range(0.1, 89.0));
  v("MPC_THR_MIN", p.MPC_THR_MIN, range(0.0, 1.0));
  v("MPC_THR_MAX", p.MPC_THR_MAX, range(1e-3, 1.0));
  v("MPC_THR_HOVER", p.MPC_THR_HOVER, range(1e-3, 1.0));
  v("MPC_THR_XY_MARG", p.MPC_THR_XY_MARG, range(0.0, 1.0));
  v("MC_YAW_WEIGHT", p.MC_YAW_WEIGHT, range(0.0, 1.0));
  v("yaw_sp", p.yaw_sp, range(-M_PI, M_PI));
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
// Every other law's keys in its own section (controller.se3, controller.px4), as before the
// tagged choice, so that configs and sweep keys such as controller.se3.k_x keep their spelling.
template <class V>
void visit_law(V& v, BacksteppingParams& p) {
  visit(v, p);
}
template <class V>
void visit_law(V& v, Se3Params& p) {
  v.section("se3", p);
}
template <class V>
void visit_law(V& v, Px4Params& p) {
  v.section("px4", p);
}

/// A name for each law family (the alternatives of ControllerLaw), for messages and docs.
const std::array<const char*, std::variant_size_v<ControllerLaw>> kLawFamilies = {
    "the backstepping laws", "the SE(3) law", "the PX4-style cascade"};
static_assert(std::is_same_v<std::variant_alternative_t<0, ControllerLaw>, BacksteppingParams> &&
                  std::is_same_v<std::variant_alternative_t<1, ControllerLaw>, Se3Params> &&
                  std::is_same_v<std::variant_alternative_t<2, ControllerLaw>, Px4Params>,
              "kLawFamilies follows the order of ControllerLaw");

/// The keys under controller: that the law family `law_index` declares.
std::vector<std::string> law_keys(std::size_t law_index);
/// ConfigError for a key of another law family than the chosen type's (scenario_io.cpp).
[[noreturn]] void wrong_law_key(const ConfigNode& n, const std::string& key, std::size_t key_law,
                                ControllerParams::Type type);

template <class V>
void visit(V& v, ControllerParams& p) {
  v.choice("type", p.type, kControllerTypes);
  v.choice("mode", p.mode, kModes);
  v("rate", p.rate, range(1e-3, 1e5));
  v.choice("discretisation", p.discretisation, kDiscretisations);
  v.section("loop_rates", p.loop_rates);
  v.section("model", p.model);
  if constexpr (std::is_same_v<V, Reader>) {
    // The tagged choice: type picks the alternative (kept when the family stays, from the
    // family's defaults when it changes), and only that family's keys are accepted.
    p.select(p.type);
    const std::size_t chosen = p.law.index();
    for (const auto& [k, n] : v.node().map)
      for (std::size_t f = 0; f < std::variant_size_v<ControllerLaw>; ++f) {
        if (f == chosen) continue;
        const auto keys = law_keys(f);
        const auto mine = law_keys(chosen);
        if (std::find(keys.begin(), keys.end(), k) != keys.end() &&
            std::find(mine.begin(), mine.end(), k) == mine.end())
          wrong_law_key(n, v.key_path(k.c_str()), f, p.type);
      }
  }
  std::visit([&](auto& law) { visit_law(v, law); }, p.law);
}
template <class V>
void visit(V& v, Figure8Params& p) {
  v("A", p.A, finite());
  v("B", p.B, finite());
  v("center", p.center, finite());
  v("period_start", p.period_start, range(1e-2, 1e6));
  v("period_end", p.period_end, range(1e-2, 1e6));
  v("ramp_duration", p.ramp_duration, nonneg());
  v.choice("phase", p.phase, kFigure8Phases);
  v("authors_pi", p.authors_pi, range(3.0, 3.3));
}
template <class V>
void visit(V& v, HoverParams& p) {
  v("position", p.position, finite());
}
template <class V>
void visit(V& v, CircleParams& p) {
  v("radius", p.radius, nonneg());
  v("center", p.center, finite());
  v("period", p.period, range(1e-2, 1e6));
}
/// trajectory.waypoints / times / yaw: lists of points or numbers (scenario_io.cpp).
void read_points(Reader& r, const char* key, std::vector<Vec3>& out);
void write_points(YAML::Emitter& e, const char* key, std::vector<Vec3>& v);
void read_numbers(Reader& r, const char* key, std::vector<double>& out);
void write_numbers(YAML::Emitter& e, const char* key, std::vector<double>& v);
template <class V>
void list_key(V& v, const char* key, std::vector<Vec3>& p) {
  if constexpr (std::is_same_v<V, Reader>)
    read_points(v, key, p);
  else if constexpr (std::is_same_v<V, Writer>)
    write_points(v.emitter(), key, p);
  else
    v(key, p);
}
template <class V>
void list_key(V& v, const char* key, std::vector<double>& p) {
  if constexpr (std::is_same_v<V, Reader>)
    read_numbers(v, key, p);
  else if constexpr (std::is_same_v<V, Writer>)
    write_numbers(v.emitter(), key, p);
  else
    v(key, p);
}
template <class V>
void visit(V& v, MinSnapParams& p) {
  list_key(v, "waypoints", p.waypoints);
  list_key(v, "times", p.times);
  v("speed", p.speed, range(1e-3, 1e3));
  list_key(v, "yaw", p.yaw);
}
template <class V>
void visit(V& v, CsvReferenceParams& p) {
  file_path(v, "path", p.path);
  v("cutoff", p.cutoff, range(0.0, 1e4));
  if constexpr (std::is_same_v<V, Reader>)
    if (!p.path.empty()) p.path_data = load_reference_csv(p.path);
}
template <class V>
void visit(V& v, LissajousParams& p) {
  v("amplitude", p.amplitude, finite());
  v("frequency", p.frequency, range(0.0, 1e3));
  v("phase", p.phase, finite());
  v("center", p.center, finite());
}
template <class V>
void visit(V& v, StepParams& p) {
  v("from", p.from, finite());
  v("to", p.to, finite());
  v("time", p.time, range(0.0, 1e5));
  v("yaw_from", p.yaw_from, finite());
  v("yaw_to", p.yaw_to, finite());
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
template <class V>
void visit(V& v, MetricsParams& p) {
  v("window_start", p.window_start, nonneg());
  v("window_end", p.window_end, positive());
}

// A section whose `type` picks one alternative of a std::variant (config.hpp: VariantSection).
// `names` gives each alternative's type name in the variant's order. Reading keeps the current
// alternative's values when the type stays and starts from the defaults when it changes.
template <class... P>
void read_variant(Reader& r, const char* key, std::variant<P...>& t,
                  const std::array<const char*, sizeof...(P)>& names) {
  const ConfigNode* c = r.get(key);
  if (!c) return;
  Reader sub(*c, r.key_path(key), r.locations());
  const std::size_t before = t.index();
  std::string type = names[before];
  sub("type", type);
  std::size_t i = 0;
  bool found = false;
  auto try_alternative = [&](auto tag) {
    using Alt = typename decltype(tag)::type;
    if (!found && type == names[i]) {
      Alt p = before == i ? std::get<Alt>(t) : Alt{};
      visit(sub, p);
      t = p;
      found = true;
    }
    ++i;
  };
  (try_alternative(std::type_identity<P>{}), ...);
  if (!found)
    bad(*c->find("type"), sub.key_path("type"),
        "one of " + join_names(std::vector<std::string>(names.begin(), names.end())));
  sub.finish();
}

template <class... P>
void write_variant(Writer& w, YAML::Emitter& e, const char* key, std::variant<P...>& t,
                   const std::array<const char*, sizeof...(P)>& names) {
  e << YAML::Key << key << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "type" << YAML::Value << names[t.index()];
  std::visit([&](auto& p) { visit(w, p); }, t);
  e << YAML::EndMap;
}

const std::array<const char*, 7> kTrajectoryTypes = {"figure8", "hover",     "circle", "min_snap",
                                                     "csv",     "lissajous", "step"};
static_assert(
    std::is_same_v<std::variant_alternative_t<0, TrajectoryParams>, Figure8Params> &&
        std::is_same_v<std::variant_alternative_t<1, TrajectoryParams>, HoverParams> &&
        std::is_same_v<std::variant_alternative_t<2, TrajectoryParams>, CircleParams> &&
        std::is_same_v<std::variant_alternative_t<3, TrajectoryParams>, MinSnapParams> &&
        std::is_same_v<std::variant_alternative_t<4, TrajectoryParams>, CsvReferenceParams> &&
        std::is_same_v<std::variant_alternative_t<5, TrajectoryParams>, LissajousParams> &&
        std::is_same_v<std::variant_alternative_t<6, TrajectoryParams>, StepParams>,
    "kTrajectoryTypes follows the order of TrajectoryParams");

/// Lists the keys a visit declares: every top-level key, and which of them are sections.
struct KeyLister {
  std::vector<std::string> keys, sections;
  template <class T, class... Rest>
  void operator()(const char* key, T&, Rest&&...) {
    keys.emplace_back(key);
  }
  template <class E, class N>
  void choice(const char* key, E&, const N&) {
    keys.emplace_back(key);
  }
  template <class S>
  void section(const char* key, S&) {
    keys.emplace_back(key);
    sections.emplace_back(key);
  }
};

template <class V>
void visit_top(V& v, Scenario& s) {
  v("name", s.name);
  v("seed", s.seed);
  v("duration", s.duration, range(1e-3, 1e5));
  v.section("vehicle", s.vehicle);
  v.section("actuator", s.actuator);
  v.section("disturbance", s.disturbance);
  v.section("wind", s.wind);
  v.section("sensors", s.sensors);
  v.section("controller", s.controller);
}
template <class V>
void visit_rest(V& v, Scenario& s) {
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
