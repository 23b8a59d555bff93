#include "dobibs/sitl/output_path.hpp"

#include <cmath>

namespace dobibs::sitl {

double normalised_thrust(const OutputPathParams& p, double u) {
  const double n = (u - p.hover_thrust) / p.thrust_gain + p.hover_normalised;
  return std::clamp(n, p.thrust_min, p.thrust_max);
}

Vec3 normalised_torque(const OutputPathParams& p, const Vec3& omega_dot) {
  const Vec3 tau = p.inertia.cwiseProduct(omega_dot);
  return tau.cwiseMax(-p.torque_max).cwiseMin(p.torque_max);
}

MixerInput output_path(const OutputPathParams& p, double u, const Vec3& omega_dot) {
  const Vec3 tau = normalised_torque(p, omega_dot);
  return {tau.x(), tau.y(), tau.z(), normalised_thrust(p, u)};
}

MixerInput output_path(const OutputPathParams& p, double u, const Vec3& omega_dot,
                       const Vec3& torque_extra, std::optional<double> thrust_normalised) {
  return output_path_torque(p, u, p.inertia.cwiseProduct(omega_dot), torque_extra,
                            thrust_normalised);
}

MixerInput output_path_torque(const OutputPathParams& p, double u, const Vec3& J_omega_dot,
                              const Vec3& torque_extra, std::optional<double> thrust_normalised) {
  const Vec3 tau = (J_omega_dot + torque_extra).cwiseMax(-p.torque_max).cwiseMin(p.torque_max);
  const double n = thrust_normalised ? std::clamp(*thrust_normalised, p.thrust_min, p.thrust_max)
                                     : normalised_thrust(p, u);
  return {tau.x(), tau.y(), tau.z(), n};
}

MixerRotor mixer_rotor_from_angle(double angle_deg, double yaw_scale) {
  const double a = angle_deg * M_PI / 180.0;
  return {std::cos(a + M_PI / 2.0), std::cos(a), yaw_scale};
}

std::array<MixerRotor, 4> quad_wide_geometry() {
  return {mixer_rotor_from_angle(68.0, 1.0), mixer_rotor_from_angle(-129.0, 1.0),
          mixer_rotor_from_angle(-68.0, -1.0), mixer_rotor_from_angle(129.0, -1.0)};
}

namespace {

// Collective change and roll/pitch scale of step (2). Limits of the boost: it may raise the
// collective by at most 0.5 T and lower it by at most 0.4 T.
struct Desaturation {
  double boost = 0.0;
  double scale = 1.0;
};

Desaturation desaturate(double T, double lo, double hi) {
  const double up = 0.5 * T;    // 1.5 T - T
  const double down = 0.4 * T;  // T - 0.6 T
  const double low_excess = -lo, high_excess = hi - 1.0;
  const double low_room = 1.0 - hi, high_room = lo;
  Desaturation d;
  if (lo < 0.0 && hi < 1.0) {
    if (low_excess <= low_room) {  // shifting up fits inside [0, 1] at the top
      if (up >= low_excess) {
        d.boost = low_excess;
      } else {
        d.boost = up;
        d.scale = (T + d.boost) / (T - lo);
      }
    } else {  // shifting up would push the top out: centre the violation, then scale
      d.boost = std::clamp(low_excess - low_room / 2.0, 0.0, up);
      d.scale = (T + d.boost) / (T - lo);
    }
  } else if (hi > 1.0 && lo > 0.0) {
    if (high_room >= high_excess) {
      if (down >= high_excess) {
        d.boost = -high_excess;
      } else {
        d.boost = -down;
        d.scale = (1.0 - (T + d.boost)) / (hi - T);
      }
    } else {
      d.boost = std::clamp(-(high_excess - high_room) / 2.0, -down, 0.0);
      d.scale = (1.0 - (T + d.boost)) / (hi - T);
    }
  } else if (lo < 0.0 && hi > 1.0) {
    d.boost = std::clamp(-(high_excess - low_excess) / 2.0, -down, up);
    d.scale = (T + d.boost) / (T - lo);
  }
  return d;
}

}  // namespace

Vec4 Px4MultirotorMixer::mix(const MixerInput& in, MixerStatus* status) const {
  const double roll = std::clamp(in.roll, -1.0, 1.0);
  const double pitch = std::clamp(in.pitch, -1.0, 1.0);
  double yaw = std::clamp(in.yaw, -1.0, 1.0);
  double T = std::clamp(in.thrust, 0.0, 1.0);

  // (1) roll, pitch and thrust only.
  Vec4 rp;
  double lo = 1.0, hi = 0.0;
  for (int i = 0; i < 4; ++i) {
    rp[i] = roll * rotors_[i].roll_scale + pitch * rotors_[i].pitch_scale;
    lo = std::min(lo, rp[i] + T);
    hi = std::max(hi, rp[i] + T);
  }
  // (2) collective boost and roll/pitch scaling.
  const Desaturation d = desaturate(T, lo, hi);
  MixerStatus st;
  st.lower_limit = lo < 0.0;
  st.upper_limit = hi > 1.0;
  st.boost = d.boost;
  st.roll_pitch_scale = d.scale;
  rp *= d.scale;

  // (3) yaw, cut back rotor by rotor; the reduced yaw and collective carry over.
  for (int i = 0; i < 4; ++i) {
    const double ys = rotors_[i].yaw_scale;
    const double out = rp[i] + yaw * ys + T + d.boost;
    if (out < 0.0) {
      yaw = std::abs(ys) <= 1e-7 ? 0.0 : -(rp[i] + T + d.boost) / ys;
      st.yaw_limit = true;
    } else if (out > 1.0) {
      const double reduction = std::min(0.15, out - 1.0);
      T -= reduction;
      st.thrust_reduction += reduction;
      yaw = std::abs(ys) <= 1e-7 ? 0.0 : (1.0 - (rp[i] + T + d.boost)) / ys;
      st.yaw_limit = true;
    }
  }
  // (4) final outputs, clamped (idle speed 0).
  Vec4 c;
  for (int i = 0; i < 4; ++i)
    c[i] = std::clamp(rp[i] + yaw * rotors_[i].yaw_scale + T + d.boost, 0.0, 1.0);
  if (status) *status = st;
  return c;
}

Vec4 plant_rotor_thrusts(const Vec4& mixer_outputs, double max_rotor_thrust) {
  Vec4 f;
  for (int i = 0; i < 4; ++i) f[kPlantRotorOfMixerOutput[i]] = max_rotor_thrust * mixer_outputs[i];
  return f;
}

}  // namespace dobibs::sitl
