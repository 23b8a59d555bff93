// Parameters of the PX4-style cascade, config section controller.px4. Field names are PX4's
// parameter names; defaults are PX4's current defaults (PX4-Autopilot main @ 02e73e3, 2026-03;
// docs/baselines.md). Units as PX4's: gains on normalised thrust/torque, angles in deg
// where PX4 uses deg. The loop rates are control-loop settings (controller.loop_rates), not here.
// v1.5-era velocity gains on this cascade: configs/baselines/px4_v1_5_gains.yaml.
#pragma once

#include <optional>

#include "dobibs/core/math.hpp"
#include "dobibs/core/params.hpp"

namespace dobibs {

struct Px4Params {
  static constexpr const char* kFamily = "the PX4-style cascade";  ///< its name in messages
  /// How the velocity PID's output becomes a thrust vector: `acceleration` (current PX4: output
  /// in m/s^2, hover-thrust normalisation, vertical-first saturation, tracking anti-windup) or
  /// `thrust` (v1.5 era: output is the normalised thrust vector, tilt limit on thr_xy, z priority
  /// at MPC_THR_MAX, integration stopped on saturated axes).
  enum class VelocityOutput { kAcceleration, kThrust };
  VelocityOutput velocity_output = VelocityOutput::kAcceleration;
  /// Anti-windup of the velocity and rate integrators (off only to show what it does).
  bool anti_windup = true;

  // Position P (m/s per m).
  double MPC_XY_P = 0.95;
  double MPC_Z_P = 1.0;
  // Velocity PID: m/s^2 per m/s (acceleration output) or normalised thrust per m/s (v1.5).
  double MPC_XY_VEL_P_ACC = 1.8;
  double MPC_XY_VEL_I_ACC = 0.4;
  double MPC_XY_VEL_D_ACC = 0.2;
  double MPC_Z_VEL_P_ACC = 4.0;
  double MPC_Z_VEL_I_ACC = 2.0;
  double MPC_Z_VEL_D_ACC = 0.0;
  double MPC_VELD_LP = 5.0;       ///< low-pass of the measured velocity's derivative [Hz]
  double MPC_XY_VEL_MAX = 12.0;   ///< horizontal speed limit [m/s]
  double MPC_Z_VEL_MAX_UP = 3.0;  ///< climb rate limit [m/s]
  double MPC_Z_VEL_MAX_DN = 1.5;  ///< descent rate limit [m/s]
  double MPC_TILTMAX_AIR = 45.0;  ///< tilt limit [deg]
  double MPC_THR_MIN = 0.12;      ///< collective thrust limits (normalised)
  double MPC_THR_MAX = 1.0;
  /// Hover thrust (normalised). PX4's default 0.5 is replaced on a real vehicle by its hover
  /// thrust estimator (MPC_USE_HTE = 1); unset here means the converged value m g / (4 T_max).
  std::optional<double> MPC_THR_HOVER;
  double MPC_THR_XY_MARG = 0.3;  ///< horizontal thrust margin kept at full vertical thrust

  // Attitude P (rad/s per rad).
  double MC_ROLL_P = 4.0;
  double MC_PITCH_P = 4.0;
  double MC_YAW_P = 2.8;
  double MC_YAW_WEIGHT = 0.4;
  double MC_ROLLRATE_MAX = 220.0;  ///< [deg/s]
  double MC_PITCHRATE_MAX = 220.0;
  double MC_YAWRATE_MAX = 200.0;
  double yaw_sp = 0.0;  ///< heading set-point [rad] (the references carry no yaw)

  // Body-rate PID (normalised torque per rad/s).
  double MC_ROLLRATE_P = 0.15, MC_ROLLRATE_I = 0.2, MC_ROLLRATE_D = 0.003, MC_ROLLRATE_FF = 0.0,
         MC_ROLLRATE_K = 1.0, MC_RR_INT_LIM = 0.3;
  double MC_PITCHRATE_P = 0.15, MC_PITCHRATE_I = 0.2, MC_PITCHRATE_D = 0.003, MC_PITCHRATE_FF = 0.0,
         MC_PITCHRATE_K = 1.0, MC_PR_INT_LIM = 0.3;
  double MC_YAWRATE_P = 0.2, MC_YAWRATE_I = 0.1, MC_YAWRATE_D = 0.0, MC_YAWRATE_FF = 0.0,
         MC_YAWRATE_K = 1.0, MC_YR_INT_LIM = 0.3;
  double IMU_DGYRO_CUTOFF = 20.0;  ///< low-pass of the body-rate derivative (D term) [Hz]
  double MC_YAW_TQ_CUTOFF = 2.0;   ///< low-pass of the yaw torque [Hz]

  // This frame's rotors (the normalisation, docs/baselines.md): thrust 1 = all rotors at
  // rotor_thrust_max; roll/pitch 1 = +-1/sqrt(2) of full thrust per rotor; yaw 1 = +-100 %.
  double rotor_thrust_max = 7.75;  ///< [N]
  double rotor_torque_max = 0.05;  ///< reaction torque at full thrust [N m]
  /// PX4's allocator desaturation (airmode off: lower collective, then roll, pitch, then yaw
  /// mixed alone), so the rotors are never clipped; off: the plain mix, clipped by the plant.
  bool desaturate = true;
};

/// Keys and checks of controller.px4 (PX4's parameter names).
inline const Names<Px4Params::VelocityOutput> kPx4VelocityOutputs = {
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
/// Its keys sit in their own section, controller.px4.
template <class V>
void visit_alternative(V& v, Px4Params& p) {
  v.section("px4", p);
}

}  // namespace dobibs
