// Geometric SE(3) tracking: the exact Omega_c, Omega_c' against finite differences of R_c along
// the closed loop, tracking of the figure-8, and attitude convergence from a large rotation.
#include <gtest/gtest.h>

#include <algorithm>

#include "dobibs/core/closed_loop.hpp"
#include "dobibs/core/controllers/se3_controller.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/sim/simulator.hpp"
#include "dobibs/sim/verify.hpp"
#include "flow_derivative.hpp"

using namespace dobibs;
using dobibs::test_support::flow_derivative;

namespace {

/// The verification scenario (ideal actuators, exact sensors, continuous) without disturbance.
Scenario se3_scenario() {
  Scenario s = verification_scenario();
  s.controller.select(ControllerParams::Type::kSE3);
  s.disturbance.model = NoDisturbance{};
  return s;
}

Se3Terms terms_at(const Se3Controller& c, const Trajectory& traj, double t,
                  const std::vector<double>& y) {
  Se3Terms k;
  EXPECT_TRUE(c.terms(measurement_from_state(y.data()), traj.evaluate(t), k));
  return k;
}

}  // namespace

TEST(Se3Math, UnitVectorDerivativesMatchFiniteDifferences) {
  // a(t) = [1 + t, 2 t^2 - 0.5, sin 3t + 0.2]: compare u', u'' with stencils of u = a/|a|.
  auto a = [](double t) { return Vec3(1 + t, 2 * t * t - 0.5, std::sin(3 * t) + 0.2); };
  auto a1 = [](double t) { return Vec3(1, 4 * t, 3 * std::cos(3 * t)); };
  auto a2 = [](double t) { return Vec3(0, 4, -9 * std::sin(3 * t)); };
  for (double t : {-0.7, 0.0, 0.4, 1.3}) {
    Vec3 u, ud, udd;
    unit_vector_derivatives(a(t), a1(t), a2(t), u, ud, udd);
    const double h = 1e-3;
    auto un = [&](double s) { return Vec3(a(s).normalized()); };
    const double h1 = 1e-4;  // first derivative: truncation ~h1^4 |u^(5)|, round-off ~1e-16/h1
    const Vec3 fd1 =
        (-un(t + 2 * h1) + 8 * un(t + h1) - 8 * un(t - h1) + un(t - 2 * h1)) / (12 * h1);
    const Vec3 fd2 =
        (-un(t + 2 * h) + 16 * un(t + h) - 30 * un(t) + 16 * un(t - h) - un(t - 2 * h)) /
        (12 * h * h);
    EXPECT_NEAR((u - un(t)).norm(), 0.0, 1e-15);
    EXPECT_LT((ud - fd1).norm(), 1e-9) << t;   // truncation ~h^4 u^(5)
    EXPECT_LT((udd - fd2).norm(), 1e-6) << t;  // truncation ~h^4, round-off ~1e-16/h^2
  }
}

// Omega_c = (R_c^T R_c')^v and Omega_c' are the exact derivatives of R_c along the model flow:
// check them against stencils along the closed loop (ideal actuators, no disturbance, so the
// plant is the law's model). With d_f the identity would fail: e_a omits d_f by design.
TEST(Se3Derivatives, OmegaCAndOmegaCDotMatchFiniteDifferencesOfRc) {
  Scenario sc = se3_scenario();
  sc.duration = 6.0;
  sc.output.rate = 2.0;
  StateRecorder rec;
  ASSERT_TRUE(simulate(sc, &rec).ok());
  const Plant plant(sc.vehicle, sc.actuator, sc.disturbance);
  const auto ctrl = make_se3_controller(sc.controller, sc.vehicle);
  const auto& c = dynamic_cast<const Se3Controller&>(*ctrl);
  const auto traj = make_trajectory(sc.trajectory);
  const ClosedLoop loop{plant, c, *traj, Vec3::Zero()};
  int checked = 0;
  for (size_t n = 1; n < rec.t.size(); ++n) {
    const double t = rec.t[n];
    bool near_break = false;
    for (double b : traj->breakpoints()) near_break = near_break || std::abs(t - b) < 1e-2;
    if (near_break) continue;  // p_d'' jumps at the end of the period ramp
    const auto& y = rec.y[n];
    std::vector<double> f(y.size());
    loop.derivative(t, y, f);
    const Se3Terms k = terms_at(c, *traj, t, y);
    const Mat3 Rc_dot_fd = flow_derivative(
        [&](double ts, const std::vector<double>& ys) {
          return Mat3(terms_at(c, *traj, ts, ys).R_c);
        },
        t, y, f, 1e-4);
    const Vec3 Wc_fd = vee(k.R_c.transpose() * Rc_dot_fd);
    const Vec3 Wc_dot_fd = flow_derivative(
        [&](double ts, const std::vector<double>& ys) {
          return Vec3(terms_at(c, *traj, ts, ys).Omega_c);
        },
        t, y, f, 1e-4);
    EXPECT_LT((Wc_fd - k.Omega_c).norm(), 1e-8 * std::max(1.0, k.Omega_c.norm())) << "t = " << t;
    EXPECT_LT((Wc_dot_fd - k.Omega_c_dot).norm(), 1e-7 * std::max(1.0, k.Omega_c_dot.norm()))
        << "t = " << t;
    // The peers' shortcut Omega_c = [0, 0, psi_d'] = 0 is measurably wrong here.
    EXPECT_GT(k.Omega_c.norm(), 1e-3) << "t = " << t;
    ++checked;
  }
  EXPECT_GE(checked, 8);
}

// Without disturbance the error dynamics are exponentially stable (Lee et al., Prop. 3): from
// the paper's start 0.7 m away the figure-8 error over [20, 30] s falls below bounds set with a
// margin over the measured values (continuous; sampled at 250 Hz with zero-order hold).
TEST(Se3Tracking, Figure8WithoutDisturbanceContinuousAndSampled) {
  for (auto mode : {ControllerParams::Mode::kContinuous, ControllerParams::Mode::kSampled}) {
    Scenario s = se3_scenario();
    s.controller.mode = mode;
    s.duration = 30.0;
    s.metrics.window_start = 20.0;
    s.integrator.rtol = 1e-10;
    s.integrator.atol = 1e-10;
    const auto r = simulate(s);
    ASSERT_TRUE(r.ok()) << r.reason;
    const bool cont = mode == ControllerParams::Mode::kContinuous;
    // Measured: continuous 1.5e-13 m (integration accuracy), sampled 4.9e-6 m (the 4 ms hold).
    EXPECT_LT(r.metrics.max_error, cont ? 1e-9 : 2e-5) << (cont ? "continuous" : "sampled");
  }
}

// Lee's almost-global attitude claim: from a 170 degree initial roll (Psi(0) = 1 - cos 170deg
// = 1.98 < 2) the attitude error converges and the vehicle recovers the hover point.
TEST(Se3Tracking, ConvergesFrom170DegreeInitialRotation) {
  Scenario s = se3_scenario();
  s.trajectory = HoverParams{Vec3(0.0, 0.0, -1.0)};
  s.initial.position = Vec3(0.0, 0.0, -1.0);
  s.initial.euler = Vec3(170.0 * M_PI / 180.0, 0.0, 0.0);
  s.limits.max_tilt = M_PI;  // the attitude passes through large tilts by design
  s.limits.ground_z.reset();
  s.duration = 15.0;
  s.metrics.window_start = 10.0;
  // Lee's law as written (the claim is about it): no collective floor, (f, M) delivered exactly.
  auto& law = std::get<Se3Params>(s.controller.law);
  law.min_collective = 0.0;
  law.allocation = Se3Params::Allocation::kPlant;
  struct Psi final : SampleSink {
    Se3Controller c{Se3Params{}, RigidBodyModel{}, 0.165};
    Hover ref{HoverParams{Vec3(0.0, 0.0, -1.0)}};
    std::vector<std::pair<double, double>> psi;  // (t, 1/2 tr(I - R_c^T R))
    void on_sample(const TraceSample& x) override {
      Se3Terms k;
      const Measurement m{x.p, x.v, rotation_from_quat(x.q.data()), x.omega};
      if (c.terms(m, ref.evaluate(x.t), k))
        psi.emplace_back(x.t, 0.5 * (Mat3::Identity() - k.R_c.transpose() * m.R).trace());
    }
  } sink;
  const auto r = simulate(s, &sink);
  ASSERT_TRUE(r.ok()) << r.reason;
  ASSERT_FALSE(sink.psi.empty());
  EXPECT_GT(sink.psi.front().second, 1.9);  // it really starts almost upside down
  for (const auto& [t, psi] : sink.psi)
    if (t >= 5.0) {
      EXPECT_LT(psi, 1e-4) << "t = " << t;
    }
  EXPECT_LT(r.metrics.max_error, 1e-3);  // back at the hover point over [10, 15] s
}

namespace {

/// The default scenario (rotor plant, the paper's clipping allocation, sensors, sampled at
/// 250 Hz) flown by SE(3) to hover at (0, 0, -1) from a roll of `roll_deg`, without wind.
Scenario se3_on_rotors(double roll_deg) {
  Scenario s = default_scenario({"controller.type=se3"});
  s.trajectory = HoverParams{Vec3(0.0, 0.0, -1.0)};
  s.initial.position = Vec3(0.0, 0.0, -1.0);
  s.initial.euler = Vec3(roll_deg * M_PI / 180.0, 0.0, 0.0);
  s.wind.select(WindParams::Model::kNone);
  s.limits.max_tilt = M_PI;
  s.limits.ground_z.reset();  // the recovery costs height; the attitude is what is checked
  s.limits.max_position_error = 1e3;
  s.duration = 10.0;
  s.metrics.window_start = 8.0;
  s.metrics.window_end = 10.0;
  return s;
}

/// Tilt of b3 from n3 [rad] at each sample, and when it last exceeded 10 deg.
struct TiltSink final : SampleSink {
  std::vector<std::pair<double, double>> tilt;
  double last_above_10deg = 0.0;
  bool wants_controller_log() const override { return false; }
  void on_sample(const TraceSample& x) override {
    const double c = rotation_from_quat(x.q.data())(2, 2);
    const double a = std::acos(std::clamp(c, -1.0, 1.0));
    tilt.emplace_back(x.t, a);
    if (a > 10.0 * M_PI / 180.0) last_above_10deg = x.t;
  }
};

}  // namespace

// Past 90 deg from b3c Lee's f = -A . R e3 is negative: rotors that cannot push give no torque
// and the vehicle stays inverted. With the collective floor and the law's own thrust-priority
// allocation (the defaults) SE(3) turns upright from 75, 120 and 170 deg on the rotor plant of
// the default scenario and holds the hover point; Lee's law as written (no floor, the plant's
// clipping) does not.
TEST(Se3Recovery, UprightFromLargeTiltsOnTheRotorPlant) {
  for (double deg : {75.0, 120.0, 170.0}) {
    TiltSink sink;
    const auto r = simulate(se3_on_rotors(deg), &sink);
    ASSERT_TRUE(r.ok()) << deg << ": " << r.reason;
    EXPECT_GT(sink.tilt.front().second, (deg - 1.0) * M_PI / 180.0);
    // Measured: upright (tilt < 10 deg for good) after 1.57 / 2.73 / 4.92 s (it turns over
    // within ~0.8 s, then overshoots while it climbs back the height it lost).
    EXPECT_LT(sink.last_above_10deg, 6.0) << deg;
    EXPECT_LT(r.metrics.max_error, 0.05) << deg;  // back at the hover point over [8, 10] s
  }
  for (double deg : {120.0, 170.0}) {
    Scenario s = se3_on_rotors(deg);
    auto& p = std::get<Se3Params>(s.controller.law);
    p.min_collective = 0.0;
    p.allocation = Se3Params::Allocation::kPlant;
    TiltSink sink;
    simulate(s, &sink);
    EXPECT_GT(sink.last_above_10deg, 9.0) << deg << ": Lee's law as written stays tilted";
  }
}

// The floor: inverted (roll 180 deg) at the hover point, -A . R e3 = -m g < 0 is raised to
// min_collective and held (f' = 0); upright it is Lee's f. With min_collective 0 Lee's f is
// returned unchanged.
TEST(Se3Recovery, CollectiveFloorHoldsTheThrustAndItsDerivative) {
  const RigidBodyModel model;
  const Hover hover{HoverParams{Vec3(0.0, 0.0, -1.0)}};
  const Measurement inverted{Vec3(0.0, 0.0, -1.0), Vec3::Zero(),
                             rotation_from_euler_zyx(Vec3(M_PI - 1e-3, 0.0, 0.0)),
                             Vec3(0.3, 0.0, 0.0)};
  Se3Params p;
  Se3Terms k;
  ASSERT_TRUE(Se3Controller(p, model, 0.165).terms(inverted, hover.evaluate(0.0), k));
  EXPECT_TRUE(k.floored);
  EXPECT_EQ(k.f, p.min_collective);
  EXPECT_EQ(k.f_dot, 0.0);
  p.min_collective = 0.0;
  ASSERT_TRUE(Se3Controller(p, model, 0.165).terms(inverted, hover.evaluate(0.0), k));
  EXPECT_FALSE(k.floored);
  EXPECT_NEAR(k.f, -model.m * model.g * std::cos(1e-3), 1e-9);
  const Measurement upright{Vec3(0.0, 0.0, -1.0), Vec3::Zero(), Mat3::Identity(), Vec3::Zero()};
  ASSERT_TRUE(Se3Controller(Se3Params{}, model, 0.165).terms(upright, hover.evaluate(0.0), k));
  EXPECT_FALSE(k.floored);
  EXPECT_NEAR(k.f, model.m * model.g, 1e-12);
}

// The law's own allocation: a wrench its rotors can make is commanded exactly; one they
// cannot keeps the collective and scales roll/pitch to fit (yaw dropped), so the plant's
// clipping has nothing left to clip. allocation: plant passes Lee's (f, M) through.
TEST(Se3Recovery, OwnAllocationCommandsADeliverableWrench) {
  const RigidBodyModel model;
  const Hover hover{HoverParams{Vec3(0.0, 0.0, -1.0)}};
  const Measurement tilted{Vec3(0.0, 0.0, -1.0), Vec3::Zero(),
                           rotation_from_euler_zyx(Vec3(2.5, 0.0, 0.0)), Vec3::Zero()};
  Se3Params p;
  const Se3Controller own(p, model, 0.165);
  p.allocation = Se3Params::Allocation::kPlant;
  const Se3Controller plant_alloc(p, model, 0.165);
  ControlCommand a, b;
  std::vector<double> none;
  ASSERT_EQ(own.evaluate(0.0, tilted, hover.evaluate(0.0), none, none, a, nullptr),
            ControllerStatus::kOk);
  ASSERT_EQ(plant_alloc.evaluate(0.0, tilted, hover.evaluate(0.0), none, none, b, nullptr),
            ControllerStatus::kOk);
  EXPECT_EQ(b.thrust, Se3Params{}.min_collective);  // floored at 143 deg from upright
  EXPECT_NEAR(a.thrust, b.thrust, 1e-12);           // the collective is kept
  EXPECT_LT(a.torque.x() / b.torque.x(), 1.0);      // roll scaled to fit ...
  EXPECT_GT(a.torque.x() / b.torque.x(), 0.0);      // ... in the demanded direction
  const Vec4 f = Mixer(0.165, 0.05 / 7.75).allocate(a.thrust, a.torque);
  EXPECT_GE(f.minCoeff(), -1e-12);
  EXPECT_LE(f.maxCoeff(), 7.75 + 1e-12);
  // Upright at hover the wrench fits: commanded exactly.
  const Measurement upright{Vec3(0.0, 0.0, -1.0), Vec3::Zero(), Mat3::Identity(), Vec3::Zero()};
  own.evaluate(0.0, upright, hover.evaluate(0.0), none, none, a, nullptr);
  plant_alloc.evaluate(0.0, upright, hover.evaluate(0.0), none, none, b, nullptr);
  EXPECT_NEAR(a.thrust, b.thrust, 1e-12);
  EXPECT_NEAR((a.torque - b.torque).norm(), 0.0, 1e-12);
}

// `controller.type: se3` flies the default scenario (the paper's figure-8 under its wind, the
// rotor plant with the paper's clipping allocation): with the law's own allocation it tracks;
// with the plant's clipping alone (Lee's law as written) it hit the ground at 1.3 s.
TEST(Se3Recovery, FliesTheDefaultScenario) {
  const auto r = simulate(default_scenario({"controller.type=se3", "duration=30"}));
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_LT(r.metrics.rmse, 0.5);  // measured: 0.00 m over [20, 30] s
}
