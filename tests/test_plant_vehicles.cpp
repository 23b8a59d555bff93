// The plant with any vehicle: the paper's quad bit for bit against the frozen formula of eq. (1)
// as it was before vehicles had geometry, hover equilibria of every layout, a full inertia
// tensor (torque-free motion conserving energy and world angular momentum), the rotor-speed
// motor model's step response, tilted rotors, the rotor aerodynamics in closed-form cases, and
// the export that tests/cli/plant_numpy.py checks against an independent numpy model.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <vector>

#include "dobibs/core/plant.hpp"
#include "plant_test_support.hpp"

using namespace dobibs;

namespace {

using State = std::vector<double>;

bool bit_equal(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

DisturbanceParams no_disturbance() {
  DisturbanceParams d;
  d.model = NoDisturbance{};
  return d;
}

/// Eq. (1) with the x mixer, first-order lag and diagonal J exactly as the plant computed it
/// before vehicles had geometry (frozen here as the reference of the paper's results).
void paper_derivative(const VehicleParams& veh, const ActuatorParams& act, const Plant& plant,
                      const State& x, const ActuatorInput& in, const Vec3& wind, State& dx) {
  const Mixer mixer(veh.arm_length, act.max_reaction_torque / act.max_rotor_thrust);
  const Eigen::Map<const Vec3> v(x.data() + 3), omega(x.data() + 10);
  const double* qp = x.data() + 6;
  const double qn2 = qp[0] * qp[0] + qp[1] * qp[1] + qp[2] * qp[2] + qp[3] * qp[3];
  const Mat3 R = Quat(qp[0], qp[1], qp[2], qp[3]).normalized().toRotationMatrix();
  double T;
  Vec3 tau;
  if (act.model == ActuatorParams::Model::kRotors) {
    const double Tc = act.thrust_scale * in.thrust + act.thrust_bias;
    Vec4 f_cmd;
    if (act.allocation == ActuatorParams::Allocation::kThrustPriority) {
      f_cmd = mixer.allocate_thrust_priority(Tc, in.torque, act.max_rotor_thrust);
    } else {
      f_cmd = mixer.allocate(Tc, in.torque);
      for (int i = 0; i < 4; ++i) f_cmd[i] = std::clamp(f_cmd[i], 0.0, act.max_rotor_thrust);
    }
    const Vec4 f = Eigen::Map<const Vec4>(x.data() + 13);
    const Vec4 w = mixer.wrench(f);
    T = w[0];
    tau = w.tail<3>();
    if (act.reaction_from_command) tau.z() = mixer.matrix().row(3).dot(f_cmd);
    Eigen::Map<Vec4>(dx.data() + 13) = (f_cmd - f) / act.time_constant;
  } else {
    T = act.thrust_scale * in.thrust + act.thrust_bias;
    tau = in.torque;
  }
  Vec3 d_f = plant.disturbance(v, wind);
  d_f += plant.aero_force(R, T, v, wind);
  const Vec3& J = veh.inertia;
  Eigen::Map<Vec3>(dx.data() + 0) = v;
  Eigen::Map<Vec3>(dx.data() + 3) = veh.gravity * kN3 + (d_f - T * R.col(2)) / veh.mass;
  const double w0 = omega.x(), w1 = omega.y(), w2 = omega.z();
  const double lam = 0.5 * Plant::kQuatStabilisation * (1.0 - qn2);
  dx[6] = 0.5 * (-qp[1] * w0 - qp[2] * w1 - qp[3] * w2) + lam * qp[0];
  dx[7] = 0.5 * (qp[0] * w0 + qp[2] * w2 - qp[3] * w1) + lam * qp[1];
  dx[8] = 0.5 * (qp[0] * w1 - qp[1] * w2 + qp[3] * w0) + lam * qp[2];
  dx[9] = 0.5 * (qp[0] * w2 + qp[1] * w1 - qp[2] * w0) + lam * qp[3];
  const Vec3 Jw = J.cwiseProduct(omega);
  Eigen::Map<Vec3>(dx.data() + 10) = (tau - omega.cross(Jw)).cwiseQuotient(J);
}

State random_state(std::mt19937_64& rng, const Plant& plant, double f_max) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), uf(0.0, 1.0);
  State x(static_cast<size_t>(plant.layout().size()));
  for (int i = 0; i < 6; ++i) x[static_cast<size_t>(i)] = 3.0 * u(rng);
  Vec4 q(u(rng), u(rng), u(rng), u(rng));
  q *= (1.0 + 0.01 * u(rng)) / q.norm();  // slightly off unit: the drift term is exercised
  for (int i = 0; i < 4; ++i) x[static_cast<size_t>(6 + i)] = q[i];
  for (int i = 10; i < 13; ++i) x[static_cast<size_t>(i)] = 2.0 * u(rng);
  for (size_t i = 13; i < x.size(); ++i) x[i] = f_max * uf(rng);
  return x;
}

/// n RK4 steps of size h with a held input.
void rk4(const Plant& plant, State& x, const ActuatorInput& in, const Vec3& wind, double h,
         long steps) {
  test_support::Rk4(plant).run(x, in, wind, h, steps);
}

RotorParams rotor(double f_max, double c, double kf = 0.0, double tau = 0.01) {
  RotorParams r;
  r.max_thrust = f_max;
  r.torque_ratio = c;
  r.thrust_coefficient = kf;
  r.time_constant = tau;
  return r;
}

VehicleModel hexa(MotorModel motor = MotorModel::kThrustLag) {
  VehicleModel v;
  v.mass = 2.0;
  v.inertia << 0.05, 0.001, -0.002, 0.001, 0.06, 0.0005, -0.002, 0.0005, 0.09;
  v.rotors = layout_rotors(RotorLayout::kHexaX, 0.3, rotor(8.0, 0.016, 8.0 / (900.0 * 900.0)));
  v.motor = motor;
  return v;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The paper's vehicle, bit for bit.

TEST(PlantVehicles, PaperQuadIsBitIdenticalToTheFrozenFormula) {
  // Both constructors (the paper's fields, and the same vehicle as a VehicleModel) against the
  // frozen formula, for ideal and rotor actuators, clip and thrust-priority allocation, the
  // jMAVSim reaction torque, a thrust map and the aerodynamic options: every derivative
  // component equal in every bit, over random states and inputs.
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const VehicleParams veh;
  DisturbanceParams dist;  // the paper's linear drag
  dist.aero.rotor_drag = 0.01;
  dist.aero.parasitic_quadratic = Vec3(0.01, 0.02, 0.03);
  for (int variant = 0; variant < 6; ++variant) {
    ActuatorParams act;
    act.model = variant == 0 ? ActuatorParams::Model::kIdeal : ActuatorParams::Model::kRotors;
    if (variant == 2) act.allocation = ActuatorParams::Allocation::kThrustPriority;
    if (variant == 3) act.reaction_from_command = true;
    if (variant == 4) act.thrust_scale = 0.517, act.thrust_bias = 7.7;
    const DisturbanceParams d = variant == 5 ? dist : DisturbanceParams{};
    const Plant legacy(veh, act, d);
    VehicleModel m =
        quad_x_vehicle(veh.mass, veh.inertia, veh.gravity, veh.arm_length, act.max_rotor_thrust,
                       act.max_reaction_torque, act.time_constant);
    m.motor = variant == 0 ? MotorModel::kIdeal : MotorModel::kThrustLag;
    m.allocation = variant == 2 ? AllocationMethod::kThrustPriority : AllocationMethod::kClip;
    m.reaction_from_command = act.reaction_from_command;
    m.thrust_scale = act.thrust_scale;
    m.thrust_bias = act.thrust_bias;
    const Plant general(m, d);
    ASSERT_EQ(legacy.layout().size(), general.layout().size());
    for (int n = 0; n < 300; ++n) {
      const State x = random_state(rng, legacy, 7.75);
      const ActuatorInput in{15.7 + 10.0 * u(rng), Vec3(u(rng), u(rng), 0.1 * u(rng))};
      const Vec3 wind(10.0 * u(rng), 10.0 * u(rng), u(rng));
      State ref(x.size()), a(x.size()), b(x.size());
      paper_derivative(veh, act, legacy, x, in, wind, ref);
      legacy.derivative(x, in, wind, a);
      general.derivative(x, in, wind, b);
      for (size_t i = 0; i < x.size(); ++i) {
        ASSERT_TRUE(bit_equal(a[i], ref[i])) << "variant " << variant << " component " << i;
        ASSERT_TRUE(bit_equal(b[i], ref[i])) << "variant " << variant << " component " << i;
      }
      if (variant >= 1) {
        // The SITL replica's entry point: per-rotor commands (saturated) with the same lag.
        const Vec4 cmd(8.0 * u(rng), 4.0, 9.0, 2.0 * u(rng));
        legacy.derivative_rotors(x, cmd, wind, a);
        general.derivative_rotor_commands(x, RotorVector(cmd), wind, b);
        for (size_t i = 0; i < x.size(); ++i) ASSERT_TRUE(bit_equal(a[i], b[i])) << i;
      }
    }
    if (variant >= 1) {
      // The simulator's initial rotors: min(m g / 4, T_max) each, bit for bit.
      const RotorVector h = general.hover_rotor_thrusts();
      for (int i = 0; i < 4; ++i)
        EXPECT_TRUE(bit_equal(h[i], std::min(veh.mass * veh.gravity / 4.0, 7.75)));
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Any layout: hover, full inertia, tilted rotors.

TEST(PlantVehicles, HoverIsAnEquilibriumForEveryLayout) {
  // make_state puts the rotors at the allocation of (m g, 0): x' = 0 up to the round-off of
  // B B^+ (cond ~ 10 -> 1e-13 relative): |v'| <= 1e-12, |omega'| <= 1e-10 (J ~ 0.05).
  for (auto l : {RotorLayout::kQuadX, RotorLayout::kQuadPlus, RotorLayout::kHexaX,
                 RotorLayout::kHexaPlus, RotorLayout::kOctoX}) {
    SCOPED_TRACE(to_string(l));
    for (MotorModel motor : {MotorModel::kThrustLag, MotorModel::kRotorSpeed}) {
      VehicleModel v = hexa(motor);
      v.rotors = layout_rotors(l, 0.3, rotor(8.0, 0.016, 8.0 / (900.0 * 900.0)));
      const Plant plant(v, no_disturbance());
      ASSERT_EQ(plant.layout().size(), 13 + v.rotor_count());
      State x(static_cast<size_t>(plant.layout().size()));
      const ActuatorInput hover{v.mass * v.gravity, Vec3::Zero()};
      plant.make_state(Vec3(0, 0, -1), Vec3::Zero(), Mat3::Identity(), Vec3::Zero(), hover, x);
      State dx(x.size());
      PlantOutputs out;
      plant.derivative(x, hover, Vec3::Zero(), dx, &out);
      EXPECT_LT(Eigen::Map<Vec3>(dx.data() + 3).norm(), 1e-12);
      EXPECT_LT(Eigen::Map<Vec3>(dx.data() + 10).norm(), 1e-10);
      for (size_t i = 13; i < x.size(); ++i) EXPECT_NEAR(dx[i], 0.0, 1e-9) << i;
      EXPECT_NEAR(out.thrust, v.mass * v.gravity, 1e-12);
      EXPECT_EQ(out.rotor_command.size(), v.rotor_count());
      // The hover rotors (simulator start) equal m g / n on these symmetric layouts.
      const RotorVector h = plant.hover_rotor_thrusts();
      for (int i = 0; i < v.rotor_count(); ++i)
        EXPECT_EQ(h[i], v.mass * v.gravity / v.rotor_count());
    }
  }
}

TEST(PlantVehicles, FullInertiaTumblingConservesEnergyAndMomentum) {
  // J with products of inertia, no torque: (1d) J omega' = -omega x J omega conserves
  // E = omega.J omega / 2 and the world momentum R J omega. RK4 h = 1e-4 over 5 s: ~1e-13
  // (|omega| ~ 3.7 rad/s, as in test_plant's principal-axis case); bound 1e-9. A J^-1 applied
  // as diag(1/J) (the principal-axis form) breaks both at ~1e-2.
  VehicleModel v = hexa();
  v.motor = MotorModel::kIdeal;
  const Plant plant(v, no_disturbance());
  const Mat3 J = v.inertia;
  State x(13);
  plant.make_state(Vec3::Zero(), Vec3::Zero(), rotation_from_euler_zyx(Vec3(0.1, 0.2, 0.3)),
                   Vec3(1.0, 2.0, 3.0), ActuatorInput{}, x);
  auto w = [](const State& s) { return Vec3(Eigen::Map<const Vec3>(s.data() + 10)); };
  auto R = [](const State& s) { return rotation_from_quat(s.data() + 6); };
  const double E0 = 0.5 * w(x).dot(J * w(x));
  const Vec3 L0 = R(x) * J * w(x);
  for (int k = 0; k < 10; ++k) {
    rk4(plant, x, ActuatorInput{}, Vec3::Zero(), 1e-4, 5000);
    EXPECT_NEAR(0.5 * w(x).dot(J * w(x)) / E0, 1.0, 1e-9);
    EXPECT_LT((R(x) * J * w(x) - L0).norm() / L0.norm(), 1e-9);
  }
}

TEST(PlantVehicles, TiltedRotorsPushAlongTheirAxes) {
  // Rotors canted by 10 deg: the body force is sum f_i a_i (not -T b3), the collective T its
  // -b3 part; v' = g n3 + R F_B / m exactly (round-off, 1e-13).
  VehicleModel v = hexa();
  for (size_t i = 0; i < v.rotors.size(); ++i) {
    const double phi = std::atan2(v.rotors[i].position.y(), v.rotors[i].position.x());
    const double cant = (i % 2 ? 1.0 : -1.0) * 10.0 * M_PI / 180.0;
    v.rotors[i].axis =
        Vec3(-std::sin(cant) * std::sin(phi), std::sin(cant) * std::cos(phi), -std::cos(cant));
  }
  const Plant plant(v, no_disturbance());
  State x(static_cast<size_t>(plant.layout().size()));
  const Mat3 Rm = rotation_from_euler_zyx(Vec3(0.2, -0.1, 0.4));
  plant.make_state(Vec3::Zero(), Vec3::Zero(), Rm, Vec3::Zero(), {}, x);
  RotorVector f(6);
  f << 1.0, 2.0, 3.0, 4.0, 5.0, 6.0;
  for (int i = 0; i < 6; ++i) x[static_cast<size_t>(13 + i)] = f[i];
  State dx(x.size());
  PlantOutputs out;
  plant.derivative_rotor_commands(x, f, Vec3::Zero(), dx, &out);
  Vec3 F = Vec3::Zero(), tau = Vec3::Zero();
  double T = 0.0;
  for (int i = 0; i < 6; ++i) {
    const RotorParams& r = v.rotors[static_cast<size_t>(i)];
    F += f[i] * r.axis;
    T += -f[i] * r.axis.z();
    tau += f[i] * (r.position.cross(r.axis) - r.spin * r.torque_ratio * r.axis);
  }
  EXPECT_LT((Eigen::Map<Vec3>(dx.data() + 3) - (v.gravity * kN3 + Rm * F / v.mass)).norm(), 1e-13);
  EXPECT_NEAR(out.thrust, T, 1e-13);
  EXPECT_LT((out.torque - tau).norm(), 1e-14);
  EXPECT_GT((F.head<2>()).norm(), 0.1);  // the cant makes a side force here
}

// ---------------------------------------------------------------------------------------------
// Motor models.

TEST(PlantVehicles, RotorSpeedStepResponse) {
  // From Omega = 0, a held thrust command f_i gives Omega_i(t) = Omega_cmd,i (1 - e^{-t/tau})
  // with Omega_cmd = sqrt(f / k_f), and T_i = k_f Omega_i^2 (T reaches 63 % of Omega_cmd^2 k_f
  // only at 1 - (1 - 1/e)^2 ... i.e. the thrust lags more than the thrust-lag model's). RK4 with
  // h = tau / 1000: relative error ~ (h/tau)^4 / 120 ~ 1e-14 per unit time; bound 1e-9.
  VehicleModel v = hexa(MotorModel::kRotorSpeed);
  const Plant plant(v, no_disturbance());
  const double tau = v.rotors[0].time_constant, kf = v.rotors[0].thrust_coefficient;
  const ActuatorInput in{v.mass * v.gravity, Vec3(0.2, -0.1, 0.02)};
  const RotorVector f_cmd = plant.rotor_thrust_commands(in);
  State x(static_cast<size_t>(plant.layout().size()), 0.0);
  plant.make_state(Vec3::Zero(), Vec3::Zero(), Mat3::Identity(), Vec3::Zero(), {}, x);
  for (size_t i = 13; i < x.size(); ++i) x[i] = 0.0;
  const double h = tau / 1000.0;
  for (int k = 1; k <= 5; ++k) {
    rk4(plant, x, in, Vec3::Zero(), h, 1000);
    const double t = k * tau;
    for (int i = 0; i < 6; ++i) {
      const double w_cmd = std::sqrt(f_cmd[i] / kf);
      EXPECT_NEAR(x[static_cast<size_t>(13 + i)], w_cmd * (1.0 - std::exp(-t / tau)), 1e-9 * w_cmd)
          << "t = " << t << " rotor " << i;
    }
  }
  State dx(x.size());
  PlantOutputs out;
  plant.derivative(x, in, Vec3::Zero(), dx, &out);
  for (int i = 0; i < 6; ++i) {
    const double w = x[static_cast<size_t>(13 + i)];
    EXPECT_DOUBLE_EQ(out.rotor_thrust[i], kf * (w * w));
    EXPECT_DOUBLE_EQ(out.rotor_speed[i], w);
  }
}

TEST(PlantVehicles, AsymmetricLagSlowsTheDecrease) {
  // time_constant_down = 2 tau: from f = T_max, a zero command decays as e^{-t / (2 tau)};
  // a step up from 0 still rises with tau. One rotor's derivative, closed form (round-off).
  VehicleModel v = hexa();
  for (auto& r : v.rotors) r.time_constant_down = 2.0 * r.time_constant;
  const Plant plant(v, no_disturbance());
  State x(static_cast<size_t>(plant.layout().size()), 0.0);
  plant.make_state(Vec3::Zero(), Vec3::Zero(), Mat3::Identity(), Vec3::Zero(), {}, x);
  for (int i = 0; i < 6; ++i) x[static_cast<size_t>(13 + i)] = i < 3 ? 8.0 : 0.0;
  RotorVector cmd(6);
  cmd << 0.0, 0.0, 0.0, 8.0, 8.0, 8.0;
  State dx(x.size());
  plant.derivative_rotor_commands(x, cmd, Vec3::Zero(), dx);
  const double tau = v.rotors[0].time_constant;
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(dx[static_cast<size_t>(13 + i)], -8.0 / (2.0 * tau));
  for (int i = 3; i < 6; ++i) EXPECT_DOUBLE_EQ(dx[static_cast<size_t>(13 + i)], 8.0 / tau);
}

// ---------------------------------------------------------------------------------------------
// Rotor aerodynamics.

TEST(PlantVehicles, RotorAerodynamicsClosedForms) {
  // Level hover, flying north at 2 m/s through still air, no rotation: every hub sees
  // u = (2, 0, 0) in B, all in the rotor plane. H = -Omega k_d u per rotor (total
  // -k_d sum(Omega) u), translational lift k_h |u|^2 = 4 k_h per rotor along -b3, the moments
  // of equal H-forces at symmetric hubs cancel, flapping -k_flap Omega (u x a) sums to
  // -k_flap sum(Omega) (2, 0, 0) x (0, 0, -1) = -k_flap sum(Omega) (0, 2, 0). Frame drag
  // -c_D o u |u| = -(4 c_Dx, 0, 0). Round-off only: 1e-14 relative.
  VehicleModel v = hexa(MotorModel::kRotorSpeed);
  v.aero.rotor_drag = 1e-4;
  v.aero.induced_inflow = 2e-4;
  v.aero.translational_lift = 3e-3;
  v.aero.flapping = 1e-5;
  v.aero.frame_drag = Vec3(0.005, 0.006, 0.01);
  const Plant plant(v, no_disturbance());
  const RotorVector Omega = RotorVector::Constant(6, 800.0);
  Vec3 F, M;
  plant.rotor_aero(Mat3::Identity(), Vec3::Zero(), Vec3(2, 0, 0), Vec3::Zero(), Omega, F, M);
  const double sumW = 6 * 800.0;
  const Vec3 F_exp(-1e-4 * sumW * 2.0 - 0.005 * 4.0, 0.0, -6 * 3e-3 * 4.0);
  EXPECT_LT((F - F_exp).norm(), 1e-14 * F_exp.norm());
  EXPECT_LT((M - Vec3(0.0, -1e-5 * sumW * 2.0, 0.0)).norm(), 1e-15);
  // Climbing at 1 m/s (v = -n3): axial inflow u_par = (0, 0, -1) along a: H = +Omega k_z b3 per
  // rotor (less lift), frame drag +c_Dz b3 (u = (0, 0, -1), -c_D u |u| = (0, 0, c_Dz)).
  plant.rotor_aero(Mat3::Identity(), Vec3::Zero(), Vec3(0, 0, -1), Vec3::Zero(), Omega, F, M);
  EXPECT_LT((F - Vec3(0, 0, 2e-4 * sumW + 0.01)).norm(), 1e-15);
  EXPECT_LT(M.norm(), 1e-15);
  // Yaw rate r alone: hub i moves at omega x r_i, tangential, |u_i| = r L: H-forces make a
  // moment -k_d Omega r L^2 per rotor about b3 (the rotor-drag yaw damping).
  plant.rotor_aero(Mat3::Identity(), Vec3(0, 0, 1.5), Vec3::Zero(), Vec3::Zero(), Omega, F, M);
  EXPECT_NEAR(M.z(), -1e-4 * sumW * 1.5 * 0.3 * 0.3, 1e-15);
  EXPECT_LT(F.head<2>().norm(), 1e-15);
  // The plant adds them to d_f and to the torque (d_tau), with Omega from the state.
  State x(static_cast<size_t>(plant.layout().size()));
  plant.make_state(Vec3::Zero(), Vec3(2, 0, 0), Mat3::Identity(), Vec3::Zero(), {}, x);
  for (int i = 0; i < 6; ++i) x[static_cast<size_t>(13 + i)] = 800.0;
  State dx(x.size());
  PlantOutputs out;
  plant.derivative_rotor_commands(x, RotorVector::Constant(6, 5.0), Vec3::Zero(), dx, &out);
  plant.rotor_aero(Mat3::Identity(), Vec3::Zero(), Vec3(2, 0, 0), Vec3::Zero(), Omega, F, M);
  EXPECT_LT((out.d_f - F).norm(), 1e-15);
  EXPECT_LT((out.d_tau - M).norm(), 1e-15);
}

// ---------------------------------------------------------------------------------------------
// Export for the independent numpy model (tests/cli/plant_numpy.py).

namespace {

void write_vec(std::ofstream& o, const char* name, const double* v, int n) {
  o << name;
  for (int i = 0; i < n; ++i) o << ' ' << v[i];
  o << '\n';
}

}  // namespace

TEST(PlantExport, Derivatives) {
  const char* path = std::getenv("DOBIBS_PLANT_EXPORT");
  if (!path) GTEST_SKIP() << "DOBIBS_PLANT_EXPORT not set (run by tests/cli/plant_numpy.py)";
  std::ofstream o(path);
  o.precision(17);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<VehicleModel> vehicles;
  for (auto l : {RotorLayout::kQuadX, RotorLayout::kQuadPlus, RotorLayout::kHexaX,
                 RotorLayout::kHexaPlus, RotorLayout::kOctoX}) {
    for (MotorModel m : {MotorModel::kThrustLag, MotorModel::kRotorSpeed}) {
      VehicleModel v = hexa(m);
      v.rotors = layout_rotors(l, 0.25, rotor(8.0, 0.016, 8.0 / (900.0 * 900.0), 0.02));
      if (l == RotorLayout::kQuadX) v.inertia = Vec3(0.03, 0.03, 0.05).asDiagonal();
      vehicles.push_back(v);
    }
  }
  // A custom layout: asymmetric, off-plane hubs, canted axes, unequal rotors, lag asymmetry,
  // jMAVSim's reaction torque, all the rotor aerodynamics.
  VehicleModel c = hexa(MotorModel::kRotorSpeed);
  for (size_t i = 0; i < c.rotors.size(); ++i) {
    RotorParams& r = c.rotors[i];
    r.position += Vec3(0.02 * u(rng), 0.03 * u(rng), 0.04 * u(rng));
    r.axis = Vec3(0.1 * u(rng), 0.1 * u(rng), -1.0).normalized();
    r.max_thrust *= 1.0 + 0.2 * u(rng);
    r.torque_ratio *= 1.0 + 0.2 * u(rng);
    r.thrust_coefficient *= 1.0 + 0.2 * u(rng);
    r.time_constant_down = 1.5 * r.time_constant;
  }
  c.reaction_from_command = true;
  c.aero.rotor_drag = 1.2e-4;
  c.aero.induced_inflow = 2.3e-4;
  c.aero.translational_lift = 3.4e-3;
  c.aero.flapping = 1e-5;
  c.aero.frame_drag = Vec3(0.005, 0.006, 0.01);
  vehicles.push_back(c);
  VehicleModel c2 = c;
  c2.motor = MotorModel::kThrustLag;
  vehicles.push_back(c2);
  DisturbanceParams dist;  // linear drag c (w - v) (the paper's d_f) on top
  for (const VehicleModel& v : vehicles) {
    const Plant plant(v, dist);
    const int n = v.rotor_count();
    o << "vehicle " << n << ' ' << (v.motor == MotorModel::kRotorSpeed ? 1 : 0) << ' '
      << (v.reaction_from_command ? 1 : 0) << '\n';
    o << "mass " << v.mass << ' ' << v.gravity << ' '
      << std::get<LinearDrag>(dist.model).linear_coefficient << '\n';
    write_vec(o, "inertia", v.inertia.data(), 9);
    const double aero[7] = {v.aero.rotor_drag,    v.aero.induced_inflow, v.aero.translational_lift,
                            v.aero.flapping,      v.aero.frame_drag.x(), v.aero.frame_drag.y(),
                            v.aero.frame_drag.z()};
    write_vec(o, "aero", aero, 7);
    for (const RotorParams& r : v.rotors) {
      const double row[13] = {r.position.x(),       r.position.y(), r.position.z(), r.axis.x(),
                              r.axis.y(),           r.axis.z(),     double(r.spin), r.torque_ratio,
                              r.thrust_coefficient, r.max_thrust,   r.min_thrust,   r.time_constant,
                              r.tau_down()};
      write_vec(o, "rotor", row, 13);
    }
    for (int k = 0; k < 20; ++k) {
      State x = random_state(rng, plant, 1.0);
      for (int i = 0; i < n; ++i)
        x[static_cast<size_t>(13 + i)] = v.motor == MotorModel::kRotorSpeed
                                             ? 900.0 * (0.3 + 0.7 * (0.5 + 0.5 * u(rng)))
                                             : 8.0 * (0.5 + 0.5 * u(rng));
      const ActuatorInput in{15.0 + 10.0 * u(rng), Vec3(u(rng), u(rng), 0.2 * u(rng))};
      const Vec3 wind(5.0 * u(rng), 5.0 * u(rng), u(rng));
      const RotorVector cmd = plant.rotor_thrust_commands(in);
      State dx(x.size());
      plant.derivative(x, in, wind, dx);
      write_vec(o, "state", x.data(), static_cast<int>(x.size()));
      const double input[4] = {in.thrust, in.torque.x(), in.torque.y(), in.torque.z()};
      write_vec(o, "input", input, 4);
      write_vec(o, "wind", wind.data(), 3);
      write_vec(o, "command", cmd.data(), n);
      write_vec(o, "derivative", dx.data(), static_cast<int>(dx.size()));
    }
  }
  ASSERT_TRUE(o.good());
}

// ---------------------------------------------------------------------------------------------
// Export of an open-loop flight of the Hummingbird for scripts/compare_rotorpy.py.

TEST(HummingbirdExport, OpenLoop) {
  // RotorPy's AscTec Hummingbird (rotorpy/vehicles/hummingbird_params.py), converted from its
  // FLU/up frames to FRD/NED (x kept, y and z negated; same rotor spins: its r2, r4 are this
  // model's ccw rotors 0, 1). Rotor-speed model, every aerodynamic term RotorPy has on.
  const char* path = std::getenv("DOBIBS_HUMMINGBIRD_EXPORT");
  if (!path) GTEST_SKIP() << "DOBIBS_HUMMINGBIRD_EXPORT not set (scripts/compare_rotorpy.py)";
  VehicleModel v;
  v.mass = 0.5;
  v.gravity = 9.81;
  v.inertia = Vec3(3.65e-3, 3.68e-3, 7.03e-3).asDiagonal();
  const double a = 0.17 * 0.70710678118;  // RotorPy's rotor_pos (11-digit 1/sqrt 2)
  RotorParams r;
  r.thrust_coefficient = 5.57e-06;
  r.torque_ratio = 1.36e-07 / 5.57e-06;
  r.max_thrust = 5.57e-06 * 1500.0 * 1500.0;
  r.time_constant = 0.005;
  v.rotors = layout_rotors(RotorLayout::kQuadX, 0.17, r);
  const Vec3 pos[4] = {{a, a, 0}, {-a, -a, 0}, {a, -a, 0}, {-a, a, 0}};
  for (int i = 0; i < 4; ++i) v.rotors[static_cast<size_t>(i)].position = pos[i];
  v.motor = MotorModel::kRotorSpeed;
  v.aero.rotor_drag = 1.19e-04;
  v.aero.induced_inflow = 2.32e-04;
  v.aero.translational_lift = 3.39e-3;
  v.aero.frame_drag = Vec3(0.5e-2, 0.5e-2, 1e-2);
  const Plant plant(v, no_disturbance());
  // Rotor speed commands near hover (469 rad/s) but unequal: the vehicle rolls, pitches and
  // yaws while it drifts through a wind.
  const double w_cmd[4] = {480.0, 470.0, 455.0, 490.0};
  RotorVector f_cmd(4);
  for (int i = 0; i < 4; ++i) f_cmd[i] = r.thrust_coefficient * w_cmd[i] * w_cmd[i];
  const Vec3 wind(2.0, -1.0, 0.5);
  State x(17);
  plant.make_state(Vec3(0.0, 0.0, -1.0), Vec3(1.0, 0.5, -0.3),
                   rotation_from_euler_zyx(Vec3(0.05, -0.1, 0.3)), Vec3(0.1, -0.2, 0.3), {}, x);
  const double w0[4] = {460.0, 470.0, 480.0, 465.0};
  for (int i = 0; i < 4; ++i) x[static_cast<size_t>(13 + i)] = w0[i];
  std::ofstream o(path);
  o.precision(17);
  o << "wind " << wind.transpose() << "\ncommand";
  for (double w : w_cmd) o << ' ' << w;
  o << '\n';
  const double h = 1e-5;
  State k1(17), k2(17), k3(17), k4(17), t(17);
  auto f = [&](const State& s, State& d) { plant.derivative_rotor_commands(s, f_cmd, wind, d); };
  for (int step = 0; step <= 200000; ++step) {
    if (step % 1000 == 0) {
      o << "sample " << step * h;
      for (double xi : x) o << ' ' << xi;
      o << '\n';
    }
    f(x, k1);
    for (size_t i = 0; i < 17; ++i) t[i] = x[i] + 0.5 * h * k1[i];
    f(t, k2);
    for (size_t i = 0; i < 17; ++i) t[i] = x[i] + 0.5 * h * k2[i];
    f(t, k3);
    for (size_t i = 0; i < 17; ++i) t[i] = x[i] + h * k3[i];
    f(t, k4);
    for (size_t i = 0; i < 17; ++i) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
  ASSERT_TRUE(o.good());
}
