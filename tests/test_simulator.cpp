// Closed-loop behaviour of whole runs: disturbance rejection, BS's steady offset, determinism,
// failure statuses.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

#include "dobibs/core/dobibs_controller.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/core/random.hpp"
#include "dobibs/core/wind.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/sim/simulator.hpp"
#include "dobibs/sim/verify.hpp"

using namespace dobibs;

namespace {

Scenario hover_with_constant_force(ControllerParams::Type type, Vec3 force) {
  Scenario s = verification_scenario();
  s.controller.select(type);
  s.trajectory = HoverParams{Vec3(0.0, 0.0, -1.0)};
  s.initial.position = Vec3(0.5, 0.5, -1.0);
  s.disturbance.model = ConstantForce{force};
  s.integrator.rtol = 1e-10;
  s.integrator.atol = 1e-10;
  s.duration = 40.0;
  s.metrics.window_start = 35.0;
  return s;
}

struct Last final : SampleSink {
  TraceSample s;
  std::vector<TraceSample> all;
  void on_sample(const TraceSample& x) override {
    s = x;
    all.push_back(x);
    all.back().state = {};
  }
};

}  // namespace

TEST(Rejection, ObserverAndIntegralVariantsRemoveAConstantForce) {
  const Vec3 d(0.0, -0.45, -5.0);
  for (auto t : {ControllerParams::Type::kDobBS, ControllerParams::Type::kIBS,
                 ControllerParams::Type::kDobIBS}) {
    Last last;
    const auto r = simulate(hover_with_constant_force(t, d), &last);
    ASSERT_TRUE(r.ok()) << r.reason;
    // Slowest error mode decays like exp(-0.5 t) (observer) or faster: after 40 s the error is
    // ~1e-8 of the initial 0.7 m.
    EXPECT_LT((last.s.p - last.s.ref.d[0]).norm(), 1e-5) << display_name(t);
  }
}

TEST(Rejection, BacksteppingKeepsTheOffsetOfItsErrorSystemEquilibrium) {
  // Without integral and observer, d~ = d_f and the error system x' = A x + B d_f has the
  // equilibrium x* = -A^{-1} (B d_f + E); without the integral delta2 = e = p - p_d.
  const Vec3 d(0.0, -0.45, -5.0);
  Last last;
  const Scenario s = hover_with_constant_force(ControllerParams::Type::kBS, d);
  const auto r = simulate(s, &last);
  ASSERT_TRUE(r.ok()) << r.reason;
  const auto ctrl = make_controller(s.controller, s.vehicle);
  const auto& c = dynamic_cast<const DobibsController&>(*ctrl);
  const auto& k = c.gains();
  const double m = c.model().m;
  // Block rows (no integral) of A with B = [0; I; c4 I; k P]; at equilibrium R = R*, P = P*.
  Eigen::Matrix4d A;
  A << -k.k2, 1.0 / m, 0, 0, -1.0 / m, -k.k3, 1, 0, 0, -1, -k.k4, 1, 0, 0, -1, -k.k5;
  const Vec3 b3 =
      Quat(last.s.q[0], last.s.q[1], last.s.q[2], last.s.q[3]).toRotationMatrix().col(2);
  const Mat3 P = Mat3::Identity() - b3 * b3.transpose();
  Eigen::Matrix<double, 12, 12> Af = Eigen::Matrix<double, 12, 12>::Zero();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) Af.block<3, 3>(3 * i, 3 * j) = A(i, j) * Mat3::Identity();
  // E = b3 (b3^T delta4 - b3'^T delta5) with b3' = 0 at rest: row 5 becomes -P delta4 - k5 delta5.
  Af.block<3, 3>(9, 6) = -P;
  Eigen::Matrix<double, 12, 1> Bd;
  Bd << Vec3::Zero(), d, c.c4() * d, c.k_const() * P * d;
  const Eigen::Matrix<double, 12, 1> x_star = -Af.colPivHouseholderQr().solve(Bd);
  const Vec3 e = last.s.p - last.s.ref.d[0];
  EXPECT_GT(e.norm(), 0.05);  // a real offset (~0.2 m)
  EXPECT_LT((e - x_star.head<3>()).norm(), 1e-6 * (1.0 + e.norm()));
}

TEST(Rejection, NoDisturbanceAllVariantsTrackTheFigure8) {
  for (auto t : {ControllerParams::Type::kBS, ControllerParams::Type::kDobBS,
                 ControllerParams::Type::kIBS, ControllerParams::Type::kDobIBS}) {
    Scenario s = verification_scenario();
    s.controller.select(t);
    s.disturbance.model = NoDisturbance{};
    s.duration = 40.0;
    s.metrics.window_start = 30.0;
    s.integrator.rtol = 1e-10;
    s.integrator.atol = 1e-10;
    const auto r = simulate(s);
    ASSERT_TRUE(r.ok()) << r.reason;
    // Exponential convergence (rate >= ~0.3/s for these gains) from 0.7 m: < 1e-4 after 30 s.
    EXPECT_LT(r.metrics.max_error, 1e-4) << display_name(t);
  }
}

TEST(Determinism, SameSeedSameTraceBitForBit) {
  Scenario s;  // the paper scenario: sampled, rotor lag, OU wind, sensor noise
  s.duration = 5.0;
  s.metrics.window_start = 1.0;
  Last a, b;
  simulate(s, &a);
  simulate(s, &b);
  ASSERT_EQ(a.all.size(), b.all.size());
  for (size_t i = 0; i < a.all.size(); ++i) {
    ASSERT_EQ(a.all[i].p, b.all[i].p);
    ASSERT_EQ(a.all[i].wind, b.all[i].wind);
  }
  s.seed = 2;
  Last c;
  simulate(s, &c);
  EXPECT_NE(a.all.back().wind, c.all.back().wind);
}

TEST(Determinism, ControllersShareTheWindRealisation) {
  Scenario s;
  s.duration = 3.0;
  s.metrics.window_start = 1.0;
  Last a, b;
  simulate(s, &a);
  s.controller.select(ControllerParams::Type::kBS);
  simulate(s, &b);
  ASSERT_EQ(a.all.size(), b.all.size());
  for (size_t i = 0; i < a.all.size(); ++i) ASSERT_EQ(a.all[i].wind, b.all[i].wind);
}

namespace {
/// A set-point 20 cm below the start with the "ground" (a table top) 5 cm below the start.
Scenario ground_contact_scenario() {
  Scenario s = verification_scenario();
  s.trajectory = HoverParams{Vec3(0.5, 0.5, -0.8)};
  s.limits.ground_z = -0.95;
  s.duration = 10.0;
  s.metrics.window_start = 0.0;
  return s;
}
}  // namespace

TEST(Failures, GroundContactIsARecordedStatus) {
  const auto r = simulate(ground_contact_scenario());
  EXPECT_EQ(r.status, RunStatus::kGround);
  EXPECT_GT(r.t_end, 0.0);
  EXPECT_LT(r.t_end, 10.0);
}

TEST(Failures, EveryMethodLocatesTheGroundContactAtTheSameTime) {
  // The root (p_z = ground_z) is found on each method's interpolant (CVODE's Nordsieck array,
  // ARKODE's Hermite interpolant) to ~100 eps (|t| + |h|); with rtol 1e-10 the trajectories agree
  // to ~1e-9 m, so the contact times (t ~ 0.52 s) agree to measured <= 3e-10 s (BDF 2.6e-10,
  // dp54 2e-12, bs32 6e-11). Bound 1e-8 s; a root taken at the end of a step instead of located
  // inside it would be off by up to a step (~1e-3 s).
  Scenario s = ground_contact_scenario();
  s.integrator.rtol = 1e-10;
  s.integrator.atol = 1e-10;
  s.integrator.method = IntegratorParams::Method::kAdams;
  const auto ref = simulate(s);
  ASSERT_EQ(ref.status, RunStatus::kGround);
  for (auto m : {IntegratorParams::Method::kBdf, IntegratorParams::Method::kDormandPrince54,
                 IntegratorParams::Method::kBogackiShampine32}) {
    s.integrator.method = m;
    const auto r = simulate(s);
    EXPECT_EQ(r.status, RunStatus::kGround) << static_cast<int>(m);
    EXPECT_NEAR(r.t_end, ref.t_end, 1e-8) << static_cast<int>(m);
  }
}

TEST(Failures, ThrustCollapseEndsTheRunWithAStatus) {
  Scenario s = verification_scenario();
  s.controller.mode = ControllerParams::Mode::kSampled;
  s.controller.rate = 50.0;
  s.controller.backstepping().gains =
      BacksteppingGains{40, 40, 40, 40, 40, 0.5};  // unstable when sampled
  s.duration = 10.0;
  s.metrics.window_start = 0.0;
  const auto r = simulate(s);
  EXPECT_NE(r.status, RunStatus::kOk);
  EXPECT_FALSE(r.reason.empty());
}

TEST(Sampled, ConvergesToContinuousAsTheRateGrows) {
  Scenario s = verification_scenario();
  s.duration = 20.0;
  s.metrics.window_start = 10.0;
  const auto rc = simulate(s);
  s.controller.mode = ControllerParams::Mode::kSampled;
  s.integrator.rtol = 1e-8;
  s.integrator.atol = 1e-10;
  s.controller.rate = 250.0;
  const auto r250 = simulate(s);
  s.controller.rate = 50.0;
  const auto r50 = simulate(s);
  ASSERT_TRUE(rc.ok() && r250.ok() && r50.ok());
  EXPECT_EQ(r250.controller_ticks, 5000);
  // Zero-order hold and forward Euler at h perturb the loop by O(h): the steady-state RMSE
  // (3.0e-4 m continuous) moves by ~1e-5 m at 250 Hz (measured 9e-6) and several times more at
  // 50 Hz (measured 1.4e-4). Both bounds fail if sampling were ignored or mis-timed.
  const double d250 = std::abs(r250.metrics.rmse - rc.metrics.rmse);
  const double d50 = std::abs(r50.metrics.rmse - rc.metrics.rmse);
  EXPECT_LT(d250, 0.1 * rc.metrics.rmse);
  EXPECT_GT(d50, 3.0 * d250);
  EXPECT_GT(d250, 0.0);
}

// Interrupts (core/interrupt.hpp): the cancel flag ends a run where it is, with status
// interrupted; without a flag of its own a run polls the process's.
namespace {
struct SetFlagAtSample final : SampleSink {
  std::atomic<bool>* flag;
  int at, n = 0;
  SetFlagAtSample(std::atomic<bool>* f, int k) : flag(f), at(k) {}
  void on_sample(const TraceSample&) override {
    if (++n == at) flag->store(true);
  }
};
}  // namespace

TEST(Interrupt, FlagSetBetweenOutputSamplesStopsAtTheNextOne) {
  Scenario s = verification_scenario();  // continuous, exact sensors: one solver call
  s.duration = 10.0;
  std::atomic<bool> flag{false};
  SetFlagAtSample sink(&flag, 5);  // samples at k / 20 Hz: the 5th is t = 0.2 s
  const RunResult r = simulate(s, &sink, &flag);
  EXPECT_EQ(r.status, RunStatus::kInterrupted);
  EXPECT_NEAR(r.t_end, 4.0 / s.output.rate, 1e-12);
  EXPECT_EQ(sink.n, 6);  // the five, and the last sample that shows where the run ended
}

TEST(Interrupt, ProcessFlagIsTheDefault) {
  Scenario s = verification_scenario();
  interrupt_flag().store(true);
  const RunResult r = simulate(s);
  EXPECT_THROW(check_interrupt("testing"), Interrupted);
  interrupt_flag().store(false);
  EXPECT_NO_THROW(check_interrupt("testing"));
  EXPECT_EQ(r.status, RunStatus::kInterrupted);
  EXPECT_EQ(r.t_end, 0.0);
}

// Inside one long solver call (no stop and no output sample for 1e5 s): the right-hand side
// sees the flag. Uninterrupted this run takes minutes; the flag comes from another thread.
TEST(Interrupt, StopsInsideASolverCall) {
  Scenario s = verification_scenario();
  s.duration = 1e5;
  s.output.rate = 1e-3;  // a sample at t = 0 and then every 1000 s
  s.integrator.rtol = 1e-13;
  s.integrator.atol = 1e-14;
  s.integrator.max_steps = 1000000000;
  std::atomic<bool> flag{false};
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    flag.store(true);
  });
  const RunResult r = simulate(s, nullptr, &flag);
  t.join();
  EXPECT_EQ(r.status, RunStatus::kInterrupted);
  // Before the first output sample after t = 0: only the poll in the right-hand side stops a
  // run there (uninterrupted, 1000 s at these tolerances take many seconds).
  EXPECT_LT(r.t_end, 1000.0);
}

// The trace's wind at a sample time t is the wind process after floor(t / Delta) steps, at
// every sample and in every loop, including the last sample at t = duration (a step due at the
// end of the run is taken before it is recorded).
TEST(SimulatorWind, EverySampleShowsTheWindOfItsTimeUpToTheEnd) {
  for (const char* sets : {"controller.mode=sampled", "controller.mode=continuous"}) {
    Scenario s = default_scenario({"duration=1.2", sets, "metrics.window_start=0"});
    TraceRecorder rec;
    ASSERT_TRUE(simulate(s, &rec).ok());
    ASSERT_NEAR(rec.samples.back().t, s.duration, 1e-12);
    WindProcess w(s.wind, derive_seed(s.seed, "wind"));
    long k = 0;
    for (const auto& smp : rec.samples) {
      const long due = static_cast<long>(std::floor(smp.t / w.step_size() + 1e-6));
      for (; k < due; ++k) w.step();
      EXPECT_EQ(smp.wind, w.current()) << sets << " at t = " << smp.t;
    }
  }
}
