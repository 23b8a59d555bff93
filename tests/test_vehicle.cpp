// Vehicles from geometry: the named layouts, the geometry-derived allocation (clip and
// thrust-priority, hand-computed cases), the refusal of layouts that cannot be controlled, the
// small LP behind thrust priority, and the paper's quad_x reproduced bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>

#include "dobibs/core/allocation.hpp"
#include "dobibs/core/plant.hpp"
#include "dobibs/core/vehicle.hpp"
#include "plant_test_support.hpp"

using namespace dobibs;

namespace {

RotorParams round_rotor(double f_max = 10.0, double c = 0.1) {
  RotorParams r;
  r.max_thrust = f_max;
  r.torque_ratio = c;
  return r;
}

bool bit_equal(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

std::string error_of(const std::vector<RotorParams>& rotors) {
  try {
    const Allocation a(rotors);
  } catch (const VehicleError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Layouts.

TEST(Layout, QuadXIsTheMixerBitForBit) {
  // The paper's vehicle: the geometry-derived B equals Mixer(L, c)'s matrix and inverse in
  // every bit (positions (L/sqrt 2)(+-1, +-1), torque rows -r_y, r_x, s c).
  const double L = 0.165, c = 0.05 / 7.75;
  const VehicleModel v = quad_x_vehicle(1.6, Vec3(0.03, 0.03, 0.05), 9.81, L, 7.75, 0.05, 0.005);
  const Allocation alloc(v.rotors);
  const Mixer ref(L, c);
  ASSERT_NE(alloc.mixer(), nullptr);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      EXPECT_TRUE(bit_equal(alloc.matrix()(i, j), ref.matrix()(i, j))) << i << "," << j;
      EXPECT_TRUE(bit_equal(alloc.mixer()->inverse()(i, j), ref.inverse()(i, j))) << i << "," << j;
    }
}

TEST(Layout, AnglesSpinsAndOrderArePx4s) {
  // Rotor i at L (cos phi_i, sin phi_i, 0), phi from b1 towards b2; spins as PX4's tables
  // (multi_tables.py). Checked: positions (1e-15), unit arms, exact zeros of the plus layouts,
  // spins summing to zero (no yaw at equal thrusts), the first rotor of each layout.
  struct Case {
    RotorLayout l;
    int n;
    double phi0;
    int spin0;
  };
  for (const Case& c :
       {Case{RotorLayout::kQuadX, 4, 45, 1}, Case{RotorLayout::kQuadPlus, 4, 90, 1},
        Case{RotorLayout::kHexaX, 6, 90, -1}, Case{RotorLayout::kHexaPlus, 6, 0, -1},
        Case{RotorLayout::kOctoX, 8, 22.5, -1}}) {
    SCOPED_TRACE(to_string(c.l));
    const auto rotors = layout_rotors(c.l, 0.25);
    ASSERT_EQ(static_cast<int>(rotors.size()), c.n);
    int spin_sum = 0;
    for (const auto& r : rotors) {
      EXPECT_NEAR(r.position.norm(), 0.25, 1e-15);
      EXPECT_EQ(r.position.z(), 0.0);
      EXPECT_EQ(r.axis, Vec3(0, 0, -1));
      spin_sum += r.spin;
    }
    EXPECT_EQ(spin_sum, 0);
    const double phi = c.phi0 * M_PI / 180.0;
    EXPECT_NEAR(rotors[0].position.x(), 0.25 * std::cos(phi), 1e-15);
    EXPECT_NEAR(rotors[0].position.y(), 0.25 * std::sin(phi), 1e-15);
    EXPECT_EQ(rotors[0].spin, c.spin0);
  }
  // quad_plus: exact zeros (no 6e-17 from cos(pi/2)).
  const auto plus = layout_rotors(RotorLayout::kQuadPlus, 1.0);
  EXPECT_EQ(plus[0].position, Vec3(0, 1, 0));
  EXPECT_EQ(plus[2].position, Vec3(1, 0, 0));
  // hexa_x rotor 2 at -30 deg: (sqrt 3 / 2, -1/2).
  const auto hexa = layout_rotors(RotorLayout::kHexaX, 1.0);
  EXPECT_NEAR(hexa[2].position.x(), std::sqrt(3.0) / 2.0, 2e-16);  // cos(-30 deg), 1 ulp
  EXPECT_EQ(hexa[2].position.y(), -0.5);
}

TEST(Layout, AllocationColumnsAreTheRotorWrenches) {
  // For any rotor (tilted, off-plane): B e_i = [-a_z, r x a - s c a] (closed form, 1e-15).
  std::vector<RotorParams> rotors = layout_rotors(RotorLayout::kHexaX, 0.3, round_rotor());
  rotors[1].axis = Vec3(0.1, -0.2, -1.0).normalized();
  rotors[1].position.z() = -0.05;
  rotors[4].axis = Vec3(-0.15, 0.0, -1.0).normalized();
  const Allocation a(rotors);
  for (int i = 0; i < 6; ++i) {
    const RotorParams& r = rotors[static_cast<size_t>(i)];
    const Vec3 tau = r.position.cross(r.axis) - r.spin * r.torque_ratio * r.axis;
    EXPECT_NEAR(a.matrix()(0, i), -r.axis.z(), 1e-15);
    EXPECT_LT((a.matrix().col(i).tail<3>() - tau).norm(), 1e-15) << "rotor " << i;
  }
}

// ---------------------------------------------------------------------------------------------
// Exact allocation.

TEST(Allocation, PseudoInverseRoundTripsAndIsMinimumNorm) {
  // B B^+ = I (1e-13: cond ~ 10 after scaling), B^+ w is orthogonal to the null space (the
  // minimum-norm property), and hover thrust is shared equally on symmetric layouts.
  for (auto l : {RotorLayout::kHexaX, RotorLayout::kHexaPlus, RotorLayout::kOctoX}) {
    SCOPED_TRACE(to_string(l));
    const Allocation a(layout_rotors(l, 0.2, round_rotor()));
    const Eigen::MatrixXd BBp = a.matrix() * a.pseudo_inverse();
    EXPECT_LT((BBp - Eigen::MatrixXd::Identity(4, 4)).cwiseAbs().maxCoeff(), 1e-13);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(a.matrix()), Eigen::ComputeFullV);
    const Eigen::MatrixXd N = svd.matrixV().rightCols(a.rotor_count() - 4);
    const RotorVector f = a.allocate(20.0, Vec3(0.3, -0.2, 0.05));
    EXPECT_LT((N.transpose() * Eigen::VectorXd(f)).norm(), 1e-13);
    const RotorVector fh = a.allocate(30.0, Vec3::Zero());
    for (int i = 0; i < a.rotor_count(); ++i) EXPECT_NEAR(fh[i], 30.0 / a.rotor_count(), 1e-13);
  }
}

TEST(Allocation, HexaHandCases) {
  // hexa_x with L = 1, c = 0.1: column i = [1, -sin phi_i, cos phi_i, 0.1 s_i]. A pure roll
  // torque tau_x: the minimum-norm split is f_i = -sin(phi_i) tau_x / sum(sin^2) = ... with
  // sum sin^2 phi = 1 + 1 + 4 (1/4) = 3: f = tau_x / 3 (-1, 1, 1/2, -1/2, -1/2, 1/2).
  const Allocation a(layout_rotors(RotorLayout::kHexaX, 1.0, round_rotor()));
  const RotorVector f = a.allocate(0.0, Vec3(3.0, 0.0, 0.0));
  RotorVector expected(6);
  expected << -1.0, 1.0, 0.5, -0.5, -0.5, 0.5;
  EXPECT_LT((f - expected).cwiseAbs().maxCoeff(), 1e-13);
  // Pure yaw: f_i = s_i tau_z / (6 c): tau_z = 0.6 -> +-1.
  const RotorVector g = a.allocate(0.0, Vec3(0.0, 0.0, 0.6));
  RotorVector ey(6);
  ey << -1.0, 1.0, -1.0, 1.0, 1.0, -1.0;
  EXPECT_LT((g - ey).cwiseAbs().maxCoeff(), 1e-13);
}

// ---------------------------------------------------------------------------------------------
// Controllability.

TEST(Controllability, RefusesLayoutsThatCannotProduceEveryTorque) {
  // Every rotor spinning the same way: yaw only together with thrust.
  auto same = layout_rotors(RotorLayout::kQuadX, 0.2, round_rotor());
  for (auto& r : same) r.spin = 1;
  std::string e = error_of(same);
  EXPECT_NE(e.find("cannot produce independent"), std::string::npos) << e;
  EXPECT_NE(e.find("yaw"), std::string::npos) << e;
  EXPECT_NE(e.find("same way"), std::string::npos) << e;
  // All rotors on the b1 axis: no roll torque.
  auto line = layout_rotors(RotorLayout::kQuadX, 0.2, round_rotor());
  for (auto& r : line) r.position.y() = 0.0;
  e = error_of(line);
  EXPECT_NE(e.find("roll"), std::string::npos) << e;
  // Every rotor at the centre of mass: neither roll nor pitch.
  auto centre = layout_rotors(RotorLayout::kHexaX, 0.2, round_rotor());
  for (auto& r : centre) r.position.setZero();
  EXPECT_NE(error_of(centre).find("singular"), std::string::npos);
  // Rank 4 but no zero torque at a positive thrust: every rotor ahead of the centre of mass
  // (quad_x shifted forward by more than its half-width): pitch torque > 0 whenever T > 0.
  auto ahead = layout_rotors(RotorLayout::kQuadX, 0.2, round_rotor());
  for (auto& r : ahead) r.position.x() += 0.2;
  e = error_of(ahead);
  EXPECT_NE(e.find("no positive thrust"), std::string::npos) << e;
  // Counts.
  EXPECT_NE(error_of(std::vector<RotorParams>(3)).find("expected 4 to 12"), std::string::npos);
  EXPECT_NE(error_of(std::vector<RotorParams>(13)).find("got 13"), std::string::npos);
  // The regular layouts pass.
  for (auto l : {RotorLayout::kQuadX, RotorLayout::kQuadPlus, RotorLayout::kHexaX,
                 RotorLayout::kHexaPlus, RotorLayout::kOctoX})
    EXPECT_EQ(error_of(layout_rotors(l, 0.2, round_rotor())), "") << to_string(l);
}

TEST(Controllability, CheckVehicleNamesTheField) {
  VehicleModel v = quad_x_vehicle(1.6, Vec3(0.03, 0.03, 0.05), 9.81, 0.165, 7.75, 0.05, 0.005);
  EXPECT_NO_THROW(check_vehicle(v));
  auto expect = [](VehicleModel m, const std::string& what) {
    try {
      check_vehicle(m);
      ADD_FAILURE() << "accepted; expected an error containing '" << what << "'";
    } catch (const VehicleError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  VehicleModel m = v;
  m.inertia(0, 1) = 0.01;  // not symmetric
  expect(m, "symmetric");
  m = v;
  m.inertia = Vec3(0.03, -0.01, 0.05).asDiagonal();
  expect(m, "positive definite");
  m = v;
  m.inertia(0, 1) = m.inertia(1, 0) = 0.04;  // symmetric, indefinite (0.03 - 0.04 < 0)
  expect(m, "positive definite");
  m = v;
  m.rotors[2].axis = Vec3(0, 0, -2);
  expect(m, "rotors[2].axis");
  m = v;
  m.rotors[1].spin = 0;
  expect(m, "rotors[1].spin");
  m = v;
  m.rotors[3].min_thrust = 8.0;
  expect(m, "rotors[3].min_thrust");
  m = v;
  m.motor = MotorModel::kRotorSpeed;  // k_f unknown
  expect(m, "rotors[0].thrust_coefficient");
  m = v;
  m.mass = 4.0;  // 39 N > 4 x 7.75 N
  expect(m, "cannot lift");
  m = v;
  m.mass = 3.0;  // 29.4 N of 31: hovers, but no roll authority margin beyond ... still positive
  EXPECT_NO_THROW(check_vehicle(m));
}

// ---------------------------------------------------------------------------------------------
// Control authority.

TEST(Allocation, AuthorityAtHoverOfThePaperQuad) {
  // quad_x, T = m g = 15.696 N, f in [0, 7.75]: the largest roll torque with zero pitch and yaw
  // puts the left pair at 7.75 and the right pair at T/2 - 7.75 = 0.098 N:
  // tau_x = 2 a (7.75 - 0.098) with a = L / sqrt 2; yaw: 2 c (7.75 - 0.098). LP to 1e-12.
  const VehicleModel v =
      quad_x_vehicle(1.6, Vec3(0.03, 0.03, 0.05), 9.81, 0.165, 7.75, 0.05, 0.005);
  const Allocation a(v.rotors);
  const double T = 1.6 * 9.81, d = 7.75 - (T / 2.0 - 7.75);
  const double arm = 0.165 / std::sqrt(2.0), c = 0.05 / 7.75;
  const ControlAuthority ca = a.authority(T);
  EXPECT_NEAR(ca.torque_max.x(), 2.0 * arm * d, 1e-12);
  EXPECT_NEAR(ca.torque_min.x(), -2.0 * arm * d, 1e-12);
  EXPECT_NEAR(ca.torque_max.y(), 2.0 * arm * d, 1e-12);
  EXPECT_NEAR(ca.torque_max.z(), 2.0 * c * d, 1e-12);
  EXPECT_NEAR(ca.torque_min.z(), -2.0 * c * d, 1e-12);
  EXPECT_NEAR(a.zero_torque_thrust_min(), 0.0, 1e-12);
  EXPECT_NEAR(a.zero_torque_thrust_max(), 31.0, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Thrust priority for any layout.

TEST(ThrustPriorityN, HexaYawIsCutFirstHandCase) {
  // hexa_x, L = 1, c = 0.1, f in [0, 10]; T = 30 (5 per rotor). The largest yaw torque with no
  // roll/pitch puts the ccw rotors (1, 3, 4) at 10 and the cw ones at 0: tau_z = 0.1 x 30 = 3
  // (their roll and pitch cancel). A demand of 5 is cut to k = 3/5: f = (0, 10, 0, 10, 10, 0).
  const Allocation a(layout_rotors(RotorLayout::kHexaX, 1.0, round_rotor()));
  const RotorVector f = a.allocate_thrust_priority(30.0, Vec3(0.0, 0.0, 5.0));
  RotorVector e(6);
  e << 0.0, 10.0, 0.0, 10.0, 10.0, 0.0;
  EXPECT_LT((f - e).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((a.wrench(f) - Vec4(30.0, 0.0, 0.0, 3.0)).cwiseAbs().maxCoeff(), 1e-9);
  // With a roll demand of 1 N m kept first: every unit of roll costs 2 units of (sum ccw -
  // sum cw) (lower rotors 3, 4 and raise 2, 5 by 1/2 each), so tau_z = 0.1 (30 - 2) = 2.8.
  const RotorVector g = a.allocate_thrust_priority(30.0, Vec3(1.0, 0.0, 5.0));
  EXPECT_LT((a.wrench(g) - Vec4(30.0, 1.0, 0.0, 2.8)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_TRUE((g.array() >= 0.0).all() && (g.array() <= 10.0).all());
}

TEST(ThrustPriorityN, HexaThrustAndRollHandCases) {
  const Allocation a(layout_rotors(RotorLayout::kHexaX, 1.0, round_rotor()));
  // Beyond 6 f_max: all rotors at 10, torques dropped; below zero: all at 0.
  EXPECT_LT((a.allocate_thrust_priority(70.0, Vec3(1.0, 1.0, 0.1)) - RotorVector::Constant(6, 10.0))
                .cwiseAbs()
                .maxCoeff(),
            1e-12);
  EXPECT_LT(a.allocate_thrust_priority(-5.0, Vec3(1.0, 1.0, 0.1)).cwiseAbs().maxCoeff(), 1e-12);
  // Unsaturated: the exact (minimum-norm) allocation, bit for bit.
  const Vec3 tau(0.5, -0.4, 0.05);
  EXPECT_EQ(a.allocate_thrust_priority(30.0, tau), a.allocate(30.0, tau));
  // Roll beyond reach at T = 30. The largest roll torque with zero pitch and yaw: rotor 1
  // (roll arm +1) at 10, rotor 0 (-1) at 0; zero pitch and yaw then force f2 = f3 + 5,
  // f5 = f4 + 5 and f3 + f4 = 5, so tau_x = 10 + 0.5 (f2 - f3 - f4 + f5) = 15 N m.
  EXPECT_NEAR(a.authority(30.0).torque_max.x(), 15.0, 1e-9);
  const RotorVector f = a.allocate_thrust_priority(30.0, Vec3(40.0, 0.0, 0.3));
  EXPECT_LT((a.wrench(f) - Vec4(30.0, 15.0, 0.0, 0.0)).cwiseAbs().maxCoeff(), 1e-9)
      << "roll scaled to 15/40, yaw dropped";
  EXPECT_NEAR(f[1], 10.0, 1e-9);
  EXPECT_NEAR(f[0], 0.0, 1e-9);
}

TEST(ThrustPriorityN, CoaxialOctoEqualsTheQuadWithDoubledRotors) {
  // An X8 (quad_x with two identical coaxial rotors per arm, same spin) has the attainable set
  // of a quad_x whose rotors reach 2 f_max: its thrust-priority wrench must equal the Mixer's
  // with 2 f_max (an independent algorithm: ratio tests, no LP), and the nearest-to-B^+
  // distribution shares each pair equally. Random demands, 1e-9.
  auto quad = layout_rotors(RotorLayout::kQuadX, 0.165, round_rotor(7.75, 0.05 / 7.75));
  std::vector<RotorParams> x8 = quad;
  x8.insert(x8.end(), quad.begin(), quad.end());
  const Allocation a8(x8);
  const Mixer mix(0.165, 0.05 / 7.75);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uT(0.0, 70.0), ut(-4.0, 4.0), uy(-0.5, 0.5);
  int saturated = 0;
  for (int n = 0; n < 300; ++n) {
    const double T = uT(rng);
    const Vec3 tau(ut(rng), ut(rng), uy(rng));
    const RotorVector f = a8.allocate_thrust_priority(T, tau);
    const Vec4 f4 = mix.allocate_thrust_priority(T, tau, 2.0 * 7.75);
    ASSERT_TRUE((f.array() >= -1e-12).all() && (f.array() <= 7.75 + 1e-12).all());
    EXPECT_LT((a8.wrench(f) - mix.wrench(f4)).cwiseAbs().maxCoeff(), 1e-9)
        << "T " << T << " tau " << tau.transpose();
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(f[i], f[i + 4], 1e-9);
    const Vec4 exact = mix.allocate(T, tau);
    saturated += (exact.array() < 0.0).any() || (exact.array() > 15.5).any();
  }
  EXPECT_GT(saturated, 150);  // the test exercised the saturated paths
}

TEST(ThrustPriorityN, NonUniformQuadMatchesTheLp) {
  // Iris-like asymmetric arms (hover thrust not T/4 per rotor): the four-rotor ratio-test path
  // against the LP path of the same vehicle with every rotor split into two coaxial halves.
  std::vector<RotorParams> quad = layout_rotors(RotorLayout::kQuadX, 0.2, round_rotor(7.0, 0.06));
  quad[0].position = Vec3(0.13, 0.22, 0.0);
  quad[1].position = Vec3(-0.13, -0.20, 0.0);
  quad[2].position = Vec3(0.13, -0.22, 0.0);
  quad[3].position = Vec3(-0.13, 0.20, 0.0);
  const Allocation a4(quad);
  std::vector<RotorParams> halves = quad;
  for (auto& r : halves) r.max_thrust = 3.5;
  std::vector<RotorParams> x8 = halves;
  x8.insert(x8.end(), halves.begin(), halves.end());
  const Allocation a8(x8);
  EXPECT_NEAR(a4.zero_torque_thrust_max(), a8.zero_torque_thrust_max(), 1e-9);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uT(0.0, 30.0), ut(-2.0, 2.0), uy(-0.5, 0.5);
  for (int n = 0; n < 200; ++n) {
    const double T = uT(rng);
    const Vec3 tau(ut(rng), ut(rng), uy(rng));
    EXPECT_LT((a4.wrench(a4.allocate_thrust_priority(T, tau)) -
               a8.wrench(a8.allocate_thrust_priority(T, tau)))
                  .cwiseAbs()
                  .maxCoeff(),
              1e-9)
        << "T " << T << " tau " << tau.transpose();
  }
}

TEST(ThrustPriorityN, AlwaysWithinLimitsKeepsThrustAndDirection) {
  // Random demands on hexa_x and octo_x: rotors within limits; T kept when in the zero-torque
  // range; roll/pitch scaled together by s in [0, 1]; yaw by k in [0, 1], zero when s < 1.
  for (auto l : {RotorLayout::kHexaX, RotorLayout::kHexaPlus, RotorLayout::kOctoX}) {
    SCOPED_TRACE(to_string(l));
    const Allocation a(layout_rotors(l, 0.25, round_rotor(6.0, 0.02)));
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> uT(0.0, 6.0 * a.rotor_count()), ut(-3.0, 3.0),
        uy(-0.3, 0.3);
    for (int n = 0; n < 400; ++n) {
      const double T = uT(rng);
      Vec3 tau(ut(rng), ut(rng), uy(rng));
      for (int k = 0; k < 3; ++k) tau[k] += std::copysign(k < 2 ? 0.05 : 0.01, tau[k]);
      const RotorVector f = a.allocate_thrust_priority(T, tau);
      ASSERT_TRUE((f.array() >= -1e-12).all() && (f.array() <= 6.0 + 1e-12).all());
      const Vec4 w = a.wrench(f);
      ASSERT_NEAR(w[0], std::clamp(T, a.zero_torque_thrust_min(), a.zero_torque_thrust_max()),
                  1e-9);
      ASSERT_TRUE(test_support::priority_scaled(w, tau, 1e-8));
    }
  }
}

TEST(ThrustPriorityN, PaperQuadUsesTheMixerBitForBit) {
  const VehicleModel v =
      quad_x_vehicle(1.6, Vec3(0.03, 0.03, 0.05), 9.81, 0.165, 7.75, 0.05, 0.005);
  const Allocation a(v.rotors);
  const Mixer mix(0.165, 0.05 / 7.75);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uT(-5.0, 40.0), ut(-2.0, 2.0), uy(-0.3, 0.3);
  for (int n = 0; n < 1000; ++n) {
    const double T = uT(rng);
    const Vec3 tau(ut(rng), ut(rng), uy(rng));
    const RotorVector f = a.allocate_thrust_priority(T, tau);
    const Vec4 g = mix.allocate_thrust_priority(T, tau, 7.75);
    const RotorVector c = a.allocate_clip(T, tau);
    const Vec4 ge = mix.allocate(T, tau);
    for (int i = 0; i < 4; ++i) {
      ASSERT_TRUE(bit_equal(f[i], g[i]));
      ASSERT_TRUE(bit_equal(c[i], std::clamp(ge[i], 0.0, 7.75)));
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The small LP.

TEST(SmallLp, TextbookCases) {
  // max x0 + x1, x0 + 2 x1 = 4, 0 <= x <= 3: x0 = 3, x1 = 0.5, objective 3.5.
  Eigen::MatrixXd A(1, 2);
  A << 1.0, 2.0;
  SmallLpResult r = solve_small_lp(Eigen::Vector2d(1, 1), A, Eigen::VectorXd::Constant(1, 4.0),
                                   Eigen::Vector2d(0, 0), Eigen::Vector2d(3, 3));
  ASSERT_TRUE(r.feasible);
  EXPECT_NEAR(r.x[0], 3.0, 1e-12);
  EXPECT_NEAR(r.x[1], 0.5, 1e-12);
  EXPECT_NEAR(r.objective, 3.5, 1e-12);
  // Infeasible: x0 + x1 = 10 with x <= 3.
  A << 1.0, 1.0;
  r = solve_small_lp(Eigen::Vector2d(1, 0), A, Eigen::VectorXd::Constant(1, 10.0),
                     Eigen::Vector2d(0, 0), Eigen::Vector2d(3, 3));
  EXPECT_FALSE(r.feasible);
  // Degenerate (a redundant row, ties in the ratio test): max x2 with x0 + x1 + x2 = 1,
  // 2 x0 + 2 x1 + 2 x2 = 2, x0 - x1 = 0, 0 <= x <= 1: x2 = 1.
  Eigen::MatrixXd B(3, 3);
  B << 1, 1, 1, 2, 2, 2, 1, -1, 0;
  r = solve_small_lp(Eigen::Vector3d(0, 0, 1), B, Eigen::Vector3d(1, 2, 0), Eigen::Vector3d::Zero(),
                     Eigen::Vector3d::Ones());
  ASSERT_TRUE(r.feasible);
  EXPECT_NEAR(r.x[2], 1.0, 1e-12);
  EXPECT_LT((B * r.x - Eigen::Vector3d(1, 2, 0)).norm(), 1e-12);
  // Fixed variables (lo = hi) stay put.
  A << 1.0, 1.0;
  r = solve_small_lp(Eigen::Vector2d(0, 1), A, Eigen::VectorXd::Constant(1, 2.0),
                     Eigen::Vector2d(0.5, 0), Eigen::Vector2d(0.5, 5));
  ASSERT_TRUE(r.feasible);
  EXPECT_EQ(r.x[0], 0.5);
  EXPECT_NEAR(r.x[1], 1.5, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Export for the independent solve (tests/cli/allocation_lp.py).

TEST(AllocationExport, ThrustPriority) {
  const char* path = std::getenv("DOBIBS_ALLOCATION_EXPORT");
  if (!path) GTEST_SKIP() << "DOBIBS_ALLOCATION_EXPORT not set (run by tests/cli/allocation_lp.py)";
  std::ofstream o(path);
  o.precision(17);
  std::vector<std::vector<RotorParams>> layouts;
  for (auto l : {RotorLayout::kHexaX, RotorLayout::kHexaPlus, RotorLayout::kOctoX})
    layouts.push_back(layout_rotors(l, 0.25, round_rotor(6.0, 0.02)));
  // Canted, off-centre, unequal rotors with an idle thrust.
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<RotorParams> custom =
      layout_rotors(RotorLayout::kHexaX, 0.25, round_rotor(6.0, 0.02));
  for (auto& r : custom) {
    r.position += Vec3(0.03 * u(rng), 0.03 * u(rng), 0.02 * u(rng));
    r.axis = Vec3(0.1 * u(rng), 0.1 * u(rng), -1.0).normalized();
    r.max_thrust *= 1.0 + 0.2 * u(rng);
    r.min_thrust = 0.3;
  }
  layouts.push_back(custom);
  for (const auto& rotors : layouts) {
    const Allocation a(rotors);
    const int n = a.rotor_count();
    o << "layout " << n << '\n';
    for (int r = 0; r < 4; ++r) {
      o << "B";
      for (int i = 0; i < n; ++i) o << ' ' << a.matrix()(r, i);
      o << '\n';
    }
    o << "lo";
    for (int i = 0; i < n; ++i) o << ' ' << a.min_thrust()[i];
    o << "\nhi";
    for (int i = 0; i < n; ++i) o << ' ' << a.max_thrust()[i];
    o << '\n';
    std::uniform_real_distribution<double> uT(-2.0, 6.5 * n);
    for (int k = 0; k < 60; ++k) {
      const double T = uT(rng);
      const Vec3 tau(3.0 * u(rng), 3.0 * u(rng), 0.3 * u(rng));
      const RotorVector f = a.allocate_thrust_priority(T, tau);
      o << "demand " << T << ' ' << tau.transpose() << "\nresult";
      for (int i = 0; i < n; ++i) o << ' ' << f[i];
      o << '\n';
    }
  }
  ASSERT_TRUE(o.good());
}
