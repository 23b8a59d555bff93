// Wind velocity w(t) in N, piecewise constant on a fixed step (the steps are integrator stops).
#pragma once

#include <memory>

#include "dobibs/core/random.hpp"
#include "dobibs/core/scenario.hpp"
#include "dobibs/core/turbulence.hpp"

namespace dobibs {

/// One wind model's realisation on the grid t_k = k Delta: what make_wind_source returns for the
/// model's parameters (wind_params.hpp). The random stream is the run's wind stream.
class WindSource {
 public:
  virtual ~WindSource() = default;
  /// w_0 [m/s] in N; may draw from `rng` (a stationary start).
  virtual Vec3 start(RandomStream& rng) = 0;
  /// Replace w_{k-1} by w_k in `w` (k >= 1, at time t = t_k).
  virtual void advance(double t, RandomStream& rng, Vec3& w) = 0;
  /// The turbulence filters (dryden, von_karman), else null.
  virtual const Turbulence* turbulence() const { return nullptr; }
};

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
  /// std::logic_error when `params.model` and the alternative of `params.params` disagree (a
  /// struct edited in code without WindParams::select).
  WindProcess(const WindParams& params, std::uint64_t seed);
  /// Wind held on [k Delta, (k+1) Delta).
  const Vec3& current() const { return w_; }
  /// Advance one step Delta.
  void step() {
    ++k_;
    source_->advance(time(), rng_, w_);
  }
  /// Delta [s].
  double step_size() const { return step_; }
  /// True when the wind changes in time (the simulator must stop at each step).
  bool is_stochastic() const { return stochastic_; }
  /// Time of the current value, k Delta after k steps [s].
  double time() const { return static_cast<double>(k_) * step_; }
  /// The turbulence filters (dryden, von_karman), else null.
  const Turbulence* turbulence() const { return source_->turbulence(); }

 private:
  double step_;
  bool stochastic_;
  RandomStream rng_;
  std::unique_ptr<WindSource> source_;
  Vec3 w_;
  long k_ = 0;
};

}  // namespace dobibs
