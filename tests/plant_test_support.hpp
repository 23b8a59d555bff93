// Test helpers for the plant and the allocation: a fixed-step classical RK4 over
// Plant::derivative (independent of the simulator's integrators) and the direction check of a
// thrust-priority allocation.
#pragma once

#include <gtest/gtest.h>

#include <vector>

#include "dobibs/core/plant.hpp"

namespace dobibs::test_support {

/// Classical RK4 over Plant::derivative with a fixed actuator input and wind.
class Rk4 {
 public:
  using State = std::vector<double>;
  explicit Rk4(const Plant& plant) : plant_(plant) {}

  void step(State& x, const ActuatorInput& in, const Vec3& wind, double h) {
    const size_t n = x.size();
    k1_.resize(n), k2_.resize(n), k3_.resize(n), k4_.resize(n), tmp_.resize(n);
    plant_.derivative(x, in, wind, k1_);
    for (size_t i = 0; i < n; ++i) tmp_[i] = x[i] + 0.5 * h * k1_[i];
    plant_.derivative(tmp_, in, wind, k2_);
    for (size_t i = 0; i < n; ++i) tmp_[i] = x[i] + 0.5 * h * k2_[i];
    plant_.derivative(tmp_, in, wind, k3_);
    for (size_t i = 0; i < n; ++i) tmp_[i] = x[i] + h * k3_[i];
    plant_.derivative(tmp_, in, wind, k4_);
    for (size_t i = 0; i < n; ++i)
      x[i] += h / 6.0 * (k1_[i] + 2.0 * k2_[i] + 2.0 * k3_[i] + k4_[i]);
  }
  /// n steps of size h.
  void run(State& x, const ActuatorInput& in, const Vec3& wind, double h, long n) {
    for (long k = 0; k < n; ++k) step(x, in, wind, h);
  }

 private:
  const Plant& plant_;
  State k1_, k2_, k3_, k4_, tmp_;
};

/// Whether the wrench w of a thrust-priority allocation of torque demand tau keeps its
/// direction: roll and pitch scaled by the same s in [0, 1], yaw by some k in [0, 1], and yaw
/// zero when s < 1 (yaw is cut first). tol: on the ratios.
inline testing::AssertionResult priority_scaled(const Vec4& w, const Vec3& tau, double tol) {
  const double sx = w[1] / tau.x(), sy = w[2] / tau.y(), sz = w[3] / tau.z();
  if (std::abs(sx - sy) > tol)
    return testing::AssertionFailure() << "roll scaled by " << sx << ", pitch by " << sy;
  if (sx < -tol || sx > 1.0 + tol) return testing::AssertionFailure() << "s = " << sx;
  if (sz < -tol || sz > 1.0 + tol) return testing::AssertionFailure() << "k = " << sz;
  if (sx < 1.0 - tol && std::abs(w[3]) > tol)
    return testing::AssertionFailure() << "roll/pitch cut (s = " << sx << ") but yaw " << w[3];
  return testing::AssertionSuccess();
}

}  // namespace dobibs::test_support
