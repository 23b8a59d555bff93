// The composed SITL pipeline (sitl/pipeline.hpp) with trivial controller callbacks.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dobibs/sitl/pipeline.hpp"

using namespace dobibs;
using namespace dobibs::sitl;

namespace {

SensorTruth hover_truth() {
  SensorTruth s;
  s.p_N = Vec3(0.5, 0.5, -1.0);
  return s;
}

struct Recorder {
  std::vector<double> t, dt;
  SitlControl out{15.7, Vec3::Zero()};
  SitlController hook() {
    return [this](double ti, double dti, const SitlEstimate&) {
      t.push_back(ti);
      dt.push_back(dti);
      return out;
    };
  }
};

/// Run the pipeline against a fixed truth until t_end; returns the rotor commands at each
/// event.
std::vector<Vec4> run(SitlPipeline& pipe, const SensorTruth& truth, double t_end) {
  std::vector<Vec4> f;
  pipe.init(0.0, truth);
  for (double t = pipe.next_event_time(); t <= t_end; t = pipe.next_event_time()) {
    pipe.advance(t, truth);
    f.push_back(pipe.rotor_thrusts());
  }
  return f;
}

}  // namespace

// 4 ms IMU messages wake LPE (10 ms interval) every 12 ms and the controller (20 ms interval
// on LPE) every 24 ms: the controller sees measured dt = 24 ms, at ~41.7 Hz.
TEST(SitlPipeline, ControllerRunsOnTheSubscriptionChainWithMeasuredDt) {
  Recorder rec;
  SitlPipeline pipe({}, 1, rec.hook());
  run(pipe, hover_truth(), 2.0);
  ASSERT_GT(rec.t.size(), 50u);
  for (std::size_t i = 1; i < rec.t.size(); ++i) {
    EXPECT_NEAR(rec.t[i] - rec.t[i - 1], 0.024, 1e-9);
    EXPECT_NEAR(rec.dt[i], 0.024, 1e-9);
  }
  EXPECT_EQ(pipe.controller_calls(), static_cast<int>(rec.t.size()));
}

// The hover command u = 15.7 N maps to 0.51 on every rotor: 7.75 * 0.51 N each.
TEST(SitlPipeline, HoverCommandGivesEqualRotorThrusts) {
  Recorder rec;
  SitlPipeline pipe({}, 1, rec.hook());
  run(pipe, hover_truth(), 0.5);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(pipe.rotor_thrusts()[i], 7.75 * 0.51, 1e-12);
}

// A controller asking for a large pitch acceleration: the output path clamps J omega_dot to
// 0.14 and the 4w mixer spreads it; the held rotor thrusts change only at output ticks
// (every 20 ms), never in between.
TEST(SitlPipeline, RotorCommandsChangeOnlyAtOutputTicks) {
  Recorder rec;
  rec.out = {15.7, Vec3(0.0, 100.0, 0.0)};
  SitlPipelineParams params;
  SitlPipeline pipe(params, 1, rec.hook());
  pipe.init(0.0, hover_truth());
  Vec4 last = pipe.rotor_thrusts();
  int changes = 0;
  double t_first_change = -1;
  for (double t = pipe.next_event_time(); t <= 1.0; t = pipe.next_event_time()) {
    pipe.advance(t, hover_truth());
    if ((pipe.rotor_thrusts() - last).norm() > 0) {
      ++changes;
      if (t_first_change < 0) t_first_change = t;
      const double phase = std::remainder(t, params.output_clock.mean);
      EXPECT_NEAR(phase, 0.0, 1e-9) << t;
    }
    last = pipe.rotor_thrusts();
  }
  EXPECT_EQ(changes, 1);  // the command is constant after the controller's first call
  // At t = 0 the first controller call (the first LPE publication) and the first output tick
  // coincide; within one instant the simulator step runs before the output tick.
  EXPECT_NEAR(t_first_change, 0.0, 1e-12);
  const Px4MultirotorMixer mixer;
  const Vec4 expected = 7.75 * mixer.mix({0.0, 0.14, 0.0, 0.51});
  EXPECT_LT((pipe.rotor_thrusts() - expected).norm(), 1e-12);
}

// Hovering truth, jMAVSim master noise: the estimate stays near the truth. LPE's position error
// is set by the ~1 cm GPS walk and quantisation and the accelerometer noise integrated over the
// ~1 s correction time: a few cm; 10 cm is a generous bound that a broken chain (a sign error, a
// frame mix-up, a missing gravity term) exceeds within a second.
TEST(SitlPipeline, EstimateTracksAHoveringTruth) {
  Recorder rec;
  SitlPipeline pipe({}, 3, rec.hook());
  const SensorTruth truth = hover_truth();
  pipe.init(0.0, truth);
  double max_err = 0.0, max_tilt = 0.0;
  for (double t = pipe.next_event_time(); t <= 20.0; t = pipe.next_event_time()) {
    pipe.advance(t, truth);
    max_err = std::max(max_err, (pipe.estimate().p - truth.p_N).norm());
    max_tilt = std::max(max_tilt, std::acos(std::min(1.0, pipe.estimate().R.col(2).dot(kN3))));
  }
  EXPECT_LT(max_err, 0.10);
  EXPECT_LT(max_tilt, 0.01);
  EXPECT_GT(max_err, 0.0);  // noise reaches the estimate
}

TEST(SitlPipeline, DeterministicGivenTheSeed) {
  Recorder a, b, c;
  SitlPipelineParams params;
  params.output_clock = {0.020, 0.003, 0.001, 0.001};  // jittered whole-ms output ticks
  SitlPipeline pa(params, 5, a.hook()), pb(params, 5, b.hook()), pc(params, 6, c.hook());
  const auto fa = run(pa, hover_truth(), 3.0), fb = run(pb, hover_truth(), 3.0);
  const auto fc = run(pc, hover_truth(), 3.0);
  ASSERT_EQ(fa.size(), fb.size());
  for (std::size_t i = 0; i < fa.size(); ++i) EXPECT_EQ(fa[i], fb[i]);
  EXPECT_EQ(pa.estimate().p, pb.estimate().p);
  EXPECT_NE(pa.estimate().p, pc.estimate().p);
}

// jMAVSim's step jitter reaches the pipeline: its steps (the IMU messages the whole chain
// wakes on) keep the 4 ms mean and the configured spread (N = 5000 periods: tolerance 5 x the
// 1.03 / sqrt(N) relative standard error of test_sitl_timing.cpp), the controller's measured dt
// follows the jittered wake-ups, and the run stays a function of the seed. Off: the steps are
// the exact summed 4 ms grid (the counter the pipeline used before the option existed).
TEST(SitlPipeline, SimulatorStepJitterDrivesTheChain) {
  SitlPipelineParams params;
  params.sim_step_jitter = 0.001;
  for (const double jitter : {0.0, 0.001}) {
    params.sim_step_jitter = jitter;
    Recorder rec;
    SitlPipeline pipe(params, 9, rec.hook());
    const SensorTruth truth = hover_truth();
    pipe.init(0.0, truth);
    std::vector<double> steps{pipe.next_step_time()};
    for (double t = pipe.next_event_time(); t <= 20.0; t = pipe.next_event_time()) {
      pipe.advance(t, truth);
      if (pipe.next_step_time() != steps.back()) steps.push_back(pipe.next_step_time());
    }
    const int N = static_cast<int>(steps.size()) - 1;
    ASSERT_GT(N, 4900);
    if (jitter == 0.0) {
      double grid = 0.0;
      for (double s : steps) {
        ASSERT_EQ(s, grid);
        grid += 0.004;
      }
      for (std::size_t i = 1; i < rec.dt.size(); ++i) EXPECT_NEAR(rec.dt[i], 0.024, 1e-9);
      continue;
    }
    const double mean = (steps.back() - steps.front()) / N;
    double var = 0.0;
    for (int k = 1; k <= N; ++k) var += std::pow(steps[k] - steps[k - 1] - mean, 2) / (N - 1);
    EXPECT_NEAR(mean, 0.004, FixedRateClock::max_latency(jitter) / N + 1e-15);
    EXPECT_NEAR(std::sqrt(var), jitter, 5 * 1.03 * jitter / std::sqrt(N));
    double dt_min = 1.0, dt_max = 0.0;
    for (std::size_t i = 1; i < rec.dt.size(); ++i) {
      dt_min = std::min(dt_min, rec.dt[i]);
      dt_max = std::max(dt_max, rec.dt[i]);
    }
    EXPECT_LT(dt_min, 0.024 - 1e-4);  // the controller's dt is the measured, jittered one
    EXPECT_GT(dt_max, 0.024 + 1e-4);
    Recorder again;
    SitlPipeline twin(params, 9, again.hook());
    run(twin, truth, 20.0);
    EXPECT_EQ(twin.estimate().p, pipe.estimate().p);
    EXPECT_EQ(again.dt, rec.dt);
  }
}
