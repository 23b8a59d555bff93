// The authors' output path of the SITL replica (docs/implementation-facts.md, "The controller as
// flown" and "The mixer"): the controller's (u, J omega_dot) are normalised and clamped as
// mc_dobibs_control did, then PX4's multirotor mixer (v1.5.5, geometry "4w" = quad wide) turns
// them into four normalised rotor commands c_i in [0, 1] with its saturation rules.
//
// Rotor order. PX4's "4w" table lists its rotors as 0 front-right, 1 rear-left, 2 front-left,
// 3 rear-right (read from the signs of its roll/pitch scales). jMAVSim's "x" quadcopter numbers
// its rotors the same way (rotor i at (+,+), (-,-), (+,-), (-,+) times L/sqrt2 in FRD, rotors 0, 1
// with reaction torque +c, 2, 3 with -c), and so does dobibs' Plant (plant.hpp: 0 front-right,
// 1 rear-left, 2 front-left, 3 rear-right; rotors 0, 1 give +c f about b3). The PX4 output channel
// i therefore drives plant rotor kPlantRotorOfMixerOutput[i] = i. What does not match is the
// geometry: "4w" assumes rotors at +-68 / +-129 deg, the plant has them at +-45 / +-135 deg.
#pragma once

#include <array>
#include <optional>

#include "dobibs/core/math.hpp"

namespace dobibs::sitl {

/// The authors' normalisation of thrust and torque (mc_dobibs_control, as flown).
struct OutputPathParams {
  double hover_thrust = 15.7;         ///< N, u at which the normalised thrust is hover_normalised
  double thrust_gain = 60.0;          ///< N per unit of normalised thrust
  double hover_normalised = 0.51;     ///< normalised thrust at u = hover_thrust
  double thrust_min = 0.25;           ///< normalised thrust clamp, low
  double thrust_max = 0.70;           ///< normalised thrust clamp, high
  Vec3 inertia{0.01, 0.01, 0.05};     ///< J used to send J_i omega_dot_i (not the plant's J)
  Vec3 torque_max{0.21, 0.14, 0.15};  ///< |normalised torque_i| clamp (roll, pitch, yaw)
};

/// The four mixer inputs: roll, pitch, yaw in [-1, 1] and thrust in [0, 1] (actuator_controls).
struct MixerInput {
  double roll = 0.0, pitch = 0.0, yaw = 0.0, thrust = 0.0;
};

/// Normalised thrust (u - 15.7)/60 + 0.51 clamped to [0.25, 0.70], u in N.
double normalised_thrust(const OutputPathParams& p, double u);
/// Normalised torques J_i omega_dot_i (no omega x J omega term), clamped per axis.
Vec3 normalised_torque(const OutputPathParams& p, const Vec3& omega_dot);
/// The controller output as the mixer receives it.
MixerInput output_path(const OutputPathParams& p, double u, const Vec3& omega_dot);
/// The same with the authors' code-as-flown outputs: `torque_extra` (normalised) added to
/// J omega_dot before the torque clamps, and `thrust_normalised` (when set) replacing the thrust
/// normalisation before its clamp.
MixerInput output_path(const OutputPathParams& p, double u, const Vec3& omega_dot,
                       const Vec3& torque_extra, std::optional<double> thrust_normalised);
/// The same from the normalised torque before the clamps (J omega_dot, or the torque of a law
/// that commands torque only).
MixerInput output_path_torque(const OutputPathParams& p, double u, const Vec3& J_omega_dot,
                              const Vec3& torque_extra, std::optional<double> thrust_normalised);

/// One rotor of a PX4 mixer geometry: output = roll r + pitch p + yaw y + thrust (+ boost).
struct MixerRotor {
  double roll_scale, pitch_scale, yaw_scale;
};

/// PX4 geometry from the rotor angle a (deg, from the nose, positive to the right) and the yaw
/// sign: roll scale cos(a + 90 deg), pitch scale cos(a).
MixerRotor mixer_rotor_from_angle(double angle_deg, double yaw_scale);

/// PX4's "4w" (quad wide): a = 68, -129, -68, 129 deg; yaw +1, +1, -1, -1.
std::array<MixerRotor, 4> quad_wide_geometry();

/// Which plant rotor each mixer output drives (see the header comment: the identity).
inline constexpr std::array<int, 4> kPlantRotorOfMixerOutput{0, 1, 2, 3};

/// What the saturation logic did, for logs and tests.
struct MixerStatus {
  bool lower_limit = false;  ///< some rotor < 0 before yaw
  bool upper_limit = false;  ///< some rotor > 1 before yaw
  bool yaw_limit = false;    ///< yaw was cut back
  double boost = 0.0;        ///< collective added (negative: removed)
  double roll_pitch_scale = 1.0;
  double thrust_reduction = 0.0;  ///< total collective lowered for yaw on the high side
};

/// PX4 v1.5.5 MultirotorMixer::mix semantics (all scales 1, idle 0, no slew limit):
/// (0) clamp roll, pitch, yaw to [-1, 1] and thrust to [0, 1]; (1) mix roll, pitch, thrust and
/// find min/max; (2) boost and roll/pitch scaling by the five cases of the source (low side only,
/// high side only, each with and without room for the other side, and both); (3) add yaw rotor
/// by rotor, cutting it back where a rotor leaves [0, 1] (on the high side after lowering the
/// collective by min(0.15, excess)); the cut-back yaw and thrust carry over to the next rotors;
/// (4) recompute all outputs with the final yaw and thrust and clamp to [0, 1].
class Px4MultirotorMixer {
 public:
  explicit Px4MultirotorMixer(const std::array<MixerRotor, 4>& rotors = quad_wide_geometry())
      : rotors_(rotors) {}
  /// Normalised rotor commands c in [0, 1], in the mixer's output order.
  Vec4 mix(const MixerInput& in, MixerStatus* status = nullptr) const;
  const std::array<MixerRotor, 4>& rotors() const { return rotors_; }

 private:
  std::array<MixerRotor, 4> rotors_;
};

/// Mixer outputs reordered to the plant's rotors, as rotor thrust commands [N] (c * f_max).
Vec4 plant_rotor_thrusts(const Vec4& mixer_outputs, double max_rotor_thrust);

}  // namespace dobibs::sitl
