// The authors' procedure before switch-on (sitl/procedure.hpp): the 2019 and
// 2020 hover-mode state handling against hand computations, PX4's cascade holding the hover
// point through the replica's estimators, the time axis, and "off" leaving the replica as it was.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dobibs/core/dobibs_controller.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/sim/simulator.hpp"
#include "dobibs/sitl/authors_code.hpp"
#include "dobibs/sitl/procedure.hpp"
#include "dobibs/sitl/replica.hpp"

using namespace dobibs;
using namespace dobibs::sitl;

namespace {

const std::string kDir = DOBIBS_SOURCE_DIR;
const Vec3 kPd(0.0, 0.0, -0.85);  // the law's hover-mode p_d (docs/sitl-code-as-flown.md §0)

std::unique_ptr<DobibsController> law(bool integral, bool observer) {
  DobibsModel model;  // m 1.6, g 9.81
  return std::make_unique<DobibsController>(integral, observer, BacksteppingGains{}, model,
                                            YawParams{}, ControllerClamps{}, 15.7, -1e300);
}
std::unique_ptr<Trajectory> hover_traj() { return std::make_unique<Hover>(HoverParams{kPd}); }

struct Row {
  double t;
  Vec3 p;
  ReferenceSample ref;
  std::vector<double> state, log;
};
struct Rows final : SampleSink {
  std::vector<Row> s;
  void on_sample(const TraceSample& x) override {
    s.push_back({x.t, x.p, x.ref, {x.state.begin(), x.state.end()}, x.log});
  }
};

/// Index of a law state by name.
std::size_t state_index(const AuthorsCodeLaw& w, const std::string& name) {
  const auto n = w.law().state_names();
  for (std::size_t i = 0; i < n.size(); ++i)
    if (n[i] == name) return i;
  ADD_FAILURE() << "no state " << name;
  return 0;
}

}  // namespace

// 2019 (docs/sitl-code-as-flown.md §1.9): N hover loops at a constant e = p - p_d integrate delta1
// = N dt e and I_z = N dt e_z unclamped with z frozen (d^ = z = 0 although v != 0); the first
// active loop uses them once (delta1 = (N + 1) dt e, u_law = the hover u); from the second loop on
// the per-loop reset applies (delta1 = dt e, u_k = dt u'_k from zero).
TEST(SitlProcedure, History2019HoverAccumulationsByHand) {
  AuthorsCodeParams p = sitl_preset_2019().code;
  p.dhat_clamp.reset();
  p.z_stop.reset();
  p.torque_extras = false;
  AuthorsCodeLaw w(law(true, true), hover_traj(), p, 0.5, 1.6);
  const Vec3 e(0.02, -0.03, -0.15);  // PX4 holds (0, 0, -1): e_z = -0.15
  const Vec3 v(0.05, -0.02, 0.01);   // nonzero: d^ = z + k_df m v would differ
  const Measurement y{kPd + e, v, Mat3::Identity(), Vec3::Zero()};
  w.init(0.0, y);
  w.set_thrust_state(10.0);  // _iop's initial value (sitl-code-as-flown.md §1.2)
  const ReferenceSample ref = hold_reference(kPd);
  const int N = 50;
  const double dt = 0.024;
  double u = 10.0;
  for (int k = 0; k < N; ++k) {
    w.hover_step(-1.0 + k * dt, dt, y, ref);  // 2019 preset: observer_gate active_only
    // Unclamped Euler step of u' at the previous u: u_k = u_{k-1} + dt u'_k.
    u += dt * w.log_scalar("u_dot");
    EXPECT_NEAR(w.u_for_next_loop(), u, 1e-9 * std::abs(u) + 1e-12);
    EXPECT_NEAR(w.log_vec3("d_hat").norm(), 0.0, 1e-15) << "observer gated in hover mode";
  }
  EXPECT_NEAR((w.log_vec3("delta1") - N * dt * e).norm(), 0.0, 1e-12);
  for (const char* z : {"z_x", "z_y", "z_z"})
    EXPECT_EQ(w.state()[state_index(w, z)], 0.0);  // frozen
  // First active loop: the hover accumulations, used once.
  const AuthorsCodeOutput a1 = w.step(0.0, dt, y);
  EXPECT_NEAR((w.log_vec3("delta1") - (N + 1) * dt * e).norm(), 0.0, 1e-12);
  EXPECT_NEAR(a1.u, u + dt * w.log_scalar("u_dot"), 1e-9);
  // Thrust PID (sitl-code-as-flown.md §1.5) with I_z = (N + 1) dt e_z.
  const double Iz = (N + 1) * dt * e.z();
  const double F = a1.u + 4.0 * (8.1 * e.z() + 4.5 * v.z() + 4.5 * Iz);
  ASSERT_TRUE(a1.thrust_normalised.has_value());
  EXPECT_NEAR(*a1.thrust_normalised, (F - 15.68) / 110.0 + 0.63, 1e-12);
  // Second active loop: the reset regime.
  const AuthorsCodeOutput a2 = w.step(dt, dt, y);
  EXPECT_NEAR((w.log_vec3("delta1") - dt * e).norm(), 0.0, 1e-15);
  EXPECT_NEAR(a2.u, dt * w.log_scalar("u_dot"), 1e-12);
  const double F2 = a2.u + 4.0 * (8.1 * e.z() + 4.5 * v.z() + 4.5 * dt * e.z());
  EXPECT_NEAR(*a2.thrust_normalised, (F2 - 15.68) / 110.0 + 0.63, 1e-12);
}

// 2020 (docs/sitl-code-as-flown.md §2.2, §2.5): every hover loop resets delta1 = 0, z = 0, u = 15.7
// before the updates, so after any number of hover loops the state is one Euler step from the
// switch-on state: delta1 = dt e, u = 15.7 + dt u', z = dt z' (observer on: d^ = z + k_df m v).
TEST(SitlProcedure, History2020HoverResetsEveryLoop) {
  AuthorsCodeParams p = sitl_preset_2020().code;
  p.u_in_law = AuthorsCodeParams::ULaw::kStored;  // so that the logged u' is the one stepped
  AuthorsCodeLaw w(law(true, true), hover_traj(), p, BacksteppingGains{}.k_df, 1.6);
  const Vec3 e(0.5, 0.5, -0.15);  // PX4 holds (0.5, 0.5, -1)
  const Vec3 v(0.05, -0.02, 0.01);
  const Measurement y{kPd + e, v, Mat3::Identity(), Vec3::Zero()};
  w.init(0.0, y);
  const ReferenceSample ref = hold_reference(kPd);
  const double dt = 0.024;
  for (int k = 0; k < 40; ++k)
    w.hover_step(-1.0 + k * dt, dt, y, ref);  // 2020 preset: observer_gate always
  EXPECT_NEAR((w.log_vec3("delta1") - dt * e).norm(), 0.0, 1e-15);
  EXPECT_NEAR(w.state()[state_index(w, "u")], 15.7 + dt * w.log_scalar("u_dot"), 1e-12);
  // d^ of the last hover loop = z (= 0 after the reset) + k_df m v (the law's k_df).
  const double k_df = BacksteppingGains{}.k_df;
  EXPECT_NEAR((w.log_vec3("d_hat") - k_df * 1.6 * v).norm(), 0.0, 1e-12);
  // ... whereas without the reset (2019 handling) delta1 would hold 40 steps.
  AuthorsCodeParams q = p;
  q.integrator_reset = AuthorsCodeParams::Reset::kNone;
  AuthorsCodeLaw w2(law(true, true), hover_traj(), q, 2.0, 1.6);
  w2.init(0.0, y);
  for (int k = 0; k < 40; ++k) w2.hover_step(-1.0 + k * dt, dt, y, ref);
  EXPECT_NEAR((w2.log_vec3("delta1") - 40 * dt * e).norm(), 0.0, 1e-12);
}

// PX4's cascade alone (the authors' module's output ignored) takes off from 0.1 m above the
// ground and holds the history's hover point through LPE and attitude_estimator_q, in the
// history's wind. Tolerance: over the last 3 s before switch-on the true position stays within
// 0.15 m horizontally (0.3 m in 2019, whose wind has the paper's mean W = 15 m/s that the slow
// integrator must take up: 0.23 m measured) and 0.06 m vertically of the hover point (LPE's GPS lag
// of ~0.15 s beyond its assumed delay and the 2019 wind deviation (6, 8, 0) m/s make the hold
// imperfect; the v1.5 velocity integrator is slow, MPC_XY_VEL_I 0.02), and the climb
// (MPC_Z_VEL_MAX_UP) reaches 0.1 m of the hover altitude within 3 s.
TEST(SitlProcedure, CascadeTakesOffAndHolds) {
  for (const char* history : {"2019", "2020"}) {
    const std::string file = kDir + "/configs/sitl/" + history + ".yaml";
    const Scenario sc =
        load_scenario(file, {"duration=0.5", "metrics.window_start=0",
                             "sitl.procedure.enabled=true", "sitl.procedure.hover_duration=8"});
    const Vec3 hp = sc.sitl.procedure.hover_point;
    Rows rows;
    const RunResult r = simulate(sc, &rows);
    ASSERT_FALSE(rows.s.empty());
    EXPECT_NEAR(rows.s.front().t, -8.0, 1e-12) << history;
    EXPECT_NEAR(rows.s.front().p.z(), -0.1, 1e-12) << history;
    double max_xy = 0.0, max_z = 0.0, t_climb = NAN;
    for (const auto& s : rows.s) {
      if (s.t >= 0.0) break;
      if (std::isnan(t_climb) && std::abs(s.p.z() - hp.z()) < 0.1) t_climb = s.t + 8.0;
      // Before switch-on the trace's reference is the hover point.
      EXPECT_EQ(s.ref.d[0], hp) << history << " t = " << s.t;
      if (s.t < -3.0) continue;
      max_xy = std::max(max_xy, (s.p - hp).head<2>().norm());
      max_z = std::max(max_z, std::abs(s.p.z() - hp.z()));
    }
    EXPECT_LT(max_xy, std::string(history) == "2019" ? 0.3 : 0.15) << history;
    EXPECT_LT(max_z, 0.06) << history;
    EXPECT_LT(t_climb, 3.0) << history;
    // The whole hover was flown: the run did not end before switch-on (a loss at t < 0 would
    // leave the maxima above covering only part of it).
    EXPECT_TRUE(r.ok()) << history << ": " << r.reason;
    EXPECT_GE(rows.s.back().t, 0.0) << history;
  }
}

// The time axis: the run starts at -hover_duration; switch-on happens at the first controller
// loop at t >= 0 (within one controller period, 24 ms), and from then on the trace's reference
// is the scenario's trajectory at t - t_switch.
TEST(SitlProcedure, TimeAxisAndReferenceShift) {
  const Scenario sc =
      load_scenario(kDir + "/configs/sitl/2019.yaml",
                    {"duration=1", "metrics.window_start=0", "output.rate=250",
                     "sitl.procedure.enabled=true", "sitl.procedure.hover_duration=3"});
  Rows rows;
  simulate(sc, &rows);
  const auto traj = make_trajectory(sc.trajectory);
  double t_switch = NAN;
  for (const auto& s : rows.s) {
    if (s.t < 0.0 || s.ref.d[0] == sc.sitl.procedure.hover_point) continue;
    if (std::isnan(t_switch)) {
      // Find t_a with traj(t - t_a) = the trace's reference at the first shifted sample.
      for (int k = 0; k <= 30; ++k) {
        const double ta = 0.001 * k;
        if ((traj->evaluate(s.t - ta).d[0] - s.ref.d[0]).norm() < 1e-9) t_switch = ta;
      }
      ASSERT_FALSE(std::isnan(t_switch)) << "reference is not the trajectory shifted by <= 30 ms";
      EXPECT_GE(t_switch, 0.0);
      EXPECT_LT(t_switch, 0.025);
    }
    EXPECT_NEAR((traj->evaluate(s.t - t_switch).d[0] - s.ref.d[0]).norm(), 0.0, 1e-9);
  }
  EXPECT_FALSE(std::isnan(t_switch));
}

// Off (the default) leaves the replica as it was: the procedure's options set but
// procedure.enabled false give the same trace bit for bit; on, the flight differs.
TEST(SitlProcedure, OffLeavesTheReplicaUnchanged) {
  const std::vector<std::string> base = {"duration=4", "metrics.window_start=1"};
  auto off = base;
  for (const char* kv : {"sitl.procedure.hover_duration=5", "sitl.procedure.hover_point=[1, 2, -3]",
                         "sitl.procedure.hover_integrates=false", "sitl.procedure.hover_u0=3"})
    off.push_back(kv);
  const std::string file = kDir + "/configs/sitl/2019.yaml";
  Rows a, b;
  const RunResult ra = simulate(load_scenario(file, base), &a);
  const RunResult rb = simulate(load_scenario(file, off), &b);
  ASSERT_TRUE(ra.ok()) << ra.reason;
  ASSERT_TRUE(rb.ok()) << rb.reason;
  ASSERT_EQ(a.s.size(), b.s.size());
  EXPECT_EQ(ra.metrics.rmse, rb.metrics.rmse);
  for (std::size_t i = 0; i < a.s.size(); ++i) {
    ASSERT_EQ(a.s[i].t, b.s[i].t);
    ASSERT_EQ(a.s[i].state, b.s[i].state) << "sample " << i;
    ASSERT_EQ(a.s[i].log, b.s[i].log) << "sample " << i;
  }
  auto on = base;
  on.push_back("sitl.procedure.enabled=true");
  Rows c;
  const RunResult rc = simulate(load_scenario(file, on), &c);
  // A failed run's NaN RMSE would differ from anything: require a flown run that differs.
  ASSERT_TRUE(rc.ok()) << rc.reason;
  ASSERT_TRUE(std::isfinite(rc.metrics.rmse));
  EXPECT_NE(rc.metrics.rmse, ra.metrics.rmse);
}
