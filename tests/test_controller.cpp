// The backstepping family: hand-derived derivatives against finite differences along the
// closed loop, the errata's constants, and one contract suite that every controller from the
// factory must pass.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "dobibs/core/closed_loop.hpp"
#include "dobibs/core/dobibs_controller.hpp"
#include "dobibs/core/random.hpp"
#include "dobibs/sim/simulator.hpp"
#include "dobibs/sim/verify.hpp"
#include "flow_derivative.hpp"

using namespace dobibs;
using dobibs::test_support::flow_derivative;

namespace {

const ControllerParams::Type kAllTypes[] = {
    ControllerParams::Type::kBS, ControllerParams::Type::kDobBS, ControllerParams::Type::kIBS,
    ControllerParams::Type::kDobIBS};

/// A few states along a continuous closed loop of the verification scenario (constant d_f).
StateRecorder closed_loop_states(ControllerParams::Type type, Scenario& sc) {
  sc = verification_scenario();
  sc.controller.select(type);
  sc.duration = 3.0;
  sc.output.rate = 2.0;
  sc.metrics.window_start = 0.0;
  StateRecorder rec;
  const auto r = simulate(sc, &rec);
  EXPECT_TRUE(r.ok()) << r.reason;
  return rec;
}

BacksteppingLog log_at(const Controller& cc, const Trajectory& traj, double t,
                       const std::vector<double>& y, int np) {
  const auto& c = dynamic_cast<const DobibsController&>(cc);
  ControlCommand cmd;
  BacksteppingLog log;
  std::vector<double> xd(c.state_size());
  c.evaluate_terms(measurement_from_state(y.data()), traj.evaluate(t),
                   std::span<const double>(y.data() + np, c.state_size()), xd, cmd, &log);
  return log;
}

}  // namespace

TEST(DobibsConstants, MatchTheErrataTable) {
  // Errata, "Corrected constants": c4, c_beta, k for k_i = 4, k_df = 0.5, m = 1.6 kg.
  const struct {
    bool i, o;
    double c4, cb, k;
  } rows[] = {{false, false, 8, 16.390625, 49.390625},
              {false, true, 8.5, 20.390625, 55.390625},
              {true, false, 12, 49.390625, 98.390625},
              {true, true, 12.5, 55.390625, 106.390625}};
  for (const auto& r : rows) {
    DobibsController c(r.i, r.o, BacksteppingGains{}, DobibsModel{}, YawParams{},
                       ControllerClamps{}, 15.696, 1e-3);
    EXPECT_DOUBLE_EQ(c.c4(), r.c4) << c.name();
    EXPECT_DOUBLE_EQ(c.c_beta(), r.cb) << c.name();
    EXPECT_DOUBLE_EQ(c.k_const(), r.k) << c.name();
  }
}

// alpha3' along the true closed loop (true d_f, d^' = k_df d~) equals beta + c4 d~ (errata 1, 4).
TEST(DobibsDerivatives, Alpha3DotMatchesFiniteDifferenceWithTrueDisturbance) {
  for (auto type : kAllTypes) {
    Scenario sc;
    const auto rec = closed_loop_states(type, sc);
    const Plant plant(sc.vehicle, sc.actuator, sc.disturbance);
    const auto ctrl = make_controller(sc.controller, sc.vehicle);
    const auto& dob = dynamic_cast<const DobibsController&>(*ctrl);
    const auto traj = make_trajectory(sc.trajectory);
    const ClosedLoop loop{plant, *ctrl, *traj, Vec3::Zero()};
    const int np = plant.layout().size();
    for (size_t n = 1; n < rec.t.size(); ++n) {
      const double t = rec.t[n];
      const auto& y = rec.y[n];
      std::vector<double> f(y.size());
      loop.derivative(t, y, f);
      const auto log = log_at(*ctrl, *traj, t, y, np);
      const Vec3 d_tilde = std::get<ConstantForce>(sc.disturbance.model).force - log.d_hat;
      const Vec3 fd = flow_derivative(
          [&](double ts, const std::vector<double>& ys) {
            return log_at(*ctrl, *traj, ts, ys, np).alpha[2];
          },
          t, y, f, 1e-4);
      const Vec3 expected = log.beta + dob.c4() * d_tilde;
      // 4th-order stencil, h = 1e-4: truncation ~h^4 |alpha3^(5)| and round-off ~1e-16 |alpha3|/h.
      EXPECT_LT((fd - expected).norm(), 1e-7 * std::max(1.0, expected.norm()))
          << dob.name() << " t = " << t;
      // The printed alpha3' (erratum 1: -m p_d'' in place of -m p_d''') does not fit: sanity that
      // the check can fail, using the wrong c4 from the printed B row 4 (no k3).
      const Vec3 wrong = log.beta + (dob.c4() - sc.controller.backstepping().gains.k3) * d_tilde;
      EXPECT_GT((fd - wrong).norm(), 1e-3) << dob.name();
    }
  }
}

/// The "hat" vector field: the model with d_f replaced by the current d^ and d^ held constant.
std::vector<double> hat_field(const DobibsController& c, const Trajectory& traj, double t,
                              const std::vector<double>& y, const Vec3& d_hat_held, int np) {
  std::vector<double> f(y.size(), 0.0);
  ControlCommand cmd;
  BacksteppingLog log;
  std::vector<double> xd(c.state_size());
  const Measurement m = measurement_from_state(y.data());
  c.evaluate_terms(m, traj.evaluate(t), std::span<const double>(y.data() + np, c.state_size()), xd,
                   cmd, &log);
  const double mass = c.model().m, g = c.model().g;
  VehicleParams v;
  v.mass = mass;
  v.gravity = g;
  v.inertia = c.model().J;
  ActuatorParams a;
  a.model = ActuatorParams::Model::kIdeal;
  DisturbanceParams d;
  d.model = ConstantForce{d_hat_held};
  const Plant model(v, a, d);
  model.derivative(std::span<const double>(y.data(), np), {cmd.thrust, cmd.torque}, Vec3::Zero(),
                   std::span<double>(f.data(), np));
  for (int i = 0; i < c.state_size(); ++i) f[np + i] = xd[i];
  if (c.observer()) {
    // d^ = z + k_df m v held: z' = -k_df m v'.
    for (int i = 0; i < 3; ++i)
      f[np + c.z_offset() + i] = -c.gains().k_df * mass * f[PlantLayout::kV + i];
  }
  return f;
}

TEST(DobibsDerivatives, BetaDotHatAndAlpha4DotHatMatchFiniteDifferencesWithDhatHeld) {
  for (auto type : kAllTypes) {
    Scenario sc;
    const auto rec = closed_loop_states(type, sc);
    const auto ctrl = make_controller(sc.controller, sc.vehicle);
    const auto& dob = dynamic_cast<const DobibsController&>(*ctrl);
    const auto traj = make_trajectory(sc.trajectory);
    const int np = PlantLayout{false}.size();
    for (size_t n = 1; n < rec.t.size(); ++n) {
      const double t = rec.t[n];
      const auto& y = rec.y[n];
      const auto log = log_at(*ctrl, *traj, t, y, np);
      const auto f = hat_field(dob, *traj, t, y, log.d_hat, np);
      const Vec3 fd_beta = flow_derivative(
          [&](double ts, const std::vector<double>& ys) {
            return log_at(*ctrl, *traj, ts, ys, np).beta;
          },
          t, y, f, 1e-4);
      const Vec3 fd_alpha4 = flow_derivative(
          [&](double ts, const std::vector<double>& ys) {
            return log_at(*ctrl, *traj, ts, ys, np).alpha[3];
          },
          t, y, f, 1e-4);
      // d^ is held only to first order along the straight line y + s f (z' = -k_df m v' keeps
      // d^ constant exactly, as d^ is linear in z and v), so the stencil's error is truncation
      // and round-off only.
      EXPECT_LT((fd_beta - log.beta_dot_hat).norm(), 1e-6 * std::max(1.0, log.beta_dot_hat.norm()))
          << dob.name() << " t = " << t;
      EXPECT_LT((fd_alpha4 - log.alpha4_dot_hat).norm(),
                1e-6 * std::max(1.0, log.alpha4_dot_hat.norm()))
          << dob.name() << " t = " << t;
    }
  }
}

TEST(DobibsGuard, NonPositiveThrustIsReportedNotDividedBy) {
  for (auto type : kAllTypes) {
    ControllerParams p;
    p.select(type);
    const auto c = make_controller(p, VehicleParams{});
    Measurement m{Vec3(0, 0, -1), Vec3::Zero(), Mat3::Identity(), Vec3::Zero()};
    std::vector<double> x(c->state_size()), xd(c->state_size()), g(c->guards().size());
    x.back() = -1.0;
    ControlCommand cmd;
    EXPECT_EQ(c->evaluate(0.0, m, Hover(HoverParams{}).evaluate(0.0), x, xd, cmd, nullptr),
              ControllerStatus::kGuardViolated);
    EXPECT_TRUE(cmd.torque.allFinite());
    ASSERT_EQ(g.size(), 1u);
    c->guard_values(x, g);
    EXPECT_DOUBLE_EQ(g[0], -1.0 - p.backstepping().min_thrust);
    EXPECT_EQ(c->state_names().back(), "u");
    const bool integral =
        type == ControllerParams::Type::kIBS || type == ControllerParams::Type::kDobIBS;
    const bool observer =
        type == ControllerParams::Type::kDobBS || type == ControllerParams::Type::kDobIBS;
    EXPECT_EQ(c->state_size(), 1 + 3 * integral + 3 * observer);
  }
}

TEST(DobibsYaw, RegulationLeavesTheTranslationalLawUnchanged) {
  // omega3' does not enter (9): thrust, u' and omega1', omega2' are identical with and without.
  ControllerParams p;
  const auto a = make_controller(p, VehicleParams{});
  p.backstepping().yaw.law = YawParams::Law::kRegulate;
  const auto b = make_controller(p, VehicleParams{});
  Measurement m{Vec3(0.3, -0.2, -1.1), Vec3(0.1, 0.2, 0.0),
                rotation_from_euler_zyx(Vec3(0.1, -0.05, 0.4)), Vec3(0.1, 0.0, 0.3)};
  std::vector<double> x = {0.1, 0.0, -0.1, 0.5, -0.2, 0.1, 15.0}, xa(7), xb(7);
  ControlCommand ca, cb;
  BacksteppingLog la, lb;
  const auto ref = Figure8(Figure8Params{}).evaluate(2.0);
  dynamic_cast<const DobibsController&>(*a).evaluate_terms(m, ref, x, xa, ca, &la);
  dynamic_cast<const DobibsController&>(*b).evaluate_terms(m, ref, x, xb, cb, &lb);
  EXPECT_EQ(xa, xb);
  EXPECT_EQ(la.omega_dot.x(), lb.omega_dot.x());
  EXPECT_EQ(la.omega_dot.y(), lb.omega_dot.y());
  EXPECT_EQ(la.omega_dot.z(), 0.0);
  EXPECT_NEAR(lb.omega_dot.z(), -1.5 * 0.4 - 2.3 * 0.3, 1e-12);
}
