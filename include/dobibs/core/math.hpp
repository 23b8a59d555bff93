// Small geometric helpers shared by the model, the controllers and the tests.
// Conventions (paper, Section 2): NED navigation frame N with n3 pointing down, body frame B
// (b1 forward, b2 right, b3 down). R = R_NB maps body-frame vectors to N. Quaternions are
// Hamilton, scalar first, q = [w, x, y, z], R(q) = R_NB.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace dobibs {

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Quat = Eigen::Quaterniond;

inline const Vec3 kN1{1.0, 0.0, 0.0};
inline const Vec3 kN2{0.0, 1.0, 0.0};
inline const Vec3 kN3{0.0, 0.0, 1.0};

/// Skew operator S(x) of the paper: S(x) y = x × y.
inline Mat3 skew(const Vec3& x) {
  Mat3 s;
  s << 0.0, -x.z(), x.y(), x.z(), 0.0, -x.x(), -x.y(), x.x(), 0.0;
  return s;
}

/// Wrap an angle to (-pi, pi].
inline double wrap_pi(double a) {
  a = std::remainder(a, 2.0 * M_PI);
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

/// ZYX (yaw-pitch-roll) Euler angles [roll, pitch, yaw] of R_NB, in rad.
inline Vec3 euler_zyx(const Mat3& R) {
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw};
}

/// R_NB from ZYX Euler angles [roll, pitch, yaw] in rad.
inline Mat3 rotation_from_euler_zyx(const Vec3& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), kN3) * Eigen::AngleAxisd(rpy.y(), kN2) *
          Eigen::AngleAxisd(rpy.x(), kN1))
      .toRotationMatrix();
}

/// Rotation matrix of a (not necessarily unit) quaternion [w, x, y, z]; normalises first.
inline Mat3 rotation_from_quat(const double* q) {
  return Quat(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

}  // namespace dobibs
