#include "dobibs/core/mixer.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace dobibs {

Mixer::Mixer(double L, double c) {
  // Rotor positions in B at 45 deg off the axes: r = L [cos phi, sin phi, 0].
  const double a = L / std::sqrt(2.0);
  const double rx[4] = {a, -a, a, -a};
  const double ry[4] = {a, -a, -a, a};
  const double spin[4] = {1.0, 1.0, -1.0, -1.0};
  for (int i = 0; i < 4; ++i) {
    // Force -f b3 at r gives torque r x (-f n3) = f [-r_y, r_x, 0].
    M_(0, i) = 1.0;
    M_(1, i) = -ry[i];
    M_(2, i) = rx[i];
    M_(3, i) = spin[i] * c;
  }
  M_inv_ = M_.inverse();
}

Mixer::Mixer(const Mat4& M) : M_(M), M_inv_(M.inverse()) {}

namespace {
/// The largest k in [0, 1] with base + k d in [0, f_max] per rotor, for base within the box.
double largest_fitting_step(const Vec4& base, const Vec4& d, double f_max) {
  double k = 1.0;
  for (int i = 0; i < 4; ++i) {
    if (d[i] > 0.0)
      k = std::min(k, (f_max - base[i]) / d[i]);
    else if (d[i] < 0.0)
      k = std::min(k, base[i] / -d[i]);
  }
  return std::max(k, 0.0);
}
}  // namespace

Vec4 Mixer::allocate_thrust_priority(double T, const Vec3& tau, double f_max) const {
  const Vec4 exact = allocate(T, tau);
  if ((exact.array() >= 0.0).all() && (exact.array() <= f_max).all()) return exact;
  // The columns of M^-1: the rotor thrusts of one unit of T, tau_x, tau_y, tau_z each.
  const double Tc = std::clamp(T, 0.0, 4.0 * f_max);
  const Vec4 f0 = M_inv_.col(0) * Tc;  // within [0, f_max]: T/4 each
  const Vec4 rp = M_inv_.col(1) * tau.x() + M_inv_.col(2) * tau.y();
  const Vec4 yaw = M_inv_.col(3) * tau.z();
  Vec4 f;
  const double s = largest_fitting_step(f0, rp, f_max);
  if (s >= 1.0) {
    const Vec4 f_rp = f0 + rp;
    f = f_rp + largest_fitting_step(f_rp, yaw, f_max) * yaw;  // yaw last
  } else {
    f = f0 + s * rp;  // yaw dropped, roll/pitch scaled
  }
  return f.cwiseMax(0.0).cwiseMin(f_max);  // rounding only
}

}  // namespace dobibs
