// Reference trajectories p_d(t) with analytic derivatives up to the 4th (the backstepping law
// needs p_d, p_d', p_d'', p_d''', p_d''''; errata "Notation").
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "dobibs/core/scenario.hpp"

namespace dobibs {

/// p_d and its time derivatives: d[k] = d^k p_d / dt^k, k = 0..4, in N [m/s^k].
struct ReferenceSample {
  std::array<Vec3, 5> d;
  /// psi_d and its derivatives d^k psi_d / dt^k, k = 0..4 [rad/s^k], when the reference sets a
  /// yaw (has_yaw); otherwise zero, and the law's own yaw setting (YawParams) applies.
  std::array<double, 5> yaw{};
  bool has_yaw = false;
};

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  /// p_d and its first four derivatives at time t [s].
  virtual ReferenceSample evaluate(double t) const = 0;
  /// Times where some derivative up to the 4th is discontinuous (the integrator stops there).
  virtual std::vector<double> breakpoints() const { return {}; }
};

/// The paper's figure-8 (Section 4): p_d = [A sin(theta) + c_x, B sin(2 theta) + c_y, c_z],
/// with the phase integrated exactly, theta' = 2 pi / T(t), and T(t) ramping linearly from
/// T0 to T1 over [0, t_r]. The authors' code recomputed theta = 2 pi t / T(t), whose derivative
/// is not 2 pi / T(t) while T changes; `phase: authors` reproduces that (docs/model.md).
class Figure8 final : public Trajectory {
 public:
  explicit Figure8(const Figure8Params& p) : p_(p) {}
  ReferenceSample evaluate(double t) const override;
  std::vector<double> breakpoints() const override;
  /// theta and its derivatives 0..4 at t (phase: integrated).
  std::array<double, 5> phase(double t) const;
  /// The period T(t) [s]: T0 ramping linearly to T1 over [0, t_r], then T1.
  double period(double t) const;

 private:
  ReferenceSample evaluate_authors(double t) const;
  Figure8Params p_;
};

class Hover final : public Trajectory {
 public:
  explicit Hover(const HoverParams& p) : p_(p) {}
  ReferenceSample evaluate(double t) const override;

 private:
  HoverParams p_;
};

/// Horizontal circle of radius r at constant angular rate 2 pi / T, starting at center + [r,0,0].
class Circle final : public Trajectory {
 public:
  explicit Circle(const CircleParams& p) : p_(p) {}
  ReferenceSample evaluate(double t) const override;

 private:
  CircleParams p_;
};

std::unique_ptr<Trajectory> make_trajectory(const TrajectoryParams& params);

/// Derivatives 0..4 of sin(k theta(t)) given theta's derivatives 0..4 (Faa di Bruno).
std::array<double, 5> sin_chain(double k, const std::array<double, 5>& th);

}  // namespace dobibs
