// The SITL replica's parameters, plain structs: the pipeline (sitl/pipeline.hpp),
// the authors' code as flown (sitl/authors_code.hpp) and the `sitl:` config section that
// combines them. Only component parameter headers (Eigen-only) are included, so the core
// Scenario can hold these by value.
#pragma once

#include <optional>
#include <string>

#include "dobibs/core/math.hpp"
#include "dobibs/sitl/attitude_q.hpp"
#include "dobibs/sitl/jmavsim_sensors.hpp"
#include "dobibs/sitl/lpe.hpp"
#include "dobibs/sitl/output_path.hpp"
#include "dobibs/sitl/procedure_params.hpp"
#include "dobibs/sitl/timing.hpp"

namespace dobibs::sitl {

struct SitlPipelineParams {
  JmavsimSensorParams sensors;  ///< jMAVSim sensor settings (master by default)
  GpsDriverParams gps_driver;   ///< PX4 gpssim hold
  LpeParams lpe;
  AttitudeQParams attitude;
  OutputPathParams output;
  double sim_step = 0.004;  ///< jMAVSim step: IMU messages and GPS ticks [s]
  /// Std of jMAVSim's step period [s] (FixedRateClock: fixed-rate schedule plus a uniform
  /// wake-up latency); 0 = the exact 4 ms grid. Must be < sim_step / sqrt(6).
  double sim_step_jitter = 0.0;
  double lpe_interval = 0.010;         ///< LPE's subscription interval on the IMU [s]
  double controller_interval = 0.020;  ///< mc_dobibs_control's interval on LPE's output [s]
  JitterParams output_clock{0.020, 0.0, 0.0, 0.0};  ///< PWM output module (50 Hz default)
  double max_rotor_thrust = 7.75;                   ///< N per rotor at command 1 (jMAVSim)
  double hover_thrust = 15.7;  ///< u held until the controller's first output [N]
  // Ablation switches of the replica (docs/reproduction.md), each off = the authors' pipeline.
  bool estimator_truth = false;  ///< the controller sees the true state at each LPE loop
  /// `authors`: normalisation and clamps of the authors' output path; `ideal`: the law's own
  /// physical (u, tau) reach the allocation unchanged (thrust u/(4 f_max), torques divided by
  /// the allocation's per-unit torque), no clamps.
  enum class OutputStage { kAuthors, kIdeal };
  OutputStage output_stage = OutputStage::kAuthors;
  /// `px4_quad_wide`: PX4's "4w" mixer with its saturation logic; `ideal`: the normalised
  /// inputs scaled by the 4w mixer's per-unit torques on this plant (mixer_unit_torque) and
  /// total thrust 4 f_max, allocated exactly by the plant's x geometry, each rotor clamped to
  /// [0, f_max].
  enum class Allocation { kPx4QuadWide, kIdeal };
  Allocation allocation = Allocation::kPx4QuadWide;
  double arm_length = 0.165;          ///< plant arm length [m] (for the ideal allocation)
  double max_reaction_torque = 0.05;  ///< rotor yaw torque at f_max [N m] (ideal allocation)
};

struct AuthorsCodeParams {
  /// `none`: the paper's law; `every_loop_after_use` (2019, §1.2): after delta1, u and the
  /// altitude integral have been updated and used, they (and the extra-torque integrals) are
  /// zeroed, so delta1 = dt e, u_k = dt u'_k and I = dt x input in every loop; z untouched.
  /// `before_switch_on` (2020, §2.2) resets delta1 = 0, z = 0, u = u_switch_on before the first
  /// active loop only — the switch-on state, which is this wrapper's initial state anyway.
  enum class Reset { kNone, kEveryLoopAfterUse, kBeforeSwitchOn };
  /// Thrust value inside the law in loop k: `stored` (the state before this loop's update: the
  /// simulator's semantics and, with integrate_then_use, 2019's u_{k-1}), or `updated` (u_k:
  /// 2020's "mixed" use — exact for alpha4, delta5, r, omega_dot and the observer; approximate in
  /// that the law's u' inside beta' and r is re-evaluated at u_k instead of u_{k-1}).
  enum class ULaw { kStored, kUpdated };
  /// What becomes the normalised thrust: `law` (the output path's (u - 15.7)/60 + 0.51 on the
  /// loop's output u) or `pid2019` (§1.5: F = u_k + 4 (8.1 e_z + 4.5 e_v,z + 4.5 I_z),
  /// n = (F - 15.68)/110 + 0.63, clamped later by the output path).
  enum class ThrustOutput { kLaw, kPid2019 };
  /// The observer before switch-on (loops with AuthorsCodeLaw::active() false): `always` (2020,
  /// §2.2: d^ = z + k_df m v and z integrates in every loop) or `active_only` (2019, §1.3: obs = 0
  /// in hover mode, so d^ = sat(z) and z' = 0: z is frozen until switch-on).
  enum class ObserverGate { kAlways, kActiveOnly };

  bool enabled = false;  ///< false: the paper's law, every option below ignored
  Reset integrator_reset = Reset::kNone;
  /// BlockIntegral::update returns the new value: delta1_k = delta1_{k-1} + dt e_k and
  /// u_k = u_{k-1} + dt u'_k are computed before use/output (both histories).
  bool integrate_then_use = false;
  ULaw u_in_law = ULaw::kStored;
  double clamp_delta1 = 0.0;       ///< |delta1_i| after each step [m s]; 0 = none (2020: 2)
  double clamp_u = 0.0;            ///< |u| after each step [N]; 0 = none (2020: 30)
  double clamp_z = 0.0;            ///< |z_i| after each step [N]; 0 = none (2020: 12)
  std::optional<Vec3> dhat_clamp;  ///< |d^_i| before use in the law and in z' [N] (2019: 2, 2, 7)
  std::optional<Vec3>
      z_stop;  ///< conditional integration of z: stop outward beyond c [N] (2019: 1.5, 1.5, 6)
  ThrustOutput thrust_output = ThrustOutput::kLaw;
  ObserverGate observer_gate = ObserverGate::kAlways;
  /// z at init (§1.3: 2019's z is 0 after boot and carries over from a previous active episode
  /// unless PX4 restarts; both presets 0) [N].
  Vec3 z_carry_over = Vec3::Zero();
  bool torque_extras = false;  ///< §1.7 (2019): D_1, D_2 and the position/yaw PI terms
  bool authors_yaw = false;    ///< §0 yaw backstepping (k_psi1, k_psi2, psi_d = 0)
  double k_psi1 = 1.5, k_psi2 = 2.3;
};

/// Everything the `sitl:` config section resolves to. enabled = false: the simulator runs
/// the scenario exactly as without the section.
struct SitlReplicaParams {
  bool enabled = false;
  std::string preset;  ///< "2019", "2020" or "" (for outputs)
  SitlPipelineParams pipeline;
  AuthorsCodeParams code;
  /// jMAVSim's step order (docs/implementation-facts.md, "The vehicle and the simulator"): a
  /// command read at step k acts from step k+1.
  bool one_step_latency = true;
  /// Ablation: `matched` sets LPE's assumed GPS delay to the mean age of the GPS samples it
  /// receives (matched_gps_delay) instead of LPE_GPS_DELAY; LPE then still takes the newest
  /// saved state older than that, on average ~30 ms older. `nearest` also takes the saved state
  /// nearest that age, so the residual's state is as old as the fix on average; `per_fix` the
  /// saved state nearest each fix's own age (an oracle LPE is not).
  enum class Delays { kAuthors, kMatched, kNearest, kPerFix };
  Delays delays = Delays::kAuthors;
  /// Ablation: `r250` runs LPE, the controller and the output module on every 4 ms step.
  enum class Rates { kAuthors, k250Hz };
  Rates rates = Rates::kAuthors;
  /// The take-off and hover before switch-on under PX4's cascade (off: start at switch-on).
  ProcedureParams procedure;
};

/// Mean age of a GPS fix at LPE: jMAVSim's delay line (on its GPS tick grid), gpssim's hold
/// (published one sleep after it was read, read at a uniformly distributed age within one GPS
/// interval) and half an LPE period of waiting: 2019 0.208 + 0.2 + 0.026 + 0.006 = 0.44 s,
/// master 0.04 + 0.2 + 0.01 + 0.006 = 0.256 s (docs/implementation-facts.md, "GPS path":
/// 0.41-0.48 s, 0.25-0.28 s).
double matched_gps_delay(const SitlPipelineParams& p);
/// The pipeline the replica runs: `params.pipeline` with the ablation switches applied.
SitlPipelineParams resolved_pipeline(const SitlReplicaParams& params);

}  // namespace dobibs::sitl
