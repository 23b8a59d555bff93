// "The authors' code as flown" wrapper (sitl/authors_code.hpp) against hand-computed cases, the
// per-rotor plant input, the replica's ideal allocation and one-step latency.
#include <gtest/gtest.h>

#include <cmath>

#include "dobibs/core/dobibs_controller.hpp"
#include "dobibs/core/plant.hpp"
#include "dobibs/sitl/authors_code.hpp"
#include "dobibs/sitl/replica.hpp"

using namespace dobibs;
using namespace dobibs::sitl;

namespace {

const Vec3 kPd(0.0, 0.0, -1.0);

std::unique_ptr<DobibsController> law(bool integral, bool observer, double u0 = 15.7) {
  DobibsModel model;  // m 1.6, g 9.81
  return std::make_unique<DobibsController>(integral, observer, BacksteppingGains{}, model,
                                            YawParams{}, ControllerClamps{}, u0, -1e300);
}

std::unique_ptr<Trajectory> hover() { return std::make_unique<Hover>(HoverParams{kPd}); }

Measurement at(const Vec3& p, const Vec3& v = Vec3::Zero(), const Mat3& R = Mat3::Identity(),
               const Vec3& w = Vec3::Zero()) {
  return {p, v, R, w};
}

AuthorsCodeParams code2019() { return sitl_preset_2019().code; }

}  // namespace

// Off: one call is the simulator's sampled tick (evaluate at the stored state, output it,
// forward Euler over dt).
TEST(AuthorsCode, OffIsTheSampledTick) {
  auto ref_law = law(true, true);
  AuthorsCodeLaw w(law(true, true), hover(), AuthorsCodeParams{}, 0.5, 1.6);
  const Measurement y = at(kPd + Vec3(0.1, -0.2, 0.05), Vec3(0.3, 0.1, -0.2));
  w.init(0.0, y);
  std::vector<double> x(7), xd(7);
  ref_law->initial_state(0.0, y, x);
  const auto ref = Hover(HoverParams{kPd});
  for (int k = 0; k < 3; ++k) {
    const double t = 0.02 * k, dt = 0.02 + 0.001 * k;
    ControlCommand cmd;
    BacksteppingLog log;
    ref_law->evaluate_terms(y, ref.evaluate(t), x, xd, cmd, &log);
    const AuthorsCodeOutput out = w.step(t, dt, y);
    EXPECT_EQ(out.u, cmd.thrust);
    EXPECT_EQ(out.omega_dot, log.omega_dot);
    EXPECT_FALSE(out.thrust_normalised.has_value());
    for (int i = 0; i < 7; ++i) x[i] += dt * xd[i];
    for (int i = 0; i < 7; ++i) EXPECT_EQ(w.state()[i], x[i]) << i;
  }
}

// 2019 (§1.2): the law sees delta1 = dt e and u from the previous loop; u_k = dt u'_k; after
// the loop delta1 and the u integrator are zero.
TEST(AuthorsCode, History2019ResetsAfterUse) {
  AuthorsCodeParams p = code2019();
  p.dhat_clamp.reset();
  p.z_stop.reset();
  AuthorsCodeLaw w(law(true, false), hover(), p, 0.0, 1.6);
  const Vec3 e(0.1, -0.2, 0.05);
  const Measurement y = at(kPd + e);
  w.init(0.0, y);
  const double dt1 = 0.02, dt2 = 0.025;
  const AuthorsCodeOutput o1 = w.step(0.0, dt1, y);
  EXPECT_NEAR((w.log_vec3("delta1") - dt1 * e).norm(), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(w.log_scalar("u"), o1.u);
  // First loop: the integrator held u0 = 15.7, so u_0 = 15.7 + dt u'.
  EXPECT_NEAR(o1.u, 15.7 + dt1 * w.log_scalar("u_dot"), 1e-12);
  for (double xi : w.state()) EXPECT_EQ(xi, 0.0);
  EXPECT_DOUBLE_EQ(w.u_for_next_loop(), o1.u);
  const AuthorsCodeOutput o2 = w.step(0.02, dt2, y);
  EXPECT_NEAR((w.log_vec3("delta1") - dt2 * e).norm(), 0.0, 1e-15);  // not 2 steps' worth
  EXPECT_NEAR(o2.u, dt2 * w.log_scalar("u_dot"), 1e-12);             // from zero
}

// 2019 static hover, IBS: u'_k = 16 (m g - u_{k-1}) at the reference (k1+k2+k3+k4 = 16, m g
// with the code's 9.81), so u_k = dt 16 (m g - u_{k-1}) contracts to 16 dt m g / (1 + 16 dt)
// = 3.805 N at dt = 20 ms (docs/sitl-code-as-flown.md §1.2), not 15.7 N.
TEST(AuthorsCode, History2019FixedPointOfTheThrustState) {
  AuthorsCodeLaw w(law(true, false), hover(), code2019(), 0.0, 1.6);
  const Measurement y = at(kPd);
  w.init(0.0, y);
  AuthorsCodeOutput o;
  for (int k = 0; k < 60; ++k) o = w.step(0.02 * k, 0.02, y);
  const double mg = 1.6 * 9.81, a = 16.0 * 0.02;
  EXPECT_NEAR(o.u, a * mg / (1.0 + a), 1e-9);
  EXPECT_NEAR(o.u, 3.805, 5e-4);
}

// 2019 static hover, DOB-IBS: the observer sees the "disturbance" -(m g - u) ~ -12 N, z3 runs
// down to its conditional stop at -6 N (overshooting by at most one step) and stays; then
// u* = 16 dt (m g + z3) / (1 + 16 dt) ~ 2.35 N at e = 0.
TEST(AuthorsCode, History2019ObserverSaturatesAtItsStop) {
  AuthorsCodeLaw w(law(true, true), hover(), code2019(), 0.5, 1.6);
  const Measurement y = at(kPd);
  w.init(0.0, y);
  AuthorsCodeOutput o;
  for (int k = 0; k < 3000; ++k) o = w.step(0.02 * k, 0.02, y);
  const double z3 = w.state()[5];
  EXPECT_LT(z3, -6.0);
  EXPECT_GT(z3, -6.0 - 0.02 * 0.5 * 16.0);        // one step of |z'| <= k_df (|d^| + m g)
  EXPECT_DOUBLE_EQ(w.log_vec3("d_hat").z(), z3);  // |z3| < 7: the d^ clamp is not reached
  const double mg = 1.6 * 9.81, a = 16.0 * 0.02;
  EXPECT_NEAR(o.u, a * (mg + z3) / (1.0 + a), 1e-9);
  EXPECT_NEAR(o.u, 2.35, 0.02);  // 0.32 (15.696 - 6) / 1.32 = 2.351 at z3 = -6
}

// The d^ clamp (2, 2, 7) N applies to z + k_df m v before use in the law and in z'.
TEST(AuthorsCode, DhatClampIsAppliedBeforeUse) {
  AuthorsCodeLaw w(law(true, true), hover(), code2019(), 0.5, 1.6);
  const Measurement y = at(kPd, Vec3(5.0, -1.0, 10.0));  // k m v = (4, -0.8, 8)
  w.init(0.0, y);
  w.step(0.0, 0.02, y);
  EXPECT_DOUBLE_EQ(w.log_vec3("d_hat").x(), 2.0);
  EXPECT_NEAR(w.log_vec3("d_hat").y(), -0.8, 1e-15);
  EXPECT_DOUBLE_EQ(w.log_vec3("d_hat").z(), 7.0);
}

// observer_gate (§4 table; §1.3): `active_only` (2019) before switch-on: d^ = sat(z) without the
// k_df m v term and z frozen; after set_active(true): d^ = sat(z + k_df m v) and z integrates.
// `always` (2020): d^ = z + k_df m v and z integrates in every loop. z_carry_over is z at init.
TEST(AuthorsCode, ObserverGateAndZCarryOver) {
  const Vec3 zc(1.0, -0.5, 4.0), v(0.4, -0.2, 0.6);  // k m v = (0.32, -0.16, 0.48)
  const Measurement y = at(kPd + Vec3(0.1, -0.1, 0.2), v);
  AuthorsCodeParams p = code2019();
  ASSERT_EQ(p.observer_gate, AuthorsCodeParams::ObserverGate::kActiveOnly);
  ASSERT_EQ(sitl_preset_2020().code.observer_gate, AuthorsCodeParams::ObserverGate::kAlways);
  p.z_carry_over = zc;
  AuthorsCodeLaw w(law(true, true), hover(), p, 0.5, 1.6);
  w.init(0.0, y);
  EXPECT_EQ(Vec3(w.state()[3], w.state()[4], w.state()[5]), zc);
  w.set_active(false);
  for (int k = 0; k < 5; ++k) {
    w.step(0.02 * k, 0.02, y);
    EXPECT_EQ(Vec3(w.state()[3], w.state()[4], w.state()[5]), zc);  // frozen
    EXPECT_NEAR((w.log_vec3("d_hat") - zc).norm(), 0.0, 1e-15);     // no k_df m v, |zc| < clamp
  }
  w.set_active(true);
  w.step(0.1, 0.02, y);
  const Vec3 kmv = 0.5 * 1.6 * v;
  EXPECT_NEAR((w.log_vec3("d_hat") - (zc + kmv)).norm(), 0.0, 1e-14);
  EXPECT_GT(std::abs(w.state()[5] - zc.z()), 1e-3);  // z moves once active

  // `always`: the same hover loops integrate z, and d^ carries k_df m v.
  p.observer_gate = AuthorsCodeParams::ObserverGate::kAlways;
  AuthorsCodeLaw a(law(true, true), hover(), p, 0.5, 1.6);
  a.init(0.0, y);
  a.set_active(false);
  a.step(0.0, 0.02, y);
  EXPECT_NEAR((a.log_vec3("d_hat") - (zc + kmv)).norm(), 0.0, 1e-14);
  EXPECT_GT(std::abs(a.state()[5] - zc.z()), 1e-3);

  // Code-as-flown off: the paper's law starts at z = 0 whatever z_carry_over says.
  AuthorsCodeParams off;
  off.z_carry_over = zc;
  AuthorsCodeLaw o(law(true, true), hover(), off, 0.5, 1.6);
  o.init(0.0, y);
  EXPECT_EQ(o.state()[5], 0.0);
}

// integrator_reset before switch-on (§4 table): 2019's per-loop reset acts in active loops only
// (in hover delta1 integrates: after n loops it is n dt e); 2020's resets delta1 = 0, z = 0,
// u = u_switch_on before every non-active loop (after each: delta1 = dt e, u = u0 + dt u').
TEST(AuthorsCode, IntegratorResetBeforeSwitchOn) {
  const Vec3 e(0.1, -0.2, 0.05);
  const Measurement y = at(kPd + e, Vec3(0.1, 0.0, 0.0));
  AuthorsCodeLaw w19(law(true, true), hover(), code2019(), 0.5, 1.6);
  w19.init(0.0, y);
  w19.set_active(false);
  for (int k = 0; k < 4; ++k) w19.step(0.02 * k, 0.02, y);
  EXPECT_NEAR((Vec3(w19.state()[0], w19.state()[1], w19.state()[2]) - 4 * 0.02 * e).norm(), 0.0,
              1e-15);
  w19.set_active(true);
  w19.step(0.08, 0.02, y);
  EXPECT_EQ(Vec3(w19.state()[0], w19.state()[1], w19.state()[2]), Vec3::Zero());  // reset after use

  AuthorsCodeLaw w20(law(true, true, 15.7), hover(), sitl_preset_2020().code, 0.5, 1.6);
  w20.init(0.0, y);
  w20.set_active(false);
  // Every hover loop starts again from the switch-on state: the same as a fresh law's first
  // (active) loop, which is itself one step from (0, 0, 15.7).
  for (int k = 0; k < 4; ++k) {
    const AuthorsCodeOutput o = w20.step(0.02 * k, 0.02, y);
    AuthorsCodeLaw fresh(law(true, true, 15.7), hover(), sitl_preset_2020().code, 0.5, 1.6);
    fresh.init(0.0, y);
    const AuthorsCodeOutput of = fresh.step(0.02 * k, 0.02, y);
    EXPECT_EQ(w20.state(), fresh.state());
    EXPECT_EQ(o.u, of.u);
  }
  EXPECT_NEAR((Vec3(w20.state()[0], w20.state()[1], w20.state()[2]) - 0.02 * e).norm(), 0.0, 1e-15);
  EXPECT_NE(w20.state()[6], 15.7);
}

// §1.5: F = u_k + 4 (8.1 e_z + 4.5 e_v,z + 4.5 I_z) with I_z = dt e_z after the reset, and
// n = (F - 15.68)/110 + 0.63 (the output path clamps it later).
TEST(AuthorsCode, Pid2019Thrust) {
  AuthorsCodeLaw w(law(true, false), hover(), code2019(), 0.0, 1.6);
  const Measurement y = at(kPd + Vec3(0, 0, 0.1), Vec3(0, 0, -0.2));
  w.init(0.0, y);
  w.step(0.0, 0.02, y);
  const AuthorsCodeOutput o = w.step(0.02, 0.025, y);
  const double F = o.u + 4.0 * (8.1 * 0.1 + 4.5 * -0.2 + 4.5 * 0.025 * 0.1);
  ASSERT_TRUE(o.thrust_normalised.has_value());
  EXPECT_NEAR(*o.thrust_normalised, (F - 15.68) / 110.0 + 0.63, 1e-14);
}

// §1.7 by hand: R = I, e = (0.1, 0.2, 0), e_v = 0, omega1 0.1 -> 0.2 over dt = 0.02:
// D_1 = 0.008 (0.1 - 0.2)/0.02 = -0.04; eb = (0.3, 0.6, 0), ev = 0.2 eb = (0.06, 0.12, 0);
// I = dt (eb_y, eb_x, psi) = (0.012, 0.006, 0); W = (0.132, 0.066, omega3 = 0).
TEST(AuthorsCode, TorqueExtras2019ByHand) {
  TorqueExtras2019 x;
  const Vec3 e(0.1, 0.2, 0.0);
  const Vec3 first = x.step(0.02, Mat3::Identity(), e, Vec3::Zero(), Vec3(0.1, 0, 0), true);
  EXPECT_NEAR(first.x(), -0.007 * 0.132, 1e-15);  // no D on the first loop
  const Vec3 tau = x.step(0.02, Mat3::Identity(), e, Vec3::Zero(), Vec3(0.2, 0, 0), true);
  EXPECT_NEAR(tau.x(), -0.04 - 0.007 * 0.132, 1e-15);
  EXPECT_NEAR(tau.y(), 0.025 * 0.066, 1e-15);
  EXPECT_NEAR(tau.z(), 0.0, 1e-15);
  // Clamps: D_2 at 0.65, W at 0.7, and the integral freezes while W_prev > 0.5 pushes outward.
  TorqueExtras2019 c;
  c.step(0.02, Mat3::Identity(), Vec3(0, 10, 0), Vec3(0, 2, 0), Vec3::Zero(), false);
  const Vec3 t2 =
      c.step(0.02, Mat3::Identity(), Vec3(0, 10, 0), Vec3(0, 2, 0), Vec3(0, -5, 0), false);
  EXPECT_NEAR(t2.y(), 0.65 + 0.025 * std::min(0.7, c.W_prev.y()), 1e-15);
  EXPECT_NEAR(t2.x(), -0.007 * 0.7, 1e-15);
  EXPECT_NEAR(c.I.x(), 0.02 * 30.0, 1e-15);  // second update frozen: W_prev_0 = 3.6 > 0.5
}

// §0 yaw law: level, psi = 0.1, omega3 = 0.2: -1.5*0.2 - 0.1 - 2.3 (0.2 + 1.5*0.1) = -1.205;
// a tilted case against the formula evaluated independently (Python, double precision).
TEST(AuthorsCode, AuthorsYawLaw) {
  const Mat3 R = rotation_from_euler_zyx(Vec3(0.0, 0.0, 0.1));
  EXPECT_NEAR(authors_yaw_acceleration(R, Vec3(0, 0, 0.2), 0.0, 1.5, 2.3), -1.205, 1e-12);
  const Mat3 R2 = rotation_from_euler_zyx(Vec3(0.2, 0.1, 0.1));
  EXPECT_NEAR(authors_yaw_acceleration(R2, Vec3(0.1, -0.2, 0.3), 0.5, 1.5, 2.3),
              -1.6792248102892553, 1e-12);
}

// The output path with the code's outputs: the extra torque is added before the clamp, the
// thrust override is clamped to [0.25, 0.70].
TEST(AuthorsCode, OutputPathWithExtrasAndThrustOverride) {
  OutputPathParams p;
  const MixerInput m = output_path(p, 15.7, Vec3(1.0, 0.0, 0.0), Vec3(0.2, 0.01, 0.0), 0.9);
  EXPECT_DOUBLE_EQ(m.roll, 0.21);  // 0.01 + 0.2 clamped at 0.21
  EXPECT_DOUBLE_EQ(m.pitch, 0.01);
  EXPECT_DOUBLE_EQ(m.thrust, 0.70);
  const MixerInput n = output_path(p, 15.7, Vec3::Zero(), Vec3::Zero(), std::nullopt);
  EXPECT_DOUBLE_EQ(n.thrust, 0.51);
}

// Per-rotor input: the same as the (thrust, torque) input whose allocation it is; saturated
// to [0, T_max]; the reaction-from-command option takes yaw torque from the command.
TEST(PlantRotorInput, MatchesAllocatedInputAndSaturates) {
  ActuatorParams act;
  Plant plant(VehicleParams{}, act, DisturbanceParams{});
  std::vector<double> x(17), d1(17), d2(17);
  const ActuatorInput in{15.0, Vec3(0.1, -0.05, 0.01)};
  plant.make_state(Vec3(0, 0, -1), Vec3(0.1, 0, 0), Mat3::Identity(), Vec3(0.1, 0.2, 0.3),
                   ActuatorInput{14.0, Vec3::Zero()}, x);
  plant.derivative(x, in, Vec3::Zero(), d1);
  plant.derivative_rotors(x, plant.rotor_commands(in), Vec3::Zero(), d2);
  for (int i = 0; i < 17; ++i) EXPECT_EQ(d1[i], d2[i]) << i;
  PlantOutputs out;
  plant.derivative_rotors(x, Vec4(9.0, -1.0, 3.0, 3.0), Vec3::Zero(), d2, &out);
  EXPECT_EQ(out.rotor_command, Vec4(7.75, 0.0, 3.0, 3.0));
  act.reaction_from_command = true;
  Plant jm(VehicleParams{}, act, DisturbanceParams{});
  jm.derivative_rotors(x, Vec4(7.0, 7.0, 1.0, 1.0), Vec3::Zero(), d2, &out);
  const double c = 0.05 / 7.75;
  EXPECT_NEAR(out.torque.z(), c * (7.0 + 7.0 - 1.0 - 1.0), 1e-15);
}

// The ideal allocation: the 4w mixer's per-unit torques on this plant
// (docs/implementation-facts.md, "The mixer": roll ~3.08, pitch ~1.82, yaw ~0.20 N m), allocated
// exactly by the plant's x geometry.
TEST(SitlReplica, IdealAllocationUsesTheMixersUnitTorques) {
  SitlPipelineParams pp;
  pp.allocation = SitlPipelineParams::Allocation::kIdeal;
  SitlPipeline pipe(pp, 1, [](double, double, const SitlEstimate&) {
    return SitlControl(15.7, Vec3(5.0, -3.0, 1.0));
  });
  EXPECT_NEAR(pipe.mixer_unit_torque().x(), 3.08, 0.01);
  EXPECT_NEAR(pipe.mixer_unit_torque().y(), 1.82, 0.01);
  EXPECT_NEAR(pipe.mixer_unit_torque().z(), 0.20, 1e-12);
  SensorTruth truth;
  truth.p_N = kPd;
  pipe.init(0.0, truth);
  for (double t = pipe.next_event_time(); t < 0.2; t = pipe.next_event_time())
    pipe.advance(t, truth);
  const Mixer m(0.165, 0.05 / 7.75);
  const Vec4 w = m.wrench(pipe.rotor_thrusts());
  const MixerInput& in = pipe.mixer_input();
  EXPECT_NEAR(w[0], 31.0 * in.thrust, 1e-12);
  EXPECT_NEAR(w[1], pipe.mixer_unit_torque().x() * in.roll, 1e-12);
  EXPECT_NEAR(w[2], pipe.mixer_unit_torque().y() * in.pitch, 1e-12);
  EXPECT_NEAR(w[3], pipe.mixer_unit_torque().z() * in.yaw, 1e-12);
  EXPECT_DOUBLE_EQ(in.roll, 0.05);  // 0.01 * 5
  EXPECT_DOUBLE_EQ(in.pitch, -0.03);
}

// jMAVSim's step order: the command the output module holds at step k reaches the plant at
// step k + 1 (4 ms later); without the latency option, at once.
TEST(SitlReplica, OneStepLatency) {
  for (bool latency : {true, false}) {
    SitlReplicaParams p;
    p.enabled = true;
    p.pipeline.estimator_truth = true;
    p.one_step_latency = latency;
    SitlReplica r(p, 3, law(false, false), hover(), 0.0, 1.6);
    SensorTruth truth;
    truth.p_N = kPd + Vec3(0, 0, 0.2);  // 20 cm low: the law asks for more thrust
    r.init(0.0, truth);
    const Vec4 hover_cmd = r.rotor_commands();
    double t_pipe = -1, t_plant = -1;
    for (double t = r.next_event_time(); t < 0.2; t = r.next_event_time()) {
      r.advance(t, truth);
      if (t_pipe < 0 && r.pipeline().rotor_thrusts() != hover_cmd) t_pipe = t;
      if (t_plant < 0 && r.rotor_commands() != hover_cmd) t_plant = t;
    }
    ASSERT_GT(t_pipe, 0.0);
    // The output tick is off the 4 ms grid: the plant sees it at the second step after it.
    if (latency) {
      EXPECT_GT(t_plant, t_pipe + 0.004 - 1e-9);
      EXPECT_LE(t_plant, t_pipe + 0.008 + 1e-9);
    } else {
      EXPECT_DOUBLE_EQ(t_plant, t_pipe);
    }
  }
}

// The presets' output module in the running pipeline: periods 20-25 ms in whole milliseconds
// (uniform jitter of std 5 ms / sqrt(12), then stochastic rounding to 1 ms): mean 22.5 ms and
// variance (5 ms)^2/12 + E[f (1 - f)] (1 ms)^2 = 2.083e-6 + 1.667e-7 s^2 (std 1.5 ms). Over 60 s,
// n ~ 2667 periods: the mean's standard error is 2.9e-5 s and the std's ~2e-5 s; tolerances 4x.
TEST(SitlReplica, OutputClockJitterInTheRunningPipeline) {
  SitlReplicaParams p = sitl_preset_2019();
  p.pipeline.estimator_truth = true;
  SitlReplica r(p, 11, law(false, false), hover(), 0.0, 1.6);
  SensorTruth truth;
  truth.p_N = kPd;
  r.init(0.0, truth);
  for (double t = r.next_event_time(); t < 60.0; t = r.next_event_time()) r.advance(t, truth);
  const auto& st = r.pipeline().output_periods();
  ASSERT_GT(st.n, 2500);
  const double mean = st.sum / st.n;
  const double var = st.sum_sq / st.n - mean * mean;
  EXPECT_NEAR(mean, 0.0225, 1.2e-4);
  EXPECT_NEAR(std::sqrt(var), std::sqrt(25e-6 / 12.0 + 1e-6 / 6.0), 1e-4);
}
