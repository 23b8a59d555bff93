// One output sample of a run and the sinks that consume samples (trace recorder, metrics).
#pragma once

#include <limits>
#include <span>
#include <vector>

#include "dobibs/core/controller.hpp"
#include "dobibs/core/plant.hpp"

namespace dobibs {

struct TraceSample {
  double t = 0.0;
  Vec3 p, v, omega;
  Vec4 q;      ///< [w x y z], R_NB
  Vec3 euler;  ///< [roll, pitch, yaw] ZYX [rad]
  ReferenceSample ref;
  ControlCommand command;  ///< controller output (u, tau), held in sampled mode
  PlantOutputs plant;      ///< rotor commands and thrusts, actual wrench, true d_f
  Vec3 wind;
  ControllerLog log;
  /// The loop's own channels (ControlLoop::loop_channels(): what the controller saw, the
  /// estimators' internals), in declaration order; empty for a loop that declares none.
  ControllerLog loop_log;
  /// p^ - p_d as the law computed it at its last evaluation: the estimate it was fed against
  /// its reference [m] (N). NaN where the loop has no estimate (metrics.error: estimate).
  Vec3 estimate_error = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  std::span<const double> state;  ///< the full integrator state (valid during on_sample only)
};

class SampleSink {
 public:
  virtual ~SampleSink() = default;
  virtual void on_sample(const TraceSample& s) = 0;
  /// Whether the samples must carry the controller's log (TraceSample::log); a law is then
  /// evaluated with its log at every evaluation, which costs time.
  virtual bool wants_controller_log() const { return true; }
};

/// Keeps every sample (for the HDF5 trace).
class TraceRecorder final : public SampleSink {
 public:
  void on_sample(const TraceSample& s) override {
    samples.push_back(s);
    samples.back().state = {};
  }
  std::vector<TraceSample> samples;
};

/// Keeps (t, full integrator state) at each sample: for checks along a trajectory.
class StateRecorder final : public SampleSink {
 public:
  void on_sample(const TraceSample& s) override {
    t.push_back(s.t);
    y.emplace_back(s.state.begin(), s.state.end());
  }
  bool wants_controller_log() const override { return false; }
  std::vector<double> t;
  std::vector<std::vector<double>> y;
};

}  // namespace dobibs
