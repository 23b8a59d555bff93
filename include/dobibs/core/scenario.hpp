// The fully resolved description of one simulation run: plain structs with the paper's defaults.
// YAML loading, validation and dumping live in io/config.hpp; nothing here depends on YAML. The
// "one of N" sections (disturbance, wind, trajectory) and their schemas are in their own
// headers, included below.
// Units are SI throughout (m, s, kg, N, N m, rad) unless a field name says otherwise.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "dobibs/core/controllers/plugin_params.hpp"
#include "dobibs/core/controllers/px4_params.hpp"
#include "dobibs/core/controllers/se3_params.hpp"
#include "dobibs/core/disturbance_params.hpp"
#include "dobibs/core/math.hpp"
#include "dobibs/core/trajectory_params.hpp"
#include "dobibs/core/vehicle.hpp"
#include "dobibs/core/wind_params.hpp"
#include "dobibs/sitl/params.hpp"

namespace dobibs {

/// One rotor as a config gives it (`vehicle.rotor`, `vehicle.rotors[i]`): every field optional.
/// An unset field comes from `vehicle.rotor`, then from the actuator section (T_max, c =
/// Q_max / T_max, tau_m). The thrust limits may be given as rotor speeds with k_f (T = k_f w^2),
/// the reaction torque as k_m (c = k_m / k_f) instead of c (resolve_vehicle, vehicle.hpp).
struct RotorSpec {
  std::optional<Vec3> position;              ///< r_i in B [m] (required in `rotors`)
  std::optional<Vec3> axis;                  ///< a_i in B, unit; default (0, 0, -1): upright
  std::string spin;                          ///< "ccw" or "cw" (required in `rotors`)
  std::optional<double> max_thrust;          ///< T_max,i [N]
  std::optional<double> min_thrust;          ///< T_min,i [N]
  std::optional<double> max_speed;           ///< omega_max,i [rad/s]: T_max = k_f omega_max^2
  std::optional<double> min_speed;           ///< omega_min,i [rad/s]: T_min = k_f omega_min^2
  std::optional<double> torque_ratio;        ///< c_i = k_m / k_f [m]
  std::optional<double> thrust_coefficient;  ///< k_f [N s^2/rad^2]
  std::optional<double> torque_coefficient;  ///< k_m [N m s^2/rad^2]
  std::optional<double> time_constant;       ///< tau_i [s]
  std::optional<double> time_constant_down;  ///< tau_i when slowing down [s]
};

/// `vehicle.motor`: how the rotors respond to their commands.
struct VehicleMotorParams {
  /// thrust_lag (the paper's) or rotor_speed; actuator.model ideal overrides both.
  MotorModel model = MotorModel::kThrustLag;
};

/// Rigid-body parameters (paper eq. (1), Section 4: the ANCLQ2 quadrotor) and, optionally, the
/// vehicle's geometry: a named layout or a list of rotors, a full inertia tensor, the motor model
/// and the rotor aerodynamics (vehicle.hpp). Without any geometry key the vehicle is the paper's
/// "x" quadrotor from arm_length and the actuator section, exactly as before.
struct VehicleParams {
  double mass = 1.6;               ///< m [kg]
  Vec3 inertia{0.03, 0.03, 0.05};  ///< diag(J) [kg m^2] (the diagonal of the tensor when given)
  double gravity = 9.81;           ///< g [m/s^2]
  double arm_length = 0.165;       ///< L [m] of a named layout ("x" frame by default)

  /// Whether the vehicle is described by its geometry (any of the keys below was given).
  bool geometry = false;
  RotorLayout layout = RotorLayout::kQuadX;  ///< `layout` (when `rotors` is empty)
  std::optional<Mat3> inertia_tensor;        ///< the full J [kg m^2] in B, when given as 3 x 3
  RotorSpec rotor;                           ///< defaults of every rotor
  std::vector<RotorSpec> rotors;             ///< explicit rotors (instead of `layout`)
  VehicleMotorParams motor;
  RotorAeroParams aero;  ///< rotor aerodynamics (all zero: off)
};

/// Actuator model: `ideal` (T = s u + b, tau_b = tau exactly; T = u with the default thrust map)
/// or `rotors` (x mixer, first-order lag, per-rotor saturation to [0, T_max], reaction torque
/// proportional to rotor thrust). The thrust map s u + b applies to both.
struct ActuatorParams {
  enum class Model { kIdeal, kRotors };
  Model model = Model::kRotors;
  double time_constant = 0.005;       ///< tau_m [s]
  double max_rotor_thrust = 7.75;     ///< T_max [N]
  double max_reaction_torque = 0.05;  ///< rotor yaw torque at T_max [N m]
  double thrust_scale = 1.0;          ///< s in actual total thrust = s u + b
  double thrust_bias = 0.0;           ///< b [N]
  /// Reaction (yaw) torque from the rotor commands before the lag, as jMAVSim computes it
  /// (default: from the lagged rotor thrusts).
  bool reaction_from_command = false;
  /// How the rotor model turns (T, tau) into rotor thrusts in [0, T_max]: `clip` allocates
  /// exactly and clips each rotor (the paper's model); `thrust_priority` keeps the collective
  /// thrust and the roll/pitch torque first and gives up yaw torque, then roll/pitch torque, to
  /// fit (Plant::allocate, docs/baselines.md).
  enum class Allocation { kClip, kThrustPriority };
  Allocation allocation = Allocation::kClip;
};

/// One sensed quantity: white Gaussian noise, sampling rate (0: continuous, exact) and delay.
struct SensorChannel {
  Vec3 noise_std = Vec3::Zero();  ///< per-axis std (units of the quantity; rad for attitude)
  double rate = 0.0;              ///< samples per second; 0 = read continuously
  double delay = 0.0;             ///< transport delay [s]
  double lowpass_cutoff = 0.0;    ///< first-order low-pass cutoff [Hz] on samples; 0 = off
};

/// Defaults: jMAVSim's (docs/implementation-facts.md): GPS-like position at 50 Hz
/// with 40 ms delay and 1 cm noise, noiseless GPS velocity at 50 Hz with the same delay, attitude
/// (magnetometer-grade, 0.001 rad) and gyro (0.001 rad/s) at 250 Hz.
struct SensorParams {
  SensorChannel position{Vec3::Constant(0.01), 50.0, 0.04, 0.0};
  SensorChannel velocity{Vec3::Zero(), 50.0, 0.04, 0.0};
  SensorChannel attitude{Vec3::Constant(0.001), 250.0, 0.0, 0.0};
  SensorChannel body_rate{Vec3::Constant(0.001), 250.0, 0.0, 0.0};
};

/// Gains of the backstepping family (Section 4 defaults: k1..k5 = 4, k_df = 0.5).
struct BacksteppingGains {
  double k1 = 4, k2 = 4, k3 = 4, k4 = 4, k5 = 4;
  double k_df = 0.5;
};

/// Integrator clamps as in the authors' PX4 code (off by default).
struct ControllerClamps {
  bool enabled = false;
  double delta1 = 2.0;   ///< |delta1_i| <= [m s]
  double thrust = 30.0;  ///< |u| <= [N]
  double z = 12.0;       ///< |z_i| <= [N]
};

/// Yaw handling: the paper's omega3_dot = 0, or a regulation law
/// omega3_dot = -k_psi wrap(psi - psi_d) - k_r omega3.
struct YawParams {
  enum class Law { kNone, kRegulate };
  Law law = Law::kNone;
  double k_psi = 1.5;
  double k_r = 2.3;
  double psi_d = 0.0;
};

/// The controller's own model (may differ from the plant: model mismatch).
struct ControllerModel {
  std::optional<double> mass;     ///< default: the plant's
  std::optional<Vec3> inertia;    ///< default: the plant's
  std::optional<double> gravity;  ///< default: the plant's
};

/// The backstepping family's parameters (controller.type bs, dob_bs, ibs, dob_ibs): flat under
/// `controller:` (controller.gains, controller.clamps, ...), as the paper's configs have them.
struct BacksteppingParams {
  static constexpr const char* kFamily = "the backstepping laws";  ///< its name in messages
  BacksteppingGains gains;
  ControllerClamps clamps;
  YawParams yaw;
  std::optional<double> initial_thrust;  ///< u(0) [N]; default: model m g (hover)
  double min_thrust = 1e-3;              ///< u below this ends the run (law divides by u)
};

/// A law's own parameters: one alternative per law family, chosen by controller.type through the
/// registry (ControllerEntry::law). Only the chosen family's keys are read or dumped.
using ControllerLaw = std::variant<BacksteppingParams, Se3Params, Px4Params, PluginParams>;

/// The controller section: `type` names a law in the registry (controller_registry.hpp) and
/// selects the alternative of `law`; the other fields say how the law is executed (the control
/// loop: mode, rate, discretisation, per-loop rates) and what it knows of the vehicle (model),
/// for every law.
struct ControllerParams {
  enum class Type { kBS, kDobBS, kIBS, kDobIBS, kSE3, kPX4, kPlugin };
  enum class Mode { kContinuous, kSampled };
  enum class Discretisation { kForwardEuler, kAdamsBashforth2 };
  Type type = Type::kDobIBS;
  Mode mode = Mode::kSampled;
  double rate = 250.0;  ///< ticks per second in sampled mode
  Discretisation discretisation = Discretisation::kForwardEuler;
  /// Sub-loop rates of a multi-rate law (px4: `rate` is its body-rate loop); each loop runs
  /// every round(rate / loop rate) ticks and holds its output in between.
  struct LoopRates {
    double position = 100.0;  ///< position/velocity loop [Hz]
    double attitude = 200.0;  ///< attitude loop [Hz]
  } loop_rates;
  ControllerModel model;
  ControllerLaw law;  ///< the alternative of type's family

  /// Sets `type`; `law` starts from the new family's defaults when the family changes (kept
  /// otherwise). Defined with the registry.
  void select(Type t);
  /// The law's parameters; std::bad_variant_access when `type` is of another family.
  BacksteppingParams& backstepping() { return std::get<BacksteppingParams>(law); }
  const BacksteppingParams& backstepping() const { return std::get<BacksteppingParams>(law); }
  Se3Params& se3() { return std::get<Se3Params>(law); }
  const Se3Params& se3() const { return std::get<Se3Params>(law); }
  Px4Params& px4() { return std::get<Px4Params>(law); }
  const Px4Params& px4() const { return std::get<Px4Params>(law); }
  PluginParams& plugin() { return std::get<PluginParams>(law); }
  const PluginParams& plugin() const { return std::get<PluginParams>(law); }
};

struct InitialState {
  Vec3 position{0.5, 0.5, -1.0};
  Vec3 velocity = Vec3::Zero();
  Vec3 euler = Vec3::Zero();  ///< [roll, pitch, yaw] [rad]
  Vec3 body_rate = Vec3::Zero();
};

struct IntegratorParams {
  /// CVODE multistep (BDF, Adams) or ARKODE ERKStep one-step explicit Runge-Kutta pairs:
  /// Dormand-Prince 5(4) and Bogacki-Shampine 3(2); or classical fixed-step RK4 (`rk4`, never
  /// the default: one step per stop interval or equal steps <= max_step; no error control,
  /// rtol/atol unused; rejected at load beyond its stability limit: docs/integrator-study.md).
  enum class Method { kBdf, kAdams, kDormandPrince54, kBogackiShampine32, kRk4 };
  // Defaults from the convergence study (docs/integrator-study.md), the same for sampled and
  // continuous control: Dormand-Prince 5(4) keeps the paper scenario's trajectory within ~2e-7 m
  // (sampled) and ~1.5e-6 m (continuous) of a BDF 1e-11 reference at ~1/3.9 and ~1/2.6 of the
  // cost of CVODE Adams at the same tolerances.
  Method method = Method::kDormandPrince54;
  double rtol = 1e-4;
  double atol = 1e-6;        ///< absolute tolerance of p, v, q, omega, controller states
  double atol_rotor = 1e-4;  ///< absolute tolerance of the rotor thrust states [N]
  double max_step = 0.0;     ///< 0: unlimited (rk4: one step per stop interval)
  long max_steps = 100000;   ///< per stop interval
};

struct OutputParams {
  double rate = 100.0;  ///< trace samples per second
  std::string path = "out/run.h5";
  bool reference_derivatives = false;  ///< also write p_d derivatives 1..4
};

struct LimitsParams {
  double max_tilt = 1.5;                 ///< angle between b3 and n3 that ends a run [rad]
  std::optional<double> ground_z = 0.0;  ///< p_z > ground_z (below ground in NED) ends a run
  double max_position_error = 50.0;      ///< ||p - p_d|| that counts as divergence [m]
  /// Bound on the run's work estimate (io/config.hpp: work_estimate), checked at validation.
  double max_work = 1e9;
};

struct MetricsParams {
  double window_start = 20.0;        ///< steady-state RMSE window [s]
  std::optional<double> window_end;  ///< default: the end of the run
  /// Which position error the RMSE is of: `truth` p - p_d (the vehicle against its reference)
  /// or `estimate` p^ - p_d (what the law was fed against its reference, as the authors'
  /// module logged it; TraceSample::estimate_error). Both are always reported where the loop
  /// has an estimate (RunMetrics::rmse_truth, rmse_estimate); this picks RunMetrics::rmse.
  enum class Error { kTruth, kEstimate };
  Error error = Error::kTruth;
};

struct Scenario {
  std::string name = "paper";
  VehicleParams vehicle;
  ActuatorParams actuator;
  DisturbanceParams disturbance;
  WindParams wind;
  SensorParams sensors;
  ControllerParams controller;
  TrajectoryParams trajectory = Figure8Params{};
  InitialState initial;
  double duration = 60.0;
  IntegratorParams integrator;
  OutputParams output;
  LimitsParams limits;
  MetricsParams metrics;
  sitl::SitlReplicaParams sitl;  ///< the SITL replica; off by default
  std::uint64_t seed = 1;
};

/// The vehicle a scenario flies, resolved from vehicle.* and actuator.* (the paper's quad_x
/// from VehicleParams and ActuatorParams without geometry keys). Not checked: Plant's
/// constructor and check_vehicle do that.
VehicleModel resolve_vehicle(const Scenario& s);

/// Name used in configs and outputs for a controller type ("bs", ..., "se3"); from the registry.
const char* to_string(ControllerParams::Type t);
/// Display name ("BS", "DOB-BS", "IBS", "DOB-IBS", "SE3"); from the registry.
const char* display_name(ControllerParams::Type t);

}  // namespace dobibs
