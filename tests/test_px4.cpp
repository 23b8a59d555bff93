// The PX4-style cascade: its normalisation on this frame, the allocation's desaturation, the
// thrust-vector limits, the attitude loop's small-angle behaviour, the multi-rate hold, figure-8
// tracking without disturbance (sampled) and anti-windup on a saturating step.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "dobibs/core/controllers/px4_controller.hpp"
#include "dobibs/core/random.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/sim/simulator.hpp"
#include "dobibs/sim/verify.hpp"

using namespace dobibs;

namespace {

constexpr double kDeg = M_PI / 180.0;

Px4Controller make(const Px4Params& p = {}, double rate = 400.0) {
  return Px4Controller(p, RigidBodyModel{}, VehicleParams{}.arm_length, rate, 100.0, 200.0);
}

Measurement at(const Vec3& p, const Mat3& R = Mat3::Identity()) {
  return {p, Vec3::Zero(), R, Vec3::Zero()};
}

ReferenceSample hover_at(const Vec3& p) { return Hover(HoverParams{p}).evaluate(0.0); }

/// Ideal actuators, exact sensors, no disturbance, the cascade at PX4's rates.
Scenario px4_scenario() {
  Scenario s = verification_scenario();
  s.controller.select(ControllerParams::Type::kPX4);
  s.controller.mode = ControllerParams::Mode::kSampled;
  s.controller.rate = 400.0;
  s.disturbance.model = NoDisturbance{};
  return s;
}

}  // namespace

// docs/baselines.md: thrust 1 = 4 x 7.75 N = 31 N, hover 15.696/31 = 0.5063; one roll/pitch
// unit = 2 T_max L = 2.5575 N m; one yaw unit = 4 x 0.05 = 0.2 N m; and one roll unit moves each
// rotor by +-1/sqrt(2) of full thrust.
TEST(Px4Normalisation, HoverThrustAndTorqueUnitsOnThisFrame) {
  const auto c = make();
  EXPECT_NEAR(c.hover_thrust(), 1.6 * 9.81 / 31.0, 1e-12);
  const auto constants = c.constants();
  std::map<std::string, double> k(constants.begin(), constants.end());
  EXPECT_NEAR(k["thrust_unit_N"], 31.0, 1e-12);
  EXPECT_NEAR(k["roll_pitch_unit_Nm"], 2.0 * 7.75 * 0.165, 1e-12);
  EXPECT_NEAR(k["yaw_unit_Nm"], 0.2, 1e-12);
  const Px4Allocation a = c.allocate(0.5, Vec3(0.1, 0.0, 0.0));
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(std::abs(a.motors[i] - 0.5), 0.1 / std::sqrt(2.0), 1e-12);
  const ControlCommand w = c.wrench(a.motors);
  EXPECT_NEAR(w.thrust, 0.5 * 31.0, 1e-12);
  EXPECT_NEAR(w.torque.x(), 0.1 * 2.0 * 7.75 * 0.165, 1e-12);
  EXPECT_NEAR(w.torque.y(), 0.0, 1e-12);
}

// The allocation never leaves [0, 1]; a feasible demand is delivered exactly; an infeasible one
// keeps roll/pitch by lowering the collective, and yaw gives way first.
TEST(Px4Allocation, DesaturationKeepsRotorsInRangeWithRollPitchPriority) {
  const auto c = make();
  RandomStream rng(7);
  for (int i = 0; i < 500; ++i) {
    const double T = rng.uniform();
    const Vec3 tau(0.5 * rng.normal(), 0.5 * rng.normal(), 0.5 * rng.normal());
    const Px4Allocation a = c.allocate(T, tau);
    EXPECT_GE(a.motors.minCoeff(), 0.0);
    EXPECT_LE(a.motors.maxCoeff(), 1.0);
    EXPECT_LE(a.thrust, T + 1e-12);  // airmode off: the collective is never raised
  }
  const Px4Allocation ok = c.allocate(0.5, Vec3(0.05, -0.05, 0.1));
  EXPECT_NEAR((ok.torque - Vec3(0.05, -0.05, 0.1)).norm(), 0.0, 1e-12);
  EXPECT_EQ(ok.saturation, (std::array<int, 3>{0, 0, 0}));
  // Collective 0.95 with 0.2 of roll: roll is kept whole, the collective gives.
  const Px4Allocation hi = c.allocate(0.95, Vec3(0.2, 0.0, 0.0));
  EXPECT_NEAR(hi.torque.x(), 0.2, 1e-12);
  EXPECT_NEAR(hi.thrust, 1.0 - 0.2 / std::sqrt(2.0), 1e-9);  // the top rotor just at 1
  // Roll at the limit plus yaw: roll kept, yaw reduced and flagged.
  const Px4Allocation yaw = c.allocate(0.5, Vec3(0.5 * std::sqrt(2.0), 0.0, 0.3));
  EXPECT_NEAR(yaw.torque.x(), 0.5 * std::sqrt(2.0), 1e-9);
  EXPECT_LT(yaw.torque.z(), 0.3);
  EXPECT_EQ(yaw.saturation[2], 1);
  // Without desaturation the plain mix is clipped (what the plant's clipping does).
  Px4Params p;
  p.desaturate = false;
  const Px4Allocation clip = make(p).allocate(0.95, Vec3(0.2, 0.0, 0.0));
  EXPECT_LT(clip.torque.x(), 0.2 - 1e-3);
  EXPECT_EQ(clip.saturation[0], 1);
}

// Hand cases worked through PX4's airmode-off sequential desaturation (MultirotorMixer::
// mix_airmode_disabled / mix_yaw; ControlAllocationSequentialDesaturation::mixAirmodeDisabled /
// mixYaw do the same): on this frame one unit of yaw moves each rotor by +-1 and one unit of
// roll by +-1/sqrt(2).
TEST(Px4Allocation, HandCasesFromPx4sDesaturation) {
  const auto c = make();
  // Collective 0.9, yaw 0.3: rotors 1.2 / 0.6; yaw is cut only to the 15 % headroom (1.15,
  // yaw 0.25), then the collective is lowered by 0.15 to bring the top pair to 1:
  // rotors {1, 1, 0.5, 0.5}, collective 0.75, yaw 0.25 (without the headroom: 0.9 / 0.1).
  const Px4Allocation a = c.allocate(0.9, Vec3(0.0, 0.0, 0.3));
  EXPECT_NEAR(a.thrust, 0.75, 1e-12);
  EXPECT_NEAR(a.torque.z(), 0.25, 1e-12);
  EXPECT_NEAR(a.torque.head<2>().norm(), 0.0, 1e-12);
  Vec4 sorted = a.motors;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_NEAR((sorted - Vec4(0.5, 0.5, 1.0, 1.0)).norm(), 0.0, 1e-12);
  EXPECT_EQ(a.saturation[2], 1);
  // Collective 0.9, roll 1: rotors 0.9 +- 0.7071 = 1.6071 / 0.1929. Collective step: the full
  // shift lowers it by 0.6071 (rotors 1 / -0.4142), the unguarded half-shift raises it again
  // by 0.2071 (1.2071 / -0.2071, centred); roll step: roll cut to 1/sqrt(2), rotors 1 / 0:
  // collective 0.5, roll 0.7071. (Guarding the half-shift too gives collective 0.2929, roll
  // 0.4142: the collective drops below the bottom rotor's need and roll pays for it.)
  const Px4Allocation r = c.allocate(0.9, Vec3(1.0, 0.0, 0.0));
  EXPECT_NEAR(r.thrust, 0.5, 1e-12);
  EXPECT_NEAR(r.torque.x(), 1.0 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(r.motors.minCoeff(), 0.0, 1e-12);
  EXPECT_NEAR(r.motors.maxCoeff(), 1.0, 1e-12);
  EXPECT_EQ(r.saturation[0], 1);
  // A first collective shift that would raise the collective is skipped, half-shift and all:
  // collective 0.05 with roll 0.2 (rotors 0.05 +- 0.1414) keeps its collective, roll is cut to
  // 0.05 sqrt(2) so the low rotors sit at 0.
  const Px4Allocation lo = c.allocate(0.05, Vec3(0.2, 0.0, 0.0));
  EXPECT_NEAR(lo.thrust, 0.05, 1e-12);
  EXPECT_NEAR(lo.torque.x(), 0.05 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(lo.motors.minCoeff(), 0.0, 1e-12);
}

// Large position errors in every direction: the thrust vector respects the tilt limit, the
// collective limits and keeps the horizontal margin at full vertical demand.
TEST(Px4ThrustVector, TiltAndCollectiveLimitsHold) {
  const auto c = make();
  RandomStream rng(3);
  std::vector<double> x(Px4State::kSize);
  for (int i = 0; i < 500; ++i) {
    const Vec3 e(20 * rng.normal(), 20 * rng.normal(), 20 * rng.normal());
    c.initial_state(0.0, at(Vec3::Zero()), x);
    const Px4PositionOut o = c.position_loop(at(Vec3::Zero()), hover_at(e), x);
    const Vec3& thr = o.thr_sp;
    EXPECT_LE(thr.norm(), 1.0 + 1e-12);
    EXPECT_LE(-thr.z(), 1.0 + 1e-12);
    EXPECT_GE(-thr.z(), 0.12 * std::cos(45 * kDeg) - 1e-12);
    EXPECT_LE(std::atan2(thr.head<2>().norm(), -thr.z()), 45 * kDeg + 1e-9);
    EXPECT_LE(o.vel_sp.head<2>().norm(), 12.0 + 1e-9);
    EXPECT_GE(o.vel_sp.z(), -3.0 - 1e-12);
    EXPECT_LE(o.vel_sp.z(), 1.5 + 1e-12);
  }
  // Full climb demand with a horizontal error: the margin MPC_THR_XY_MARG = 0.3 stays for xy.
  c.initial_state(0.0, at(Vec3::Zero()), x);
  const Px4PositionOut o = c.position_loop(at(Vec3::Zero()), hover_at(Vec3(5, 0, -50)), x);
  EXPECT_NEAR(o.thr_sp.head<2>().norm(), 0.3, 1e-9);
  EXPECT_NEAR(o.thr_sp.norm(), 1.0, 1e-9);
}

// Small attitude errors: the rate set-point is K times the rotation vector (roll, pitch), and
// for a yaw error MC_YAW_P times it (the yaw weight cancels: gain / w times w of the error).
TEST(Px4Attitude, SmallErrorsGiveGainTimesRotationVector) {
  const auto c = make();
  const double a = 0.02;
  for (int axis = 0; axis < 3; ++axis) {
    const Mat3 R_sp = Eigen::AngleAxisd(a, Vec3::Unit(axis)).toRotationMatrix();
    const Vec3 w = c.attitude_loop(Mat3::Identity(), R_sp);
    const double gain = axis == 2 ? 2.8 : 4.0;
    // 2 sin(a/2) (tilt) and 2 sin(0.4 a / 2) / 0.4 (yaw): within a^3 of a.
    EXPECT_NEAR(w[axis], gain * a, gain * a * a * a) << axis;
    for (int j = 0; j < 3; ++j)
      if (j != axis) {
        EXPECT_NEAR(w[j], 0.0, 1e-12) << axis;
      }
  }
  // Rate limits: a 90 degree roll error asks for at most 220 deg/s.
  const Vec3 w = c.attitude_loop(Mat3::Identity(),
                                 Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()).toRotationMatrix());
  EXPECT_NEAR(w.x(), 220 * kDeg, 1e-12);
  // The attitude set-point's body z is minus the thrust direction; heading yaw_sp = 0.
  const Vec3 thr(0.1, -0.2, -0.6);
  const Mat3 R = c.attitude_setpoint(thr);
  EXPECT_NEAR((R.col(2) + thr.normalized()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((R.transpose() * R - Mat3::Identity()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(R(1, 0), 0.0, 1e-12);  // x_B has no east component: heading 0
}

// Multi-rate with zero-order hold: at 400 Hz ticks the thrust set-point changes only every 4th
// tick and the rate set-point every 2nd.
TEST(Px4MultiRate, SlowLoopsHoldTheirOutputsBetweenRuns) {
  const auto c = make();
  ASSERT_EQ(c.position_divider(), 4);
  ASSERT_EQ(c.attitude_divider(), 2);
  std::vector<double> x(Px4State::kSize), xn(Px4State::kSize);
  Measurement m = at(Vec3::Zero());
  c.initial_state(0.0, m, x);
  const Figure8 traj{Figure8Params{}};
  for (int k = 0; k < 16; ++k) {
    const double t = k / 400.0;
    m.p = Vec3(0.1 * k, 0.0, -0.01 * k);  // keeps every loop's output moving
    m.R = Eigen::AngleAxisd(0.01 * k, Vec3::UnitY()).toRotationMatrix();
    ControlCommand cmd;
    ASSERT_EQ(c.evaluate(t, m, traj.evaluate(t), x, xn, cmd, nullptr), ControllerStatus::kOk);
    const bool thr_changed = xn[Px4State::kThrSp] != x[Px4State::kThrSp];
    const bool rate_changed = xn[Px4State::kRateSp + 1] != x[Px4State::kRateSp + 1];
    EXPECT_EQ(thr_changed, k % 4 == 0) << k;
    EXPECT_EQ(rate_changed, k % 2 == 0) << k;
    x = xn;
  }
}

// Without disturbance, from the paper's start 0.7 m away, the cascade at 400/200/100 Hz follows
// the figure-8 (rotor model with lag and saturation, exact sensors). A cascade of P and PID
// loops has no exact tracking: the error over [20, 40] s comes from the lag of the loops on the
// 12 s period. Sampled only: the law is discrete by construction (its D terms are differences
// over a loop period, its loops are counted in ticks), so a continuous version is not
// meaningful, and the loader rejects controller.mode continuous for it.
TEST(Px4Tracking, Figure8WithoutDisturbanceSampled) {
  Scenario s = px4_scenario();
  s.actuator.model = ActuatorParams::Model::kRotors;
  s.duration = 40.0;
  s.metrics.window_start = 20.0;
  const auto r = simulate(s);
  ASSERT_TRUE(r.ok()) << r.reason;
  RecordProperty("rmse", std::to_string(r.metrics.rmse));
  RecordProperty("max_error", std::to_string(r.metrics.max_error));
  EXPECT_LT(r.metrics.rmse, 0.15);       // measured 0.1280 m
  EXPECT_LT(r.metrics.max_error, 0.21);  // measured 0.1789 m
}

namespace {
/// The largest overshoot [m] past a step target along one axis (0 = north, 2 = down), from
/// hover at [0, 0, -1] to `target`, with anti-windup on or off; `limit` makes the step saturate.
double step_overshoot(const Vec3& target, int axis, bool anti_windup, void (*limit)(Px4Params&)) {
  Scenario s = px4_scenario();
  s.actuator.model = ActuatorParams::Model::kRotors;
  s.trajectory = HoverParams{target};
  s.initial.position = Vec3(0.0, 0.0, -1.0);
  limit(s.controller.px4());
  s.controller.px4().anti_windup = anti_windup;
  s.duration = 20.0;
  s.metrics.window_start = 15.0;
  struct Peak final : SampleSink {
    Vec3 target;
    int axis = 0;
    double top = 0.0;
    void on_sample(const TraceSample& x) override {
      const double dir = target[axis] > 0 ? 1.0 : -1.0;  // the step's direction along the axis
      top = std::max(top, dir * (x.p[axis] - target[axis]));
    }
  } peak;
  peak.target = target;
  peak.axis = axis;
  const auto r = simulate(s, &peak);
  EXPECT_TRUE(r.ok()) << r.reason;
  return peak.top;
}
}  // namespace

// Anti-windup keeps a saturating step bounded; switched off (controller.px4.anti_windup: false)
// the wound-up integrators overshoot beyond the bound, so each case fails without anti-windup.
//  - vertical: a 4 m climb with the collective limited to MPC_THR_MAX 0.6 (saturated for
//    seconds; the vertical integrator is frozen while saturated);
//  - horizontal: a 6 m step with the tilt limited to 10 degrees (the tracking anti-windup feeds
//    the saturation back into the velocity integrator).
TEST(Px4AntiWindup, SaturatingStepsStayBoundedAndFailWithoutAntiWindup) {
  auto climb = [](Px4Params& p) { p.MPC_THR_MAX = 0.6; };
  auto tilt = [](Px4Params& p) { p.MPC_TILTMAX_AIR = 10.0; };
  const double z_with = step_overshoot(Vec3(0, 0, -5), 2, true, climb);
  const double z_without = step_overshoot(Vec3(0, 0, -5), 2, false, climb);
  const double x_with = step_overshoot(Vec3(6, 0, -1), 0, true, tilt);
  const double x_without = step_overshoot(Vec3(6, 0, -1), 0, false, tilt);
  RecordProperty("climb_overshoot_with", std::to_string(z_with));
  RecordProperty("climb_overshoot_without", std::to_string(z_without));
  RecordProperty("xy_overshoot_with", std::to_string(x_with));
  RecordProperty("xy_overshoot_without", std::to_string(x_without));
  EXPECT_LT(z_with, 0.1);     // measured 0.000 m (no overshoot)
  EXPECT_GT(z_without, 0.1);  // measured 0.360 m
  EXPECT_LT(x_with, 1.0);     // measured 0.363 m
  EXPECT_GT(x_without, 1.0);  // measured 3.230 m
}

// The loader rejects a continuous run of a discrete law, naming the key.
TEST(Px4Config, ContinuousModeIsRejected) {
  try {
    default_scenario({"controller.type=px4", "controller.mode=continuous"});
    FAIL() << "expected a config error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.mode"), std::string::npos) << e.what();
  }
}

// Every state the cascade holds is one of its log channels, written as the state after the tick,
// so that eval-controller --trace restores the state at a trace sample (the trace reader maps
// state "vel_prev_x" to column x of /controller/vel_prev). Compared bit for bit at a tick where
// every loop runs and every state moves (tilted, moving, off the reference).
TEST(Px4Log, TheWholeStateIsLogged) {
  const Px4Controller c = make();
  const Measurement m{Vec3(0.3, -0.2, -0.8), Vec3(0.4, 0.1, -0.2),
                      rotation_from_euler_zyx(Vec3(0.1, -0.05, 0.3)), Vec3(0.2, -0.1, 0.05)};
  std::vector<double> x(static_cast<size_t>(c.state_size())), xn(x.size());
  c.initial_state(0.0, at(Vec3::Zero()), x);
  ControlCommand cmd;
  ChannelValues values(c.log_layout());
  values.begin();
  ASSERT_EQ(c.evaluate(0.0, m, hover_at(Vec3(0.0, 0.0, -1.0)), x, xn, cmd, &values),
            ControllerStatus::kOk);
  ASSERT_TRUE(values.complete()) << values.problem();
  const auto log = values.values();
  const auto columns = channel_columns(c.log_channels());
  ASSERT_EQ(columns.size(), log.size());
  const auto names = c.state_names();
  for (size_t i = 0; i < names.size(); ++i) {
    const auto it = std::find(columns.begin(), columns.end(), names[i]);
    ASSERT_NE(it, columns.end()) << names[i] << " is not logged";
    EXPECT_EQ(log[static_cast<size_t>(it - columns.begin())], xn[i]) << names[i];
  }
  // Not a vacuous comparison: the tick moved every state block from its initial value.
  for (const char* n : {"vel_int_x", "vel_dot_x", "rate_dot_x", "rate_int_x", "yaw_torque"}) {
    const size_t i = static_cast<size_t>(std::find(names.begin(), names.end(), n) - names.begin());
    EXPECT_NE(xn[i], x[i]) << n;
  }
}
