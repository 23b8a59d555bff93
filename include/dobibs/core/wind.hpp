// Wind velocity w(t) in N, piecewise constant on a fixed step (the steps are integrator stops).
#pragma once

#include <optional>

#include "dobibs/core/random.hpp"
#include "dobibs/core/scenario.hpp"
#include "dobibs/core/turbulence.hpp"

namespace dobibs {

/// The paper's wind (Section 4): dw/dt = -w/tau + W/tau + nu, read as an Ornstein-Uhlenbeck
/// process whose per-axis stationary standard deviation is sigma (docs/model.md). It is
/// discretised exactly on the step Delta:
///   w_{k+1} = W + phi (w_k - W) + sigma sqrt(1 - phi^2) xi_k,  phi = exp(-Delta/tau),
/// with independent standard normals xi_k per axis, so the stationary std is sigma for any Delta.
/// `jmavsim` reproduces jMAVSim's recurrence w += Delta (sigma xi + (W - w)/tau) with one scalar
/// xi shared by all axes (its stationary std depends on Delta).
/// `dryden` / `von_karman`: W plus turbulence (turbulence.hpp), exact on any step. `gust`,
/// `sinusoid`, `csv`: W plus a deterministic profile evaluated at the step times k Delta.
class WindProcess {
 public:
  WindProcess(const WindParams& params, std::uint64_t seed);
  /// Wind held on [k Delta, (k+1) Delta).
  const Vec3& current() const { return w_; }
  /// Advance one step Delta.
  void step();
  double step_size() const { return params_.step; }
  /// True when the wind changes in time (the simulator must stop at each step).
  bool is_stochastic() const;
  /// Time of the current value, k Delta after k steps [s].
  double time() const { return static_cast<double>(k_) * params_.step; }
  /// The turbulence filters (dryden, von_karman), else null.
  const Turbulence* turbulence() const { return turbulence_ ? &*turbulence_ : nullptr; }

 private:
  /// W plus the deterministic profile at time t (gust, sinusoid, csv).
  Vec3 profile(double t) const;

  WindParams params_;
  RandomStream rng_;
  Vec3 w_;
  double phi_;
  long k_ = 0;
  double gust_duration_ = 0.0;
  std::optional<Turbulence> turbulence_;
};

}  // namespace dobibs
