// Scenarios <-> config trees: the schema of every Scenario struct (one visit per struct), the
// variant sections, the cross-field checks, the derived defaults, and load/dump.
#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <variant>

#include "dobibs/core/controller_registry.hpp"
#include "dobibs/core/turbulence.hpp"
#include "dobibs/io/wind_csv.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/sitl/replica.hpp"
#include "schema.hpp"

namespace dobibs {

namespace schema {

// Enum names used in configs.
const Names<ActuatorParams::Model> kActuatorModels = {{"ideal", ActuatorParams::Model::kIdeal},
                                                      {"rotors", ActuatorParams::Model::kRotors}};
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
const Names<GustParams::Shape> kGustShapes = {{"one_minus_cosine", GustParams::Shape::kOneMinusCosine},
                                              {"step", GustParams::Shape::kStep},
                                              {"ramp", GustParams::Shape::kRamp}};
// Controller names come from the registry (the only list of controllers).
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
const Names<Figure8Params::Phase> kFigure8Phases = {{"integrated", Figure8Params::Phase::kIntegrated},
                                                    {"authors", Figure8Params::Phase::kAuthors}};
const Names<IntegratorParams::Method> kMethods = {{"adams", IntegratorParams::Method::kAdams},
                                                  {"bdf", IntegratorParams::Method::kBdf},
                                                  {"dp54", IntegratorParams::Method::kDormandPrince54},
                                                  {"bs32", IntegratorParams::Method::kBogackiShampine32},
                                                  {"rk4", IntegratorParams::Method::kRk4}};

// The SITL replica (`sitl:`, issue 15): a preset, the ablation switches, then every parameter.
using sitl::AuthorsCodeParams;
using sitl::SitlPipelineParams;
using sitl::SitlReplicaParams;
const Names<SitlReplicaParams::Delays> kSitlDelays = {{"authors", SitlReplicaParams::Delays::kAuthors},
                                                      {"matched", SitlReplicaParams::Delays::kMatched}};
const Names<SitlReplicaParams::Rates> kSitlRates = {{"authors", SitlReplicaParams::Rates::kAuthors},
                                                    {"250hz", SitlReplicaParams::Rates::k250Hz}};
const Names<bool> kSitlEstimators = {{"lpe", false}, {"truth", true}};
const Names<SitlPipelineParams::Allocation> kSitlMixers = {
    {"px4_quad_wide", SitlPipelineParams::Allocation::kPx4QuadWide},
    {"ideal", SitlPipelineParams::Allocation::kIdeal}};
const Names<SitlPipelineParams::OutputStage> kSitlOutputs = {
    {"authors", SitlPipelineParams::OutputStage::kAuthors},
    {"ideal", SitlPipelineParams::OutputStage::kIdeal}};
const Names<AuthorsCodeParams::Reset> kSitlResets = {
    {"none", AuthorsCodeParams::Reset::kNone},
    {"every_loop_after_use", AuthorsCodeParams::Reset::kEveryLoopAfterUse},
    {"before_switch_on", AuthorsCodeParams::Reset::kBeforeSwitchOn}};
const Names<AuthorsCodeParams::ULaw> kSitlULaws = {{"stored", AuthorsCodeParams::ULaw::kStored},
                                                   {"updated", AuthorsCodeParams::ULaw::kUpdated}};
const Names<AuthorsCodeParams::ThrustOutput> kSitlThrustOutputs = {
    {"law", AuthorsCodeParams::ThrustOutput::kLaw},
    {"pid2019", AuthorsCodeParams::ThrustOutput::kPid2019}};

template <class V> void visit(V& v, sitl::JitterParams& p) {
  v("mean", p.mean, range(1e-4, 10.0));
  v("spread", p.spread, nonneg());
  v("quantum", p.quantum, nonneg());
  v("min_period", p.min_period, nonneg());
}
template <class V> void visit(V& v, sitl::JmavsimSensorParams& p) {
  v("noise_acc", p.noise_acc, nonneg());
  v("noise_gyo", p.noise_gyo, nonneg());
  v("noise_mag", p.noise_mag, nonneg());
  v("noise_prs", p.noise_prs, nonneg());
  v("gps_interval", p.gps_interval, range(1e-3, 10.0));
  v("gps_delay", p.gps_delay, range(0.0, 10.0));
  v("gps_noise_std_dev", p.gps_noise_std_dev, nonneg());
  v("gps_correlation_time", p.gps_correlation_time, range(1.0, 1e9));
}
template <class V> void visit(V& v, sitl::LpeParams& p) {
  v("gps_delay", p.gps_delay, range(0.0, 0.5));
  v("x_lp", p.x_lp, positive());
  v("acc_xy", p.acc_xy, positive());
  v("acc_z", p.acc_z, positive());
  v("bar_z", p.bar_z, positive());
  v("gps_xy", p.gps_xy, positive());
  v("gps_z", p.gps_z, positive());
  v("gps_vxy", p.gps_vxy, positive());
  v("gps_vz", p.gps_vz, positive());
  v("pn_p", p.pn_p, nonneg());
  v("pn_v", p.pn_v, nonneg());
  v("pn_b", p.pn_b, nonneg());
  v("gravity", p.gravity, range(0.0, 100.0));
}
template <class V> void visit(V& v, sitl::AttitudeQParams& p) {
  v("w_acc", p.w_acc, nonneg());
  v("w_mag", p.w_mag, nonneg());
  v("w_gyro_bias", p.w_gyro_bias, nonneg());
  v("bias_max", p.bias_max, nonneg());
  v("lp_cutoff", p.lp_cutoff, positive());
}
template <class V> void visit(V& v, sitl::OutputPathParams& p) {
  v("hover_thrust", p.hover_thrust, finite());
  v("thrust_gain", p.thrust_gain, positive());
  v("hover_normalised", p.hover_normalised, range(0.0, 1.0));
  v("thrust_min", p.thrust_min, range(0.0, 1.0));
  v("thrust_max", p.thrust_max, range(0.0, 1.0));
  v("inertia", p.inertia, positive());
  v("torque_max", p.torque_max, range(0.0, 1.0));
}
template <class V> void visit(V& v, AuthorsCodeParams& p) {
  v("enabled", p.enabled);
  v.choice("integrator_reset", p.integrator_reset, kSitlResets);
  v("integrate_then_use", p.integrate_then_use);
  v.choice("u_in_law", p.u_in_law, kSitlULaws);
  v("clamp_delta1", p.clamp_delta1, nonneg());
  v("clamp_u", p.clamp_u, nonneg());
  v("clamp_z", p.clamp_z, nonneg());
  v("dhat_clamp", p.dhat_clamp, nonneg());
  v("z_stop", p.z_stop, nonneg());
  v.choice("thrust_output", p.thrust_output, kSitlThrustOutputs);
  v("torque_extras", p.torque_extras);
  v("authors_yaw", p.authors_yaw);
  v("k_psi1", p.k_psi1, nonneg());
  v("k_psi2", p.k_psi2, nonneg());
}
template <class V> void visit(V& v, SitlReplicaParams& p) {
  v("enabled", p.enabled);
  v("preset", p.preset);
  v.choice("estimator", p.pipeline.estimator_truth, kSitlEstimators);
  v.choice("delays", p.delays, kSitlDelays);
  v.choice("rates", p.rates, kSitlRates);
  v.choice("mixer", p.pipeline.allocation, kSitlMixers);
  v.choice("output_path", p.pipeline.output_stage, kSitlOutputs);
  v("one_step_latency", p.one_step_latency);
  v("sim_step", p.pipeline.sim_step, range(1e-4, 1.0));
  v("lpe_interval", p.pipeline.lpe_interval, range(0.0, 1.0));
  v("controller_interval", p.pipeline.controller_interval, range(0.0, 1.0));
  v("gps_driver_sleep", p.pipeline.gps_driver.sleep, range(1e-3, 10.0));
  v("hover_thrust", p.pipeline.hover_thrust, positive());
  v.section("output_clock", p.pipeline.output_clock);
  v.section("sensors", p.pipeline.sensors);
  v.section("lpe", p.pipeline.lpe);
  v.section("attitude", p.pipeline.attitude);
  v.section("output", p.pipeline.output);
  v.section("code", p.code);
}

/// `sitl:` — the preset (2019 | 2020) fills every key first; the other keys override it.
void read_sitl(Reader& r, SitlReplicaParams& p) {
  const ConfigNode* c = r.get("sitl");
  if (!c) return;
  if (c->kind == ConfigNode::Kind::kMap) {
    if (const ConfigNode* pr = c->find("preset")) {
      const std::string name = node_to_string(*pr, "sitl.preset");
      if (name == "2019") p = sitl::sitl_preset_2019();
      else if (name == "2020") p = sitl::sitl_preset_2020();
      else if (!name.empty()) bad(*pr, "sitl.preset", "one of 2019, 2020");
    }
  }
  Reader sub(*c, "sitl", r.locations());
  visit(sub, p);
  sub.finish();
}

template <class V> void visit(V& v, VehicleParams& p) {
  v("mass", p.mass, range(1e-3, 1e4));
  v("inertia", p.inertia, range(1e-7, 1e4));
  v("gravity", p.gravity, range(0.0, 100.0));
  v("arm_length", p.arm_length, range(1e-3, 100.0));
}
template <class V> void visit(V& v, ActuatorParams& p) {
  v.choice("model", p.model, kActuatorModels);
  v("time_constant", p.time_constant, range(1e-5, 10.0));
  v("max_rotor_thrust", p.max_rotor_thrust, positive());
  v("max_reaction_torque", p.max_reaction_torque, positive());
  v("thrust_scale", p.thrust_scale, range(1e-3, 100.0));
  v("thrust_bias", p.thrust_bias, finite());
  v("reaction_from_command", p.reaction_from_command);
}
template <class V> void visit(V& v, AeroParams& p) {
  v("parasitic_linear", p.parasitic_linear, range(0.0, 100.0));
  v("parasitic_quadratic", p.parasitic_quadratic, range(0.0, 100.0));
  v("rotor_drag", p.rotor_drag, range(0.0, 10.0));
  v("translational_lift", p.translational_lift, range(0.0, 100.0));
  v("axial_inflow", p.axial_inflow, range(0.0, 10.0));
}
template <class V> void visit(V& v, DisturbanceParams& p) {
  v.choice("model", p.model, kDisturbanceModels);
  v("force", p.force, finite());
  v("linear_coefficient", p.linear_coefficient, nonneg());
  v("quadratic_coefficient", p.quadratic_coefficient, nonneg());
  v.section("aero", p.aero);
}
template <class V> void visit(V& v, TurbulenceParams& p) {
  v.choice("severity", p.severity, kSeverities);
  v("altitude", p.altitude, range(0.0, 304.8));
  v("sigma", p.sigma, range(0.0, 100.0));
  v("scale_length", p.scale_length, range(1e-3, 1e5));
  v("airspeed", p.airspeed, range(0.1, 1000.0));
  v("airspeed_floor", p.airspeed_floor, range(0.1, 1000.0));
}
template <class V> void visit(V& v, GustParams& p) {
  v.choice("shape", p.shape, kGustShapes);
  v("amplitude", p.amplitude, range(-200.0, 200.0));
  v("onset", p.onset, range(0.0, 1e5));
  v("duration", p.duration, range(1e-3, 1e5));
  v("length", p.length, range(1e-3, 1e6));
  v("period", p.period, range(0.0, 1e5));
}
template <class V> void visit(V& v, SinusoidParams& p) {
  v("amplitude", p.amplitude, range(-200.0, 200.0));
  v("frequency", p.frequency, range(0.0, 1e4));
  v("phase", p.phase, finite());
}
template <class V> void visit(V& v, WindCsvParams& p) {
  v("path", p.path);
  if constexpr (std::is_same_v<V, Reader>) {
    // A relative path is relative to the config file that names it.
    const ConfigNode* c = v.node().find("path");
    if (c && !p.path.empty() && !c->file.empty() && c->file[0] != '<' &&
        std::filesystem::path(p.path).is_relative())
      p.path = (std::filesystem::path(c->file).parent_path() / p.path).lexically_normal().string();
  }
}
template <class V> void visit(V& v, WindParams& p) {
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
    if (p.model == WindParams::Model::kCsv && !p.csv.path.empty()) p.csv.series = load_wind_csv(p.csv.path);
}
template <class V> void visit(V& v, SensorChannel& p) {
  v("noise_std", p.noise_std, nonneg());
  v("rate", p.rate, range(0.0, 1e5));
  v("delay", p.delay, range(0.0, 10.0));
  v("lowpass_cutoff", p.lowpass_cutoff, range(0.0, 1e5));
}
template <class V> void visit(V& v, SensorParams& p) {
  v.section("position", p.position);
  v.section("velocity", p.velocity);
  v.section("attitude", p.attitude);
  v.section("body_rate", p.body_rate);
}
template <class V> void visit(V& v, BacksteppingGains& p) {
  v("k1", p.k1, positive());
  v("k2", p.k2, positive());
  v("k3", p.k3, positive());
  v("k4", p.k4, positive());
  v("k5", p.k5, positive());
  v("k_df", p.k_df, positive());
}
template <class V> void visit(V& v, ControllerClamps& p) {
  v("enabled", p.enabled);
  v("delta1", p.delta1, positive());
  v("thrust", p.thrust, positive());
  v("z", p.z, positive());
}
template <class V> void visit(V& v, YawParams& p) {
  v.choice("law", p.law, kYawLaws);
  v("k_psi", p.k_psi, positive());
  v("k_r", p.k_r, positive());
  v("psi_d", p.psi_d, range(-M_PI, M_PI));
}
template <class V> void visit(V& v, ControllerModel& p) {
  v("mass", p.mass, range(1e-3, 1e4));
  v("inertia", p.inertia, range(1e-7, 1e4));
  v("gravity", p.gravity, range(0.0, 100.0));
}
// Per-law sections (controller.<entry.section>): one visit per law's parameter struct.
template <class V> void visit(V& v, Se3Params& p) {
  v("k_x", p.k_x, positive());
  v("k_v", p.k_v, positive());
  v("k_R", p.k_R, positive());
  v("k_Omega", p.k_Omega, positive());
  v("psi_d", p.psi_d, range(-M_PI, M_PI));
}
const Names<Px4Params::VelocityOutput> kPx4VelocityOutputs = {
    {"acceleration", Px4Params::VelocityOutput::kAcceleration},
    {"thrust", Px4Params::VelocityOutput::kThrust}};
template <class V> void visit(V& v, Px4Params& p) {
  v.choice("velocity_output", p.velocity_output, kPx4VelocityOutputs);
  v("anti_windup", p.anti_windup);
  v("desaturate", p.desaturate);
  for (auto [key, x] : {std::pair{"MPC_XY_P", &p.MPC_XY_P}, {"MPC_Z_P", &p.MPC_Z_P},
                        {"MPC_XY_VEL_P_ACC", &p.MPC_XY_VEL_P_ACC}, {"MPC_Z_VEL_P_ACC", &p.MPC_Z_VEL_P_ACC},
                        {"MPC_VELD_LP", &p.MPC_VELD_LP}, {"MPC_XY_VEL_MAX", &p.MPC_XY_VEL_MAX},
                        {"MPC_Z_VEL_MAX_UP", &p.MPC_Z_VEL_MAX_UP}, {"MPC_Z_VEL_MAX_DN", &p.MPC_Z_VEL_MAX_DN},
                        {"MC_ROLL_P", &p.MC_ROLL_P}, {"MC_PITCH_P", &p.MC_PITCH_P}, {"MC_YAW_P", &p.MC_YAW_P},
                        {"MC_ROLLRATE_MAX", &p.MC_ROLLRATE_MAX}, {"MC_PITCHRATE_MAX", &p.MC_PITCHRATE_MAX},
                        {"MC_YAWRATE_MAX", &p.MC_YAWRATE_MAX}, {"MC_ROLLRATE_K", &p.MC_ROLLRATE_K},
                        {"MC_PITCHRATE_K", &p.MC_PITCHRATE_K}, {"MC_YAWRATE_K", &p.MC_YAWRATE_K},
                        {"rotor_thrust_max", &p.rotor_thrust_max}, {"rotor_torque_max", &p.rotor_torque_max}})
    v(key, *x, positive());
  for (auto [key, x] : {std::pair{"MPC_XY_VEL_I_ACC", &p.MPC_XY_VEL_I_ACC}, {"MPC_XY_VEL_D_ACC", &p.MPC_XY_VEL_D_ACC},
                        {"MPC_Z_VEL_I_ACC", &p.MPC_Z_VEL_I_ACC}, {"MPC_Z_VEL_D_ACC", &p.MPC_Z_VEL_D_ACC},
                        {"MC_ROLLRATE_P", &p.MC_ROLLRATE_P}, {"MC_ROLLRATE_I", &p.MC_ROLLRATE_I},
                        {"MC_ROLLRATE_D", &p.MC_ROLLRATE_D}, {"MC_ROLLRATE_FF", &p.MC_ROLLRATE_FF},
                        {"MC_RR_INT_LIM", &p.MC_RR_INT_LIM}, {"MC_PITCHRATE_P", &p.MC_PITCHRATE_P},
                        {"MC_PITCHRATE_I", &p.MC_PITCHRATE_I}, {"MC_PITCHRATE_D", &p.MC_PITCHRATE_D},
                        {"MC_PITCHRATE_FF", &p.MC_PITCHRATE_FF}, {"MC_PR_INT_LIM", &p.MC_PR_INT_LIM},
                        {"MC_YAWRATE_P", &p.MC_YAWRATE_P}, {"MC_YAWRATE_I", &p.MC_YAWRATE_I},
                        {"MC_YAWRATE_D", &p.MC_YAWRATE_D}, {"MC_YAWRATE_FF", &p.MC_YAWRATE_FF},
                        {"MC_YR_INT_LIM", &p.MC_YR_INT_LIM}, {"IMU_DGYRO_CUTOFF", &p.IMU_DGYRO_CUTOFF},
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
template <class V> void visit(V& v, ControllerParams::LoopRates& p) {
  v("position", p.position, range(1e-3, 1e5));
  v("attitude", p.attitude, range(1e-3, 1e5));
}
template <class V> void visit(V& v, ControllerParams& p) {
  v.choice("type", p.type, kControllerTypes);
  v.choice("mode", p.mode, kModes);
  v("rate", p.rate, range(1e-3, 1e5));
  v.choice("discretisation", p.discretisation, kDiscretisations);
  v.section("loop_rates", p.loop_rates);
  v.section("gains", p.gains);
  v.section("clamps", p.clamps);
  v.section("yaw", p.yaw);
  v.section("model", p.model);
  v("initial_thrust", p.initial_thrust, positive());
  v("min_thrust", p.min_thrust, positive());
  v.section("se3", p.se3);
  v.section("px4", p.px4);
}
template <class V> void visit(V& v, Figure8Params& p) {
  v("A", p.A, finite());
  v("B", p.B, finite());
  v("center", p.center, finite());
  v("period_start", p.period_start, range(1e-2, 1e6));
  v("period_end", p.period_end, range(1e-2, 1e6));
  v("ramp_duration", p.ramp_duration, nonneg());
  v.choice("phase", p.phase, kFigure8Phases);
  v("authors_pi", p.authors_pi, range(3.0, 3.3));
}
template <class V> void visit(V& v, HoverParams& p) { v("position", p.position, finite()); }
template <class V> void visit(V& v, CircleParams& p) {
  v("radius", p.radius, nonneg());
  v("center", p.center, finite());
  v("period", p.period, range(1e-2, 1e6));
}
template <class V> void visit(V& v, InitialState& p) {
  v("position", p.position, finite());
  v("velocity", p.velocity, finite());
  v("euler", p.euler, range(-M_PI, M_PI));
  v("body_rate", p.body_rate, finite());
}
template <class V> void visit(V& v, IntegratorParams& p) {
  v.choice("method", p.method, kMethods);
  v("rtol", p.rtol, range(1e-14, 1e-1));
  v("atol", p.atol, range(1e-16, 1.0));
  v("atol_rotor", p.atol_rotor, range(1e-16, 10.0));
  v("max_step", p.max_step, nonneg());
  v("max_steps", p.max_steps, range(1, 1e9));
}
template <class V> void visit(V& v, OutputParams& p) {
  v("rate", p.rate, range(1e-3, 1e6));
  v("path", p.path);
  v("reference_derivatives", p.reference_derivatives);
}
template <class V> void visit(V& v, LimitsParams& p) {
  v("max_tilt", p.max_tilt, range(1e-3, M_PI));
  v("ground_z", p.ground_z, finite());
  v("max_position_error", p.max_position_error, positive());
}
template <class V> void visit(V& v, MetricsParams& p) {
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

const std::array<const char*, 3> kTrajectoryTypes = {"figure8", "hover", "circle"};
static_assert(std::is_same_v<std::variant_alternative_t<0, TrajectoryParams>, Figure8Params> &&
              std::is_same_v<std::variant_alternative_t<1, TrajectoryParams>, HoverParams> &&
              std::is_same_v<std::variant_alternative_t<2, TrajectoryParams>, CircleParams>,
              "kTrajectoryTypes follows the order of TrajectoryParams");

/// Lists the keys a visit declares: every top-level key, and which of them are sections.
struct KeyLister {
  std::vector<std::string> keys, sections;
  template <class T, class... Rest>
  void operator()(const char* key, T&, Rest&&...) { keys.emplace_back(key); }
  template <class E, class N>
  void choice(const char* key, E&, const N&) { keys.emplace_back(key); }
  template <class S>
  void section(const char* key, S&) {
    keys.emplace_back(key);
    sections.emplace_back(key);
  }
};

template <class V> void visit_top(V& v, Scenario& s) {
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
template <class V> void visit_rest(V& v, Scenario& s) {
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

}  // namespace schema

using namespace schema;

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

// integrator.method rk4 has no error control, so its step must lie inside RK4's stability
// interval on the negative real axis, h |lambda| <= 2.785 (the boundary is at 2.7853), for the
// stiffest decaying mode of the integrated system: the rotor lag, lambda = -1 / tau_m, and in
// continuous mode the controller's error dynamics, whose rates are bounded by its largest gain.
// h is the longest step the run can take: integrator.max_step if set, and never more than a
// stop interval, which is at most a controller tick (sampled), a wind step (wind models that
// step) or a sensor sample period (the simulator's stop streams, sim/simulator.cpp).
void check_rk4_step(const Scenario& s, const Locations& loc) {
  constexpr double kRk4RealStability = 2.785;
  const bool continuous = s.controller.mode == ControllerParams::Mode::kContinuous;
  double lambda = 0.0;
  std::string mode;
  if (s.actuator.model == ActuatorParams::Model::kRotors) {
    lambda = 1.0 / s.actuator.time_constant;
    mode = "the rotor lag 1 / actuator.time_constant";
  }
  if (continuous) {
    const auto& k = s.controller.gains;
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
    for (const SensorChannel* c : {&s.sensors.position, &s.sensors.velocity, &s.sensors.attitude,
                                   &s.sensors.body_rate})
      if (c->rate > 0.0) at_most(1.0 / c->rate, "a sensor sample period");
  at_most(s.integrator.max_step, "integrator.max_step");
  const double limit = kRk4RealStability / lambda;
  if (h > limit)
    cross_error(loc, "integrator.max_step",
                "expected a step of at most " + format_double(limit) +
                    " s for integrator.method rk4 (its stability limit 2.785 / |lambda|, "
                    "|lambda| = " + format_double(lambda) + " 1/s from " + mode +
                    "), got a longest step of " +
                    format_double(h) + " s (" + bound + "); set integrator.max_step <= " +
                    format_double(limit));
}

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
  check_wind_models(s.wind, loc);
  if (s.integrator.method == IntegratorParams::Method::kRk4) check_rk4_step(s, loc);
  if (s.controller.initial_thrust && s.controller.initial_thrust <= s.controller.min_thrust)
    cross_error(loc, "controller.initial_thrust",
                "expected a thrust above controller.min_thrust (default: the controller model's "
                "m g), got " + format_double(*s.controller.initial_thrust));
}

}  // namespace

Scenario scenario_from_tree(const ConfigNode& root) {
  Scenario s;
  Locations loc;
  Reader r(root, "", loc);
  visit_top(r, s);
  read_variant(r, "trajectory", s.trajectory, kTrajectoryTypes);
  visit_rest(r, s);
  read_sitl(r, s.sitl);
  r.finish();
  // Derived defaults, resolved before the checks (so that they are checked too) and so that
  // dump-config shows what runs.
  if (!s.controller.model.mass) s.controller.model.mass = s.vehicle.mass;
  if (!s.controller.model.inertia) s.controller.model.inertia = s.vehicle.inertia;
  if (!s.controller.model.gravity) s.controller.model.gravity = s.vehicle.gravity;
  if (!s.controller.initial_thrust) {
    s.controller.initial_thrust = *s.controller.model.mass * *s.controller.model.gravity;
    if (!loc.count("controller.initial_thrust"))
      loc["controller.initial_thrust"] = loc.count("vehicle.gravity") ? loc["vehicle.gravity"] : "";
  }
  check_scenario_at(s, loc);
  if (!s.metrics.window_end) s.metrics.window_end = s.duration;
  return s;
}

Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides) {
  ConfigNode tree = load_tree(path);
  for (const auto& o : overrides) apply_override(tree, o);
  return scenario_from_tree(tree);
}

const char* default_scenario_yaml() {
  static const std::string text = [] {
    Scenario s;
    return dump_scenario(s);
  }();
  return text.c_str();
}

Scenario default_scenario(const std::vector<std::string>& overrides) {
  ConfigNode tree = parse_yaml(default_scenario_yaml(), "<bundled paper scenario>");
  // The bundled scenario leaves derived defaults unset so that overrides of the vehicle carry
  // over to the controller's model, as they do for a file.
  for (const auto& o : overrides) apply_override(tree, o);
  return scenario_from_tree(tree);
}

ConfigNode scenario_tree(const Scenario& s) {
  return parse_yaml(dump_scenario(s), "<built-in scenario '" + s.name + "'>");
}

Scenario with_overrides(const Scenario& s, const std::vector<std::string>& overrides) {
  ConfigNode tree = scenario_tree(s);
  for (const auto& o : overrides) apply_override(tree, o);
  return scenario_from_tree(tree);
}

const std::vector<std::pair<const char*, ControllerParams::Type>>& controller_type_names() {
  return kControllerTypes;
}

void check_scenario(const Scenario& s) { check_scenario_at(s, Locations{}); }

namespace {
const KeyLister& scenario_key_list() {
  static const KeyLister list = [] {
    KeyLister l;
    Scenario s;
    visit_top(l, s);
    l.section("trajectory", s.trajectory);
    visit_rest(l, s);
    l.section("sitl", s.sitl);
    return l;
  }();
  return list;
}
}  // namespace

const std::vector<std::string>& scenario_sections() { return scenario_key_list().sections; }
const std::vector<std::string>& scenario_keys() { return scenario_key_list().keys; }

std::string dump_scenario(const Scenario& in) {
  Scenario s = in;
  YAML::Emitter e;
  e << YAML::BeginMap;
  Writer w(e);
  visit_top(w, s);
  write_variant(w, e, "trajectory", s.trajectory, kTrajectoryTypes);
  visit_rest(w, s);
  write_sitl(w, s);
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}


}  // namespace dobibs
