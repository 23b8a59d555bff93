// The plant (paper eq. (1)) with its actuator and disturbance models, checked against closed-form
// solutions through a fixed-step classical RK4 integrator written here over Plant::derivative
// (independent of CVODE), and the simulator's CVODE run against that RK4 on a held-command replay.
//
// Tolerances. RK4 is exact (up to round-off) when the solution is a polynomial of degree <= 4,
// so such cases are checked at round-off level: a few hundred steps of O(eps |x|) each give
// < 1e-13 for |x| ~ 10, and 1e-12 is used. Otherwise the global RK4 error is ~ T h^4 |x^(5)|;
// each test states its bound next to the assertion.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "dobibs/core/plant.hpp"
#include "dobibs/core/trace.hpp"
#include "dobibs/sim/simulator.hpp"
#include "plant_test_support.hpp"

using namespace dobibs;

namespace {

using State = std::vector<double>;

using test_support::Rk4;

ActuatorParams ideal_actuators() {
  ActuatorParams a;
  a.model = ActuatorParams::Model::kIdeal;
  return a;
}
ActuatorParams rotor_actuators() {
  ActuatorParams a;
  a.model = ActuatorParams::Model::kRotors;
  return a;
}
DisturbanceParams no_disturbance() {
  DisturbanceParams d;
  d.model = NoDisturbance{};
  return d;
}

State make(const Plant& plant, const Vec3& p, const Vec3& v, const Mat3& R, const Vec3& omega,
           const ActuatorInput& in = {}) {
  State x(static_cast<size_t>(plant.layout().size()), 0.0);
  plant.make_state(p, v, R, omega, in, x);
  return x;
}

Vec3 pos(const State& x) { return Eigen::Map<const Vec3>(x.data() + PlantLayout::kP); }
Vec3 vel(const State& x) { return Eigen::Map<const Vec3>(x.data() + PlantLayout::kV); }
Vec4 quat(const State& x) { return Eigen::Map<const Vec4>(x.data() + PlantLayout::kQ); }
Vec3 rate(const State& x) { return Eigen::Map<const Vec3>(x.data() + PlantLayout::kW); }
Vec4 rotors(const State& x) { return Eigen::Map<const Vec4>(x.data() + PlantLayout::kF); }
Mat3 rot(const State& x) { return rotation_from_quat(x.data() + PlantLayout::kQ); }

/// Hamilton product of [w x y z] quaternions.
Vec4 qmul(const Vec4& a, const Vec4& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
          a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
          a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// 1. Free fall.

TEST(Plant, FreeFallIsExactForRk4) {
  // Thrust 0, no disturbance: v' = g n3, so v is linear and p quadratic in t; RK4 reproduces
  // polynomials of degree <= 4 exactly, leaving only round-off (100 steps, |p| ~ 10 -> < 1e-13).
  for (const auto& act : {ideal_actuators(), rotor_actuators()}) {
    const VehicleParams veh;
    const Plant plant(veh, act, no_disturbance());
    const Vec3 p0(0.3, -0.2, -5.0), v0(1.0, -2.0, -3.0);
    // A tilted, spinning vehicle: with zero thrust its attitude must not affect translation.
    State x =
        make(plant, p0, v0, rotation_from_euler_zyx(Vec3(0.3, -0.2, 1.0)), Vec3(0.5, -0.4, 0.2));
    Rk4 rk(plant);
    const double h = 0.01;
    for (int k = 1; k <= 100; ++k) {
      rk.step(x, ActuatorInput{}, Vec3(3.0, 4.0, 5.0), h);  // wind irrelevant without drag
      const double t = k * h;
      const Vec3 v_exact = v0 + veh.gravity * t * kN3;
      const Vec3 p_exact = p0 + v0 * t + 0.5 * veh.gravity * t * t * kN3;
      ASSERT_LT((vel(x) - v_exact).norm(), 1e-12) << "t = " << t;
      ASSERT_LT((pos(x) - p_exact).norm(), 1e-12) << "t = " << t;
    }
    if (plant.layout().rotors) {
      EXPECT_EQ(rotors(x), Vec4::Zero());  // f' = (0 - 0) / tau_m
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 2. Hover equilibrium.

TEST(Plant, HoverIsAnEquilibriumWithIdealActuators) {
  // T = m g, tau = 0, level (any yaw), at rest: x' = 0. The only non-zero terms cancel as
  // g - (m g)/m, one rounding of each -> |v'| <= 2 ulp(g) ~ 4e-15 < 1e-14.
  const VehicleParams veh;
  const Plant plant(veh, ideal_actuators(), no_disturbance());
  for (double yaw : {0.0, 0.7, -2.5}) {
    const State x = make(plant, Vec3(1, 2, -3), Vec3::Zero(),
                         rotation_from_euler_zyx(Vec3(0, 0, yaw)), Vec3::Zero());
    State dx(x.size(), 1.0);
    plant.derivative(x, ActuatorInput{veh.mass * veh.gravity, Vec3::Zero()}, Vec3::Zero(), dx);
    for (size_t i = 0; i < dx.size(); ++i) EXPECT_NEAR(dx[i], 0.0, 1e-14) << "component " << i;
  }
}

TEST(Plant, HoverIsAnEquilibriumWithRotors) {
  // Rotors at m g / 4 each and command (m g, 0): the rotor lag is at rest and the wrench is
  // (m g, 0). make_state puts the rotors at the allocated command, so f' = (f_cmd - f)/tau_m
  // is exactly 0; the wrench M M^-1 (m g, 0) carries round-off ~ cond(M) eps |f| ~ 1e-13 N in
  // T and ~ eps L |f| in tau, so |v'| ~ 1e-13/m and |omega'| ~ 1e-16/J: bound 1e-12.
  const VehicleParams veh;
  const Plant plant(veh, rotor_actuators(), no_disturbance());
  const ActuatorInput hover{veh.mass * veh.gravity, Vec3::Zero()};
  const State x = make(plant, Vec3(0, 0, -1), Vec3::Zero(), Mat3::Identity(), Vec3::Zero(), hover);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(rotors(x)[i], veh.mass * veh.gravity / 4.0, 1e-14);
  State dx(x.size(), 1.0);
  PlantOutputs out;
  plant.derivative(x, hover, Vec3::Zero(), dx, &out);
  for (size_t i = 0; i < dx.size(); ++i) EXPECT_NEAR(dx[i], 0.0, 1e-12) << "component " << i;
  for (int i = 0; i < 4; ++i) EXPECT_EQ(dx[PlantLayout::kF + i], 0.0);
  EXPECT_NEAR(out.thrust, veh.mass * veh.gravity, 1e-12);
  EXPECT_LT(out.torque.norm(), 1e-14);

  // Literal m g / 4 rotor states (not via make_state): still at rest to round-off.
  State y = x;
  for (int i = 0; i < 4; ++i) y[PlantLayout::kF + i] = veh.mass * veh.gravity / 4.0;
  plant.derivative(y, hover, Vec3::Zero(), dx);
  // f_cmd differs from m g/4 by round-off of M^-1 (~1e-15 N); divided by tau_m = 5e-3 -> 1e-12.
  for (size_t i = 0; i < dx.size(); ++i) EXPECT_NEAR(dx[i], 0.0, 1e-11) << "component " << i;
}

// ---------------------------------------------------------------------------------------------
// NED sign conventions: roll right -> accelerate right, pitch up -> accelerate backwards.

TEST(Plant, TiltedThrustAcceleratesTowardsTheTilt) {
  // With T = m g / cos(angle) the vertical components cancel and the horizontal acceleration
  // is g tan(angle): exact formulas, round-off only (1e-13).
  const VehicleParams veh;
  const Plant plant(veh, ideal_actuators(), no_disturbance());
  const double a = 0.2, g = veh.gravity;
  const ActuatorInput in{veh.mass * g / std::cos(a), Vec3::Zero()};
  State dx(13);
  // Roll a > 0 (right side down): v' = [0, g tan a, 0] (towards +n2 = east/right).
  plant.derivative(
      make(plant, Vec3::Zero(), Vec3::Zero(), rotation_from_euler_zyx(Vec3(a, 0, 0)), Vec3::Zero()),
      in, Vec3::Zero(), dx);
  EXPECT_LT((Eigen::Map<Vec3>(dx.data() + PlantLayout::kV) - Vec3(0, g * std::tan(a), 0)).norm(),
            1e-13);
  // Pitch a > 0 (nose up): v' = [-g tan a, 0, 0] (backwards).
  plant.derivative(
      make(plant, Vec3::Zero(), Vec3::Zero(), rotation_from_euler_zyx(Vec3(0, a, 0)), Vec3::Zero()),
      in, Vec3::Zero(), dx);
  EXPECT_LT((Eigen::Map<Vec3>(dx.data() + PlantLayout::kV) - Vec3(-g * std::tan(a), 0, 0)).norm(),
            1e-13);
}

// ---------------------------------------------------------------------------------------------
// 3. Constant torque from rest about each principal axis.

TEST(Plant, ConstantTorqueAboutPrincipalAxisFromRest) {
  // omega = (tau_i / J_i) t e_i (omega x J omega = 0 exactly for a single non-zero component,
  // so omega is linear in t: RK4 exact to round-off, 2000 steps -> < 1e-12). The attitude is a
  // rotation about e_i by theta = alpha t^2 / 2, q = [cos(theta/2), sin(theta/2) e_i]. RK4
  // global error ~ T h^4 max|q^(5)|; with alpha <= 0.5 rad/s^2, t <= 2 s, |omega| <= 1 rad/s,
  // |q^(5)| = O(1), so h = 1e-3 gives ~1e-12; bound 1e-9 (a wrong J component, a missing 1/2 or
  // a sign error gives >= 1e-2).
  VehicleParams veh;
  veh.inertia = Vec3(0.02, 0.03, 0.05);  // distinct, so a wrong component would show
  const Plant plant(veh, ideal_actuators(), no_disturbance());
  const Vec3 tau_mag(0.01, 0.012, -0.02);
  for (int axis = 0; axis < 3; ++axis) {
    Vec3 tau = Vec3::Zero();
    tau[axis] = tau_mag[axis];
    const double alpha = tau[axis] / veh.inertia[axis];
    State x = make(plant, Vec3::Zero(), Vec3::Zero(), Mat3::Identity(), Vec3::Zero());
    Rk4 rk(plant);
    const double h = 1e-3;
    for (int k = 1; k <= 2000; ++k) {
      rk.step(x, ActuatorInput{0.0, tau}, Vec3::Zero(), h);
      if (k % 250 != 0) continue;
      const double t = k * h;
      Vec3 w_exact = Vec3::Zero();
      w_exact[axis] = alpha * t;
      ASSERT_LT((rate(x) - w_exact).norm(), 1e-12) << "axis " << axis << " t " << t;
      const double theta = 0.5 * alpha * t * t;
      Vec4 q_exact(std::cos(theta / 2), 0, 0, 0);
      q_exact[1 + axis] = std::sin(theta / 2);
      ASSERT_LT((quat(x) - q_exact).norm(), 1e-9) << "axis " << axis << " t " << t;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 4. Torque-free rigid body.

namespace {

struct TumbleResult {
  double energy_rel_err = 0, momentum_rel_err = 0, norm_err = 0;
};

TumbleResult tumble(const Vec3& J, const Vec3& w0, double T, double h,
                    std::vector<Vec3>* omega_hist = nullptr, int every = 0) {
  VehicleParams veh;
  veh.inertia = J;
  const Plant plant(veh, ideal_actuators(), no_disturbance());
  State x =
      make(plant, Vec3::Zero(), Vec3::Zero(), rotation_from_euler_zyx(Vec3(0.1, 0.2, 0.3)), w0);
  auto energy = [&](const State& s) { return 0.5 * rate(s).dot(J.cwiseProduct(rate(s))); };
  auto momentum = [&](const State& s) -> Vec3 { return rot(s) * J.cwiseProduct(rate(s)); };
  const double E0 = energy(x);
  const Vec3 L0 = momentum(x);
  Rk4 rk(plant);
  TumbleResult r;
  const long n = std::lround(T / h);
  for (long k = 1; k <= n; ++k) {
    rk.step(x, ActuatorInput{}, Vec3::Zero(), h);
    if (omega_hist && k % every == 0) omega_hist->push_back(rate(x));
    if (k % 100 != 0 && k != n) continue;
    r.energy_rel_err = std::max(r.energy_rel_err, std::abs(energy(x) - E0) / E0);
    r.momentum_rel_err = std::max(r.momentum_rel_err, (momentum(x) - L0).norm() / L0.norm());
    r.norm_err = std::max(r.norm_err, std::abs(quat(x).norm() - 1.0));
  }
  return r;
}

}  // namespace

TEST(Plant, TorqueFreeTumblingConservesEnergyAndWorldMomentum) {
  // RK4 with h = 1e-4 and |omega| ~ 3.7 rad/s: local error ~ (|omega| h)^5 / 120 ~ 6e-21,
  // global over 1e5 steps ~ 1e-15 plus round-off ~ sqrt(1e5) eps ~ 1e-13. The asserted 1e-9
  // is the brief's bound; the gyroscopic term with a wrong sign or a J in the wrong place
  // breaks conservation at O(1).
  const Vec3 w0(1.0, 2.0, 3.0);
  for (const Vec3& J : {Vec3(0.03, 0.03, 0.05), Vec3(0.02, 0.03, 0.05)}) {
    const auto r = tumble(J, w0, 10.0, 1e-4);
    EXPECT_LT(r.energy_rel_err, 1e-9) << "J = " << J.transpose();
    EXPECT_LT(r.momentum_rel_err, 1e-9) << "J = " << J.transpose();
    EXPECT_LT(r.norm_err, 1e-9) << "J = " << J.transpose();
  }
}

TEST(Plant, AxisymmetricBodyPrecessesAtTheAnalyticRate) {
  // J1 = J2: omega3 constant and (omega1 + i omega2)(t) = (omega1 + i omega2)(0) e^{i Omega t}
  // with Omega = (J3 - J1)/J1 omega3 = (0.02/0.03) 3 = 2 rad/s. Same RK4 error budget as above
  // (~1e-13); bound 1e-9.
  const Vec3 J(0.03, 0.03, 0.05), w0(1.0, 2.0, 3.0);
  std::vector<Vec3> hist;
  const double h = 1e-4;
  const int every = 5000;  // every 0.5 s
  tumble(J, w0, 10.0, h, &hist, every);
  const double Omega = (J.z() - J.x()) / J.x() * w0.z();
  ASSERT_EQ(hist.size(), 20u);
  for (size_t k = 0; k < hist.size(); ++k) {
    const double t = static_cast<double>(k + 1) * every * h;
    const double c = std::cos(Omega * t), s = std::sin(Omega * t);
    const Vec3 w_exact(c * w0.x() - s * w0.y(), s * w0.x() + c * w0.y(), w0.z());
    EXPECT_LT((hist[k] - w_exact).norm(), 1e-9) << "t = " << t;
  }
}

// ---------------------------------------------------------------------------------------------
// 5. Quaternion drift control and projection.

TEST(Plant, QuaternionNormDriftDecays) {
  // With q' = q (x) [0, omega]/2 + lambda (1 - |q|^2) q / 2, n = |q|^2 obeys the logistic
  // equation n' = lambda (1 - n) n (the rotation part is orthogonal to q), so
  //   n(t) = 1 / (1 + (1/n0 - 1) e^{-lambda t}),
  // and the direction q/|q| follows q^(0) (x) exp(omega t / 2) exactly. RK4 (h = 1e-3, rates
  // <= 1/s) is accurate to ~1e-13 here; bounds 1e-11 on |q| and 1e-10 on the direction.
  VehicleParams veh;
  // Isotropic inertia: omega x J omega = 0, so a constant omega is a solution of (1d).
  veh.inertia = Vec3::Constant(0.04);
  const Plant plant(veh, ideal_actuators(), no_disturbance());
  const Vec3 w(0.3, -0.2, 0.5);
  const Mat3 R0 = rotation_from_euler_zyx(Vec3(0.4, -0.3, 1.2));
  State x = make(plant, Vec3::Zero(), Vec3::Zero(), R0, w);
  const Vec4 q0 = quat(x);
  for (int i = 0; i < 4; ++i) x[PlantLayout::kQ + i] *= 1.01;
  const double lambda = Plant::kQuatStabilisation, n0 = 1.01 * 1.01;
  Rk4 rk(plant);
  const double h = 1e-3;
  for (int k = 1; k <= 5000; ++k) {
    rk.step(x, ActuatorInput{}, Vec3::Zero(), h);
    if (k % 500 != 0) continue;
    const double t = k * h;
    const double n = 1.0 / (1.0 + (1.0 / n0 - 1.0) * std::exp(-lambda * t));
    EXPECT_NEAR(quat(x).norm(), std::sqrt(n), 1e-11) << "t = " << t;
    // Roughly exponential: |q| - 1 ~ 0.01 e^{-lambda t} (the logistic's nonlinearity is ~2 %).
    EXPECT_NEAR((quat(x).norm() - 1.0) / (0.01 * std::exp(-lambda * t)), 1.0, 0.03) << "t = " << t;
    const double a = w.norm() * t / 2.0;
    const Vec4 e(std::cos(a), std::sin(a) * w.x() / w.norm(), std::sin(a) * w.y() / w.norm(),
                 std::sin(a) * w.z() / w.norm());
    EXPECT_LT((quat(x).normalized() - qmul(q0, e)).norm(), 1e-10) << "t = " << t;
  }
}

TEST(Plant, ProjectNormalisesTheQuaternionOnly) {
  const VehicleParams veh;
  const Plant plant(veh, rotor_actuators(), no_disturbance());
  const ActuatorInput in{10.0, Vec3(0.01, 0.0, 0.0)};
  State x = make(plant, Vec3(1, 2, 3), Vec3(4, 5, 6), rotation_from_euler_zyx(Vec3(0.4, -0.3, 1.2)),
                 Vec3(0.1, 0.2, 0.3), in);
  const Vec4 q0 = quat(x);
  State y = x;
  for (int i = 0; i < 4; ++i) y[PlantLayout::kQ + i] *= 1.01;
  plant.project(y);
  EXPECT_NEAR(quat(y).norm(), 1.0, 1e-15);  // normalize(): one rounding per component
  EXPECT_LT((quat(y) - q0).norm(), 1e-15);
  for (size_t i = 0; i < x.size(); ++i)
    if (i < PlantLayout::kQ || i >= PlantLayout::kQ + 4) {
      EXPECT_EQ(y[i], x[i]) << "component " << i;
    }
}

// ---------------------------------------------------------------------------------------------
// 6. Mixer and rotor saturation.

TEST(Mixer, WrenchOfAllocationIsIdentity) {
  // M has cond ~ 1e3 (reaction coefficient c = 0.05/7.75); the round trip carries
  // ~ cond eps |x| ~ 1e-13 |x|: bound 1e-12 max(1, |x|).
  const Mixer mix(0.165, 0.05 / 7.75);
  const double cases[][4] = {{15.7, 0, 0, 0}, {0, 0.1, 0, 0},          {0, 0, -0.2, 0},
                             {0, 0, 0, 0.03}, {20.0, 0.3, -0.1, 0.02}, {-3.0, -0.5, 0.7, -0.04}};
  for (const auto& c : cases) {
    const Vec4 w = mix.wrench(mix.allocate(c[0], Vec3(c[1], c[2], c[3])));
    const Vec4 expected(c[0], c[1], c[2], c[3]);
    EXPECT_LT((w - expected).norm(), 1e-12 * std::max(1.0, expected.norm()))
        << expected.transpose();
  }
}

TEST(Mixer, RotorGeometryAndPatterns) {
  // Each rotor i at r_i = (L/sqrt 2) [sx_i, sy_i, 0] (FRD: 0 front-right, 1 rear-left,
  // 2 front-left, 3 rear-right) pushing f along -b3 gives torque r_i x (-f e3) plus the
  // reaction torque +-c f about b3 (rotors 0, 1: +, 2, 3: -). Exact arithmetic up to one
  // rounding: 1e-15.
  const double L = 0.165, c = 0.05 / 7.75, a = L / std::sqrt(2.0);
  const Mixer mix(L, c);
  const Vec3 r[4] = {{a, a, 0}, {-a, -a, 0}, {a, -a, 0}, {-a, a, 0}};
  const double spin[4] = {1, 1, -1, -1};
  for (int i = 0; i < 4; ++i) {
    const Vec4 w = mix.wrench(Vec4::Unit(i));
    const Vec3 tau = r[i].cross(Vec3(0, 0, -1.0)) + Vec3(0, 0, spin[i] * c);
    EXPECT_NEAR(w[0], 1.0, 1e-15) << "rotor " << i;
    EXPECT_LT((w.tail<3>() - tau).norm(), 1e-15) << "rotor " << i;
  }
  // Hover: four equal thrusts m g / 4 (round-off of M^-1, ~ cond eps f ~ 1e-13 N).
  const double mg = 1.6 * 9.81;
  const Vec4 fh = mix.allocate(mg, Vec3::Zero());
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(fh[i], mg / 4.0, 1e-13);
  // Pure roll torque (right side down): the left rotors (1 rear-left, 2 front-left) push
  // harder: f = tau / (4 a) [-1, +1, +1, -1].
  const double tr = 0.1;
  EXPECT_LT((mix.allocate(0.0, Vec3(tr, 0, 0)) - tr / (4 * a) * Vec4(-1, 1, 1, -1)).norm(), 1e-13);
  // Pure pitch torque (nose up): the front rotors 0, 2 push harder.
  EXPECT_LT((mix.allocate(0.0, Vec3(0, tr, 0)) - tr / (4 * a) * Vec4(1, -1, 1, -1)).norm(), 1e-13);
  // Pure yaw torque: the + spinning rotors 0, 1 push harder.
  const double ty = 0.02;
  EXPECT_LT((mix.allocate(0.0, Vec3(0, 0, ty)) - ty / (4 * c) * Vec4(1, 1, -1, -1)).norm(), 1e-12);
}

TEST(Plant, RotorCommandsSaturate) {
  const VehicleParams veh;
  const ActuatorParams act = rotor_actuators();
  const Plant plant(veh, act, no_disturbance());
  // Far above the limit: every rotor at T_max (exact, std::clamp).
  EXPECT_EQ(plant.rotor_commands({100.0, Vec3::Zero()}), Vec4::Constant(act.max_rotor_thrust));
  // Negative thrust: every rotor at 0.
  EXPECT_EQ(plant.rotor_commands({-10.0, Vec3::Zero()}), Vec4::Zero());
  // Hover thrust with a huge roll torque: right rotors clamp at 0, left ones at T_max.
  const Vec4 f = plant.rotor_commands({veh.mass * veh.gravity, Vec3(5.0, 0, 0)});
  EXPECT_EQ(f, Vec4(0.0, act.max_rotor_thrust, act.max_rotor_thrust, 0.0));
  // Unsaturated commands pass through unchanged (M^-1 round-off, 1e-14).
  const ActuatorInput mild{12.0, Vec3(0.05, -0.03, 0.01)};
  EXPECT_LT((plant.rotor_commands(mild) - plant.mixer().allocate(12.0, mild.torque)).norm(), 1e-14);
  // The reaction torque of one rotor at full command is max_reaction_torque (one rounding).
  for (int i = 0; i < 4; ++i) {
    const double yaw = plant.mixer().wrench(act.max_rotor_thrust * Vec4::Unit(i))[3];
    EXPECT_NEAR(std::abs(yaw), act.max_reaction_torque, 1e-16) << "rotor " << i;
  }
  // And the derivative reports the clamped commands.
  State x = make(plant, Vec3::Zero(), Vec3::Zero(), Mat3::Identity(), Vec3::Zero());
  State dx(x.size());
  PlantOutputs out;
  plant.derivative(x, {100.0, Vec3::Zero()}, Vec3::Zero(), dx, &out);
  EXPECT_EQ(out.rotor_command, Vec4::Constant(act.max_rotor_thrust));
  // f = 0 initially, so f' = T_max / tau_m.
  for (int i = 0; i < 4; ++i)
    EXPECT_DOUBLE_EQ(dx[PlantLayout::kF + i], act.max_rotor_thrust / act.time_constant);
}

// ---------------------------------------------------------------------------------------------
// 7. Thrust map.

TEST(Plant, ThrustMapScaleAndBias) {
  // Actual thrust s u + b: one multiply-add, so 1e-13 absolute at |T| ~ 20 N.
  const VehicleParams veh;
  for (auto model : {ActuatorParams::Model::kIdeal, ActuatorParams::Model::kRotors}) {
    ActuatorParams act;
    act.model = model;
    act.thrust_scale = 0.517;
    act.thrust_bias = 7.70;
    const Plant plant(veh, act, no_disturbance());
    for (double u : {0.0, 5.0, 15.7, 20.0}) {
      const ActuatorInput in{u, Vec3::Zero()};
      // make_state puts the rotors at the commanded (steady) thrusts.
      const State x = make(plant, Vec3::Zero(), Vec3::Zero(), Mat3::Identity(), Vec3::Zero(), in);
      State dx(x.size());
      PlantOutputs out;
      plant.derivative(x, in, Vec3::Zero(), dx, &out);
      const double T = act.thrust_scale * u + act.thrust_bias;
      EXPECT_NEAR(out.thrust, T, 1e-13) << "u = " << u;
      EXPECT_NEAR(dx[PlantLayout::kV + 2], veh.gravity - T / veh.mass, 1e-13) << "u = " << u;
      if (plant.layout().rotors) {
        EXPECT_NEAR(out.rotor_command.sum(), T, 1e-13) << "u = " << u;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 8. Disturbance models.

TEST(Plant, DisturbanceModels) {
  // Closed-form forces; a handful of roundings: 1e-14 relative.
  const VehicleParams veh;
  const Vec3 v(1.0, -2.0, 0.5), w(0.0, -15.0, 3.0), a = w - v;
  auto check = [&](const DisturbanceParams& d, const Vec3& expected) {
    const Plant plant(veh, ideal_actuators(), d);
    EXPECT_LT((plant.disturbance(v, w) - expected).norm(), 1e-14 * std::max(1.0, expected.norm()));
    // Through the derivative with zero thrust: v' = g n3 + d_f / m, and the logged d_f.
    const State x =
        make(plant, Vec3::Zero(), v, rotation_from_euler_zyx(Vec3(0.2, 0.1, 0.3)), Vec3::Zero());
    State dx(x.size());
    PlantOutputs out;
    plant.derivative(x, ActuatorInput{}, w, dx, &out);
    const Vec3 acc = veh.gravity * kN3 + expected / veh.mass;
    EXPECT_LT((Eigen::Map<Vec3>(dx.data() + PlantLayout::kV) - acc).norm(), 1e-13);
    EXPECT_LT((out.d_f - expected).norm(), 1e-14 * std::max(1.0, expected.norm()));
  };
  DisturbanceParams d;
  d.model = NoDisturbance{};
  check(d, Vec3::Zero());
  d.model = LinearDrag{0.03};
  check(d, 0.03 * a);  // eq. (13): c (w - v)
  d.model = QuadraticDrag{0.01};
  check(d, 0.01 * a.norm() * a);
  d.model = ConstantForce{Vec3(0.4, -0.3, 0.2)};
  check(d, Vec3(0.4, -0.3, 0.2));
}

// ---------------------------------------------------------------------------------------------
// 9. The simulator (CVODE, sampled controller) against a fixed-step RK4 replay.

namespace {

struct Captured {
  double t;
  ControlCommand cmd;
  State state;
};

class CaptureSink final : public SampleSink {
 public:
  void on_sample(const TraceSample& s) override {
    samples.push_back({s.t, s.command, State(s.state.begin(), s.state.end())});
  }
  std::vector<Captured> samples;
};

Scenario replay_scenario(double rtol, IntegratorParams::Method method) {
  Scenario sc;
  sc.actuator.model = ActuatorParams::Model::kIdeal;
  sc.disturbance.model = NoDisturbance{};
  sc.wind.select(WindParams::Model::kNone);
  sc.sensors = SensorParams{SensorChannel{}, SensorChannel{}, SensorChannel{}, SensorChannel{}};
  sc.limits.ground_z.reset();
  sc.controller.mode = ControllerParams::Mode::kSampled;
  sc.controller.rate = 100.0;
  sc.trajectory = HoverParams{Vec3(0.0, 0.0, -1.0)};
  sc.initial.position = Vec3(0.5, 0.5, -1.0);
  sc.initial.euler = Vec3(0.05, -0.03, 0.2);
  sc.duration = 2.0;
  sc.output.rate = 100.0;
  sc.integrator.method = method;
  sc.integrator.rtol = rtol;
  sc.integrator.atol = rtol * 1e-2;
  sc.metrics.window_start = 0.0;
  return sc;
}

struct ReplayErrors {
  double max_p = 0, final_p = 0, final_v = 0, travelled = 0;
};

/// Run the scenario, replay its held commands with RK4 at h = 1e-4 s, and compare.
ReplayErrors replay(const Scenario& sc) {
  CaptureSink sink;
  const RunResult res = simulate(sc, &sink);
  EXPECT_TRUE(res.ok()) << res.reason;
  EXPECT_EQ(sink.samples.size(), 201u);
  ReplayErrors e;
  if (sink.samples.size() != 201u || sink.samples.front().state.size() != 13u) {
    ADD_FAILURE() << "unexpected trace shape";
    return e;
  }
  const Plant plant(sc.vehicle, sc.actuator, sc.disturbance);
  Rk4 rk(plant);
  State x = sink.samples.front().state;
  const int sub = 100;  // h = 1e-4 s
  for (size_t k = 0; k + 1 < sink.samples.size(); ++k) {
    const auto& s = sink.samples[k];
    EXPECT_NEAR(s.t, 0.01 * static_cast<double>(k), 1e-12);
    const double h = (sink.samples[k + 1].t - s.t) / sub;
    rk.run(x, ActuatorInput{s.cmd.thrust, s.cmd.torque}, Vec3::Zero(), h, sub);
    plant.project(x);  // the simulator renormalises at every stop
    e.max_p = std::max(e.max_p, (pos(x) - pos(sink.samples[k + 1].state)).norm());
  }
  e.final_p = (pos(x) - pos(sink.samples.back().state)).norm();
  e.final_v = (vel(x) - vel(sink.samples.back().state)).norm();
  e.travelled = (pos(x) - sc.initial.position).norm();
  return e;
}

}  // namespace

TEST(Plant, SimulatorAgreesWithRk4ReplayOfHeldCommands) {
  // Sampled DOB-IBS at 100 Hz, ideal actuators, no wind/disturbance/noise, outputs on the tick
  // grid: the command recorded at t_k is the one held on [t_k, t_k+1). Replaying those
  // commands with RK4 at h = 1e-4 s (global error ~ T h^4 |x^(5)| ~ 1e-15 for these rates) and
  // projecting the quaternion at each tick as the simulator does must reproduce CVODE's
  // trajectory up to CVODE's own global error. Measured, that error is ~130 rtol m at t = 2 s
  // (1.3e-8 at rtol 1e-10, 1.4e-9 at rtol 1e-11: local errors of 200 restarted integrations,
  // attitude errors growing into position as g t^2 / 2), so rtol 1e-11 is used against the
  // bound 1e-8 m. A command applied one tick early or late moves p by ~1e-4 m.
  // The same holds for every integrator method (CVODE's multistep restarts and ARKODE's
  // one-step restarts from the previous step size alike).
  for (auto m :
       {IntegratorParams::Method::kAdams, IntegratorParams::Method::kBdf,
        IntegratorParams::Method::kDormandPrince54, IntegratorParams::Method::kBogackiShampine32}) {
    SCOPED_TRACE(static_cast<int>(m));
    const ReplayErrors tight = replay(replay_scenario(1e-11, m));
    EXPECT_LT(tight.max_p, 1e-8);
    EXPECT_LT(tight.final_p, 1e-8);
    EXPECT_LT(tight.final_v, 1e-8);
    EXPECT_GT(tight.travelled, 0.05);  // the run did something: it moved towards the hover point
    // The remaining difference is the integrator's tolerance-proportional error, not a model
    // mismatch: 100x looser tolerances give a much larger difference (ideally 100x; asserted
    // > 10x). Not for Dormand-Prince: with its steps bounded by the 10 ms ticks its error is
    // below 3e-10 m at every rtol <= 1e-6 (measured 2.5e-10 at 1e-8, 5e-11 at 1e-6), dominated
    // by the forced step lengths rather than the tolerance, so the bounds above are its test.
    if (m == IntegratorParams::Method::kDormandPrince54) continue;
    const ReplayErrors loose = replay(replay_scenario(1e-9, m));
    EXPECT_GT(loose.final_p, 10.0 * tight.final_p);
  }
}

// ---------------------------------------------------------------------------------------------
// 10. Rotor lag.

TEST(Plant, RotorLagIsFirstOrder) {
  // From f = 0, a step command f_cmd gives f_i(t) = f_cmd_i (1 - e^{-t/tau_m}) per rotor
  // (independent linear ODEs). RK4 at h = 1e-6 s, h/tau_m = 2e-4: relative local error
  // (h/tau)^5/120 ~ 3e-21, so the error is round-off (5e4 steps x eps x 4 N ~ 1e-11); bound 1e-9.
  const VehicleParams veh;
  const ActuatorParams act = rotor_actuators();
  const Plant plant(veh, act, no_disturbance());
  const ActuatorInput in{veh.mass * veh.gravity, Vec3(0.05, -0.03, 0.01)};
  const Vec4 f_cmd = plant.rotor_commands(in);
  ASSERT_GT(f_cmd.minCoeff(), 0.0);
  ASSERT_LT(f_cmd.maxCoeff(), act.max_rotor_thrust);
  State x = make(plant, Vec3::Zero(), Vec3::Zero(), Mat3::Identity(), Vec3::Zero());
  ASSERT_EQ(rotors(x), Vec4::Zero());
  Rk4 rk(plant);
  const double h = 1e-6;
  for (int k = 1; k <= 50000; ++k) {
    rk.step(x, in, Vec3::Zero(), h);
    if (k % 2500 != 0) continue;
    const double t = k * h;
    const Vec4 f_exact = f_cmd * (1.0 - std::exp(-t / act.time_constant));
    ASSERT_LT((rotors(x) - f_exact).cwiseAbs().maxCoeff(), 1e-9) << "t = " << t;
    // The actual wrench is that of the lagged thrusts.
    State dx(x.size());
    PlantOutputs out;
    plant.derivative(x, in, Vec3::Zero(), dx, &out);
    EXPECT_NEAR(out.thrust, rotors(x).sum(), 1e-13);
    EXPECT_LT((out.rotor_thrust - rotors(x)).norm(), 1e-15);
    EXPECT_LT((out.torque - plant.mixer().wrench(rotors(x)).tail<3>()).norm(), 1e-15);
  }
}

// ---------------------------------------------------------------------------------------------
// 8. Thrust-priority allocation (actuator.allocation: thrust_priority).
//
// Hand-computed cases on a mixer with round numbers: L = sqrt 2 (a = L / sqrt 2 = 1), c = 0.1,
// f_max = 10. Then f_i = T/4 + (-ry_i tau_x + rx_i tau_y) / 4 + spin_i tau_z / (4 c) with
// -ry = (-1, 1, 1, -1), rx = (1, -1, 1, -1), spin = (1, 1, -1, -1). Every number below is a
// short decimal; the bound 1e-12 is M^-1's round-off (cond M ~ 10) on values of ~10.

namespace {
const Mixer kRound(std::sqrt(2.0), 0.1);
constexpr double kFmax = 10.0;
}  // namespace

TEST(ThrustPriority, UnsaturatedIsTheExactAllocation) {
  // T = 20, tau = (2, 1, 0.4): f = 5 + (-0.5, 0.5, 0.5, -0.5) + (0.25, -0.25, 0.25, -0.25)
  // + (1, 1, -1, -1) = (5.75, 6.25, 4.75, 3.25), inside [0, 10]: returned bit for bit.
  const Vec3 tau(2.0, 1.0, 0.4);
  const Vec4 f = kRound.allocate_thrust_priority(20.0, tau, kFmax);
  EXPECT_EQ(f, kRound.allocate(20.0, tau));
  EXPECT_LT((f - Vec4(5.75, 6.25, 4.75, 3.25)).norm(), 1e-12);
}

TEST(ThrustPriority, YawIsCutFirst) {
  // T = 20, tau = (2, 1, 2): thrust + roll/pitch give f_rp = (4.75, 5.25, 5.75, 4.25); the yaw
  // part 2 / 0.4 (1, 1, -1, -1) = (5, 5, -5, -5) overflows. The largest k: rotor 3 reaches 0 at
  // k = 4.25 / 5 = 0.85 (rotor 1 would reach 10 at 0.95) -> f = (9, 9.5, 1.5, 0): T = 20 and
  // (tau_x, tau_y) = (2, 1) kept exactly, tau_z = 0.85 x 2 = 1.7.
  const Vec4 f = kRound.allocate_thrust_priority(20.0, Vec3(2.0, 1.0, 2.0), kFmax);
  EXPECT_LT((f - Vec4(9.0, 9.5, 1.5, 0.0)).norm(), 1e-12);
  EXPECT_LT((kRound.wrench(f) - Vec4(20.0, 2.0, 1.0, 1.7)).norm(), 1e-12);
  // Clipping the same command changes the thrust (20.5 N) and the roll/pitch torque instead.
  Vec4 clipped = kRound.allocate(20.0, Vec3(2.0, 1.0, 2.0)).cwiseMax(0.0).cwiseMin(kFmax);
  EXPECT_GT(std::abs(kRound.wrench(clipped)[0] - 20.0), 0.4);
}

TEST(ThrustPriority, RollPitchScaledWhenTheyAloneDoNotFit) {
  // T = 20, tau = (24, 0, 1): roll alone gives 5 + (-6, 6, 6, -6) = (-1, 11, 11, -1). Yaw is
  // dropped and roll scaled by s = 5 / 6 -> f = (0, 10, 10, 0): T = 20, tau_x = 20, tau_z = 0.
  const Vec4 f = kRound.allocate_thrust_priority(20.0, Vec3(24.0, 0.0, 1.0), kFmax);
  EXPECT_LT((f - Vec4(0.0, 10.0, 10.0, 0.0)).norm(), 1e-12);
  EXPECT_LT((kRound.wrench(f) - Vec4(20.0, 20.0, 0.0, 0.0)).norm(), 1e-12);
  // Pitch and roll together keep their ratio: tau = (24, 12, 0): the rotor with the largest
  // excursion (rotor 2: 5 + 6 + 3 = 14) bounds s = 5 / 9; tau_x : tau_y stays 2 : 1.
  const Vec4 g = kRound.allocate_thrust_priority(20.0, Vec3(24.0, 12.0, 0.0), kFmax);
  const Vec4 w = kRound.wrench(g);
  EXPECT_NEAR(w[0], 20.0, 1e-12);
  EXPECT_NEAR(w[1], 24.0 * 5.0 / 9.0, 1e-12);
  EXPECT_NEAR(w[2], 12.0 * 5.0 / 9.0, 1e-12);
  EXPECT_NEAR(g[2], 10.0, 1e-12);
}

TEST(ThrustPriority, ThrustOutsideTheRotorRangeIsClamped) {
  // T = 50 > 4 f_max: every rotor at 10, torque dropped; T < 0: every rotor at 0.
  EXPECT_EQ(kRound.allocate_thrust_priority(50.0, Vec3(1.0, 1.0, 1.0), kFmax),
            Vec4::Constant(10.0));
  EXPECT_EQ(kRound.allocate_thrust_priority(-1.0, Vec3(1.0, 1.0, 1.0), kFmax), Vec4::Zero());
}

TEST(ThrustPriority, AlwaysWithinTheRotorRangeAndKeepsTheThrust) {
  // Random commands on the paper's mixer: every f in [0, T_max]; for T in [0, 4 T_max] the
  // collective thrust is kept (1e-12 relative: M's round-off), and the torques are the command
  // scaled by factors in [0, 1] (roll and pitch by the same one).
  const Mixer mix(0.165, 0.05 / 7.75);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uT(0.0, 31.0), ut(-2.0, 2.0), uy(-0.3, 0.3);
  for (int n = 0; n < 2000; ++n) {
    const double T = uT(rng);
    Vec3 tau(ut(rng), ut(rng), uy(rng));
    // Ratios of torques are read off the wrench: keep the commands away from 0.
    for (int k = 0; k < 3; ++k) tau[k] += std::copysign(k < 2 ? 0.05 : 0.01, tau[k]);
    const Vec4 f = mix.allocate_thrust_priority(T, tau, 7.75);
    ASSERT_TRUE((f.array() >= 0.0).all() && (f.array() <= 7.75).all()) << f.transpose();
    const Vec4 w = mix.wrench(f);
    ASSERT_NEAR(w[0], T, 1e-12 * 31.0);
    ASSERT_TRUE(test_support::priority_scaled(w, tau, 1e-9));
  }
}

TEST(ThrustPriority, PlantUsesTheConfiguredAllocation) {
  const VehicleParams veh;
  ActuatorParams act = rotor_actuators();
  const ActuatorInput in{veh.mass * veh.gravity, Vec3(0.3, 0.0, 0.2)};  // yaw saturates
  const Vec4 clip = Plant(veh, act, no_disturbance()).rotor_commands(in);
  act.allocation = ActuatorParams::Allocation::kThrustPriority;
  const Plant tp(veh, act, no_disturbance());
  EXPECT_EQ(tp.rotor_commands(in), tp.mixer().allocate_thrust_priority(in.thrust, in.torque, 7.75));
  EXPECT_NE(tp.rotor_commands(in), clip);
  EXPECT_NEAR(tp.mixer().wrench(tp.rotor_commands(in))[0], in.thrust, 1e-12);
}
