// The authors' procedure before switch-on (docs/sitl-code-as-flown.md §1.9,
// §2.5, §4 `hover_point`, `hover_integrates`): the vehicle starts just above the ground, PX4's
// own position/attitude cascade (here the project's px4 controller with its v1.5-era preset)
// takes off and holds the history's hover point through the replica's estimators, and the pilot
// switches to the paper's law at t = 0. Plain struct (Eigen-only includes) so that the core
// Scenario can hold it by value; off by default.
#pragma once

#include <optional>

#include "dobibs/core/controllers/px4_params.hpp"
#include "dobibs/core/math.hpp"

namespace dobibs::sitl {

/// v1.5-era velocity gains on this cascade (configs/baselines/px4_v1_5_gains.yaml; not v1.5's
/// cascade, docs/baselines.md; mc_pos_control_main.cpp @ 4ea72f35ed): velocity PID on normalised
/// thrust, MPC_THR_MAX 0.9, MC_ROLL_P / MC_PITCH_P 6.5, every other value the current default. (The
/// v1.5 names MPC_XY_VEL_P etc. map to the *_ACC fields when the velocity PID outputs thrust.)
/// Inline: the core Scenario holds ProcedureParams by value and does not link the replica.
inline Px4Params px4_v1_5_params() {
  Px4Params p;
  p.velocity_output = Px4Params::VelocityOutput::kThrust;
  p.MPC_XY_P = 0.95;
  p.MPC_Z_P = 1.0;
  p.MPC_XY_VEL_P_ACC = 0.09;
  p.MPC_XY_VEL_I_ACC = 0.02;
  p.MPC_XY_VEL_D_ACC = 0.01;
  p.MPC_Z_VEL_P_ACC = 0.2;
  p.MPC_Z_VEL_I_ACC = 0.02;
  p.MPC_Z_VEL_D_ACC = 0.0;
  p.MPC_THR_MAX = 0.9;
  p.MC_ROLL_P = 6.5;
  p.MC_PITCH_P = 6.5;
  return p;
}

struct ProcedureParams {
  bool enabled = false;  ///< false: the run starts at switch-on (today's replica)
  /// Time from the start of the run (on the ground) to the switch-on command at t = 0 [s]:
  /// the run starts at t = -hover_duration. Take-off is part of it.
  double hover_duration = 8.0;
  /// Start position (N) [m]; unset: below the hover point, start_height above the ground.
  std::optional<Vec3> start;
  double start_height = 0.1;         ///< [m] above ground_z = 0 when `start` is unset
  Vec3 hover_point{0.5, 0.5, -1.0};  ///< set-point of PX4's cascade before switch-on (N) [m]
  /// Before switch-on the authors' controller already runs on every loop with p_d =
  /// hover_reference (derivatives 0) and its states evolve as that history's code lets them
  /// (2019: delta1, u, I_z integrate unclamped, z frozen; 2020: reset every loop); its output is
  /// ignored. false: the law starts at switch-on from delta1 = 0, z = 0, u = u0 (today's).
  bool hover_integrates = false;
  Vec3 hover_reference{0.0, 0.0, -0.85};  ///< p_d the law sees in hover (sitl-code-as-flown.md §0)
  // Whether the observer runs in hover mode is sitl.code.observer_gate (2019: active_only).
  /// u-state when the module starts (2019: _iop's initial 10 N, sitl-code-as-flown.md §1.2); unset:
  /// the law's u0.
  std::optional<double> hover_u0;
  /// PX4's cascade: every simulator step (rate and attitude loops at 1 / sim_step, as
  /// mc_att_control on every attitude estimate), position loop at position_rate.
  Px4Params px4 = px4_v1_5_params();
  double position_rate = 250.0 / 3.0;  ///< [Hz] mc_pos_control, at LPE's rate (every 3rd 4 ms step)
};

}  // namespace dobibs::sitl
