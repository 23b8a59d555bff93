#include "dobibs/sim/verify.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "dobibs/core/controller_registry.hpp"
#include "dobibs/core/interrupt.hpp"

namespace dobibs {

void ErrorSystem::coordinates(double t, std::span<const double> y, Eigen::VectorXd& x1,
                              Vec3& d_hat) const {
  const size_t np = static_cast<size_t>(loop.plant.layout().size());
  const size_t nc = static_cast<size_t>(ctrl.state_size());
  ControlCommand cmd;
  BacksteppingLog log;
  std::vector<double> xdot(nc);
  ctrl.evaluate_terms(measurement_from_state(y.data()), loop.trajectory.evaluate(t),
                      y.subspan(np, nc), xdot, cmd, &log);
  const int first = ctrl.integral() ? 0 : 1;
  x1.resize(3 * (5 - first));
  for (int i = first; i < 5; ++i) x1.segment<3>(3 * (i - first)) = log.delta[i];
  d_hat = log.d_hat;
}

Eigen::VectorXd ErrorSystem::x1_dot(double t, std::span<const double> y, double h) const {
  std::vector<double> f(y.size()), ys(y.size());
  loop.derivative(t, y, f);
  // x1 at (t + a h, y + a h f): first order along the flow, enough for a derivative at t.
  auto x1_at = [&](double a) {
    for (size_t i = 0; i < y.size(); ++i) ys[i] = y[i] + a * h * f[i];
    Eigen::VectorXd x;
    Vec3 dh;
    coordinates(t + a * h, ys, x, dh);
    return x;
  };
  // The reference's higher derivatives jump at its breakpoints (and at t = 0, the switch-on):
  // there the right derivative is taken with a one-sided fourth-order stencil.
  bool straddles = t - 2.0 * h < 0.0;
  for (double b : loop.trajectory.breakpoints()) straddles = straddles || std::abs(t - b) < 2.0 * h;
  if (straddles)
    return (-25.0 * x1_at(0.0) + 48.0 * x1_at(1.0) - 36.0 * x1_at(2.0) + 16.0 * x1_at(3.0) -
            3.0 * x1_at(4.0)) /
           (12.0 * h);
  // Fourth-order central stencil in the flow parameter s of x1(t + s, y + s f).
  return (-x1_at(2.0) + 8.0 * x1_at(1.0) - 8.0 * x1_at(-1.0) + x1_at(-2.0)) / (12.0 * h);
}

Eigen::VectorXd ErrorSystem::predicted(double t, std::span<const double> y, const Vec3& dt,
                                       bool printed) const {
  Eigen::VectorXd x1;
  Vec3 d_hat;
  coordinates(t, y, x1, d_hat);
  const auto& k = ctrl.gains();
  const double m = ctrl.model().m;
  const double i = ctrl.integral(), o = ctrl.observer();
  const int off = ctrl.integral() ? 0 : -1;  // block index shift without delta1
  auto d = [&](int n) -> Vec3 {              // delta_n, n = 1..5
    const int b = n - 1 + off;
    return b < 0 ? Vec3::Zero() : Vec3(x1.segment<3>(3 * b));
  };
  const Measurement st = measurement_from_state(y.data());
  const Vec3 b3 = st.R.col(2);
  const Vec3 b3_dot = st.R * Vec3(st.omega.y(), -st.omega.x(), 0.0);
  const Mat3 P = Mat3::Identity() - b3 * b3.transpose();

  Vec3 row4_coeff_d, row5_d, E = Vec3::Zero();
  if (!printed) {
    row4_coeff_d = ctrl.c4() * dt;
    row5_d = ctrl.k_const() * P * dt;
    E = b3 * (b3.dot(d(4)) - b3_dot.dot(d(5)));
  } else {
    // As printed: row 4 (k_df + k1 + k2), row 5 k R (I - n3 n1^T) R^T with the printed k.
    const double k1 = i * k.k1, kdf = o * k.k_df;
    const double kp =
        (1.0 / (m * m) + k.k3 * kdf + k.k3 * k.k2 + m + k1 * kdf + k.k2 * kdf + m * k.k2 * k1) +
        1.0 + k.k4 * (k.k3 + k1 + k.k2 + kdf);
    row4_coeff_d = (kdf + k1 + k.k2) * dt;
    row5_d = kp * st.R * (Mat3::Identity() - kN3 * kN1.transpose()) * st.R.transpose() * dt;
  }
  // A (errata): rows of
  // [[-k1,1,0,0,0],[-1,-k2,1/m,0,0],[0,-1/m,-k3,1,0],[0,0,-1,-k4,1],[0,0,0,-1,-k5]].
  std::vector<Vec3> rows;
  if (ctrl.integral()) rows.push_back(-k.k1 * d(1) + d(2));
  rows.push_back(-i * d(1) - k.k2 * d(2) + d(3) / m);
  rows.push_back(-d(2) / m - k.k3 * d(3) + d(4) + dt);
  rows.push_back(-d(3) - k.k4 * d(4) + d(5) + row4_coeff_d);
  rows.push_back(-d(4) - k.k5 * d(5) + row5_d + E);
  Eigen::VectorXd out(3 * rows.size());
  for (size_t r = 0; r < rows.size(); ++r) out.segment<3>(3 * r) = rows[r];
  return out;
}

Scenario verification_scenario() {
  Scenario s;
  s.name = "verify";
  s.actuator.model = ActuatorParams::Model::kIdeal;
  s.disturbance.model = ConstantForce{Vec3(0.0, -0.45, -5.0)};
  s.wind.select(WindParams::Model::kNone);
  s.sensors = SensorParams{SensorChannel{}, SensorChannel{}, SensorChannel{}, SensorChannel{}};
  s.controller.mode = ControllerParams::Mode::kContinuous;
  s.integrator.method = IntegratorParams::Method::kAdams;
  s.integrator.rtol = 1e-12;
  s.integrator.atol = 1e-12;
  s.duration = 10.0;
  s.output.rate = 20.0;
  s.metrics.window_start = 5.0;
  s.limits.ground_z.reset();
  return s;
}

namespace {
constexpr const char* kVerifying = "checking the error system (verify)";
}  // namespace

std::vector<VerifyReport> verify_error_dynamics(const Scenario& base) {
  std::vector<VerifyReport> reports;
  for (const ControllerEntry& entry : controller_registry()) {
    if (!entry.error_system) continue;
    Scenario sc = base;
    sc.controller.select(entry.type);
    VerifyReport rep;
    rep.variant = entry.display;

    const Plant plant(sc.vehicle, sc.actuator, sc.disturbance);
    const auto ctrl_ptr = make_dobibs_controller(sc.controller, sc.vehicle);
    const DobibsController& ctrl = *ctrl_ptr;
    const auto traj = make_trajectory(sc.trajectory);
    const ClosedLoop loop{plant, ctrl, *traj, Vec3::Zero()};
    const ErrorSystem es{loop, ctrl};
    rep.k_df = ctrl.observer() ? ctrl.gains().k_df : 0.0;

    // Disturbed run: residuals and the observer error's decay.
    StateRecorder rec;
    const RunResult r = simulate(sc, &rec);  // polls the interrupt flag
    check_interrupt(kVerifying);
    rep.status = to_string(r.status);
    rep.samples = static_cast<long>(rec.t.size());
    Vec3 dt0 = Vec3::Zero();
    double sxx = 0, sxy = 0, sx = 0, sy = 0;
    long nfit = 0;
    for (size_t n = 0; n < rec.t.size(); ++n) {
      check_interrupt(kVerifying);
      const double t = rec.t[n];
      const auto& y = rec.y[n];
      Eigen::VectorXd x1;
      Vec3 d_hat;
      es.coordinates(t, y, x1, d_hat);
      const Vec3 d_f = plant.disturbance(measurement_from_state(y.data()).v, Vec3::Zero());
      const Vec3 dt = d_f - d_hat;
      if (n == 0) dt0 = dt;
      const Eigen::VectorXd xd = es.x1_dot(t, y);
      const double scale = std::max(xd.norm(), 1e-300);
      const double res = (xd - es.predicted(t, y, dt, false)).norm();
      const double res_p = (xd - es.predicted(t, y, dt, true)).norm();
      rep.max_abs_residual = std::max(rep.max_abs_residual, res);
      rep.max_abs_residual_printed = std::max(rep.max_abs_residual_printed, res_p);
      rep.max_rel_residual = std::max(rep.max_rel_residual, res / scale);
      rep.max_rel_residual_printed = std::max(rep.max_rel_residual_printed, res_p / scale);
      if (dt0.norm() > 0) {
        const Vec3 expect = dt0 * std::exp(-rep.k_df * t);
        rep.max_decay_error = std::max(rep.max_decay_error, (dt - expect).norm() / dt0.norm());
        if (dt.norm() > 1e-10 * dt0.norm()) {
          const double ly = std::log(dt.norm());
          sx += t, sy += ly, sxx += t * t, sxy += t * ly;
          ++nfit;
        }
      }
    }
    if (nfit > 1) rep.observed_decay_rate = -(nfit * sxy - sx * sy) / (nfit * sxx - sx * sx);

    // Nominal run (d_f = 0): V5 must be non-increasing with V5' = -sum k_i ||delta_i||^2.
    Scenario nominal = sc;
    nominal.disturbance.model = NoDisturbance{};
    StateRecorder rec0;
    simulate(nominal, &rec0);
    check_interrupt(kVerifying);
    const Plant plant0(nominal.vehicle, nominal.actuator, nominal.disturbance);
    const ClosedLoop loop0{plant0, ctrl, *traj, Vec3::Zero()};
    const ErrorSystem es0{loop0, ctrl};
    const auto& k = ctrl.gains();
    const std::vector<double> gains = ctrl.integral()
                                          ? std::vector<double>{k.k1, k.k2, k.k3, k.k4, k.k5}
                                          : std::vector<double>{k.k2, k.k3, k.k4, k.k5};
    // Relative to the run's largest |V5'| and V5(0): round-off in V5' near convergence is
    // ~1e-16 of the former, so a positive V5' of that size is no increase.
    double prev_V5 = 0.0, V5_0 = 0.0, max_abs_V5_dot = 0.0, max_abs_expected = 0.0;
    double max_V5_dot = -INFINITY, max_identity = 0.0;
    for (size_t n = 0; n < rec0.t.size(); ++n) {
      check_interrupt(kVerifying);
      Eigen::VectorXd x1;
      Vec3 dh;
      es0.coordinates(rec0.t[n], rec0.y[n], x1, dh);
      const Eigen::VectorXd xd = es0.x1_dot(rec0.t[n], rec0.y[n]);
      const double V5 = 0.5 * x1.squaredNorm();
      const double V5_dot = x1.dot(xd);
      double expected = 0.0;
      for (size_t b = 0; b < gains.size(); ++b)
        expected -= gains[b] * x1.segment<3>(3 * b).squaredNorm();
      max_V5_dot = std::max(max_V5_dot, V5_dot);
      max_abs_V5_dot = std::max(max_abs_V5_dot, std::abs(V5_dot));
      max_abs_expected = std::max(max_abs_expected, std::abs(expected));
      max_identity = std::max(max_identity, std::abs(V5_dot - expected));
      if (n == 0) V5_0 = V5;
      if (n > 0) {
        // Across a breakpoint of the reference (the end of the period ramp, where p_d'' jumps)
        // the deltas jump: the theorem assumes a smooth p_d. Reported apart.
        bool across = false;
        for (double b : traj->breakpoints())
          across = across || (b > rec0.t[n - 1] && b <= rec0.t[n]);
        if (across)
          rep.V5_jump_at_breakpoints = std::max(rep.V5_jump_at_breakpoints, V5 - prev_V5);
        else
          rep.max_V5_increase_nominal = std::max(rep.max_V5_increase_nominal, V5 - prev_V5);
      }
      prev_V5 = V5;
    }
    rep.max_V5_dot_nominal = max_V5_dot / std::max(max_abs_V5_dot, 1e-300);
    rep.max_rel_V5_identity = max_identity / std::max(max_abs_expected, 1e-300);
    rep.max_V5_increase_nominal /= std::max(V5_0, 1e-300);
    rep.V5_nonincreasing = rep.max_V5_dot_nominal <= 1e-9 && rep.max_V5_increase_nominal <= 1e-9;
    reports.push_back(rep);
  }
  return reports;
}

std::string format_verify_reports(const std::vector<VerifyReport>& reports) {
  std::ostringstream o;
  char buf[512];
  o << "| variant | status | samples | max rel. residual (corrected) | max rel. residual (printed "
       "B) "
       "| max abs. residual (printed B) | k_df | observed decay rate of d~ | max |d~ - d~0 e^-kt| "
       "/ |d~0| "
       "| max V5' / max ‖V5'‖ (d_f = 0) | max rel. error of V5' = −Σ k_i ‖δ_i‖² "
       "| V5 non-increasing | V5 jump at the ramp end |\n";
  o << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : reports) {
    std::snprintf(
        buf, sizeof buf,
        "| %s | %s | %ld | %.2e | %.2e | %.3g | %.3g | %.9f | %.2e | %.2e | %.2e | %s | %.4g |\n",
        r.variant.c_str(), r.status.c_str(), r.samples, r.max_rel_residual,
        r.max_rel_residual_printed, r.max_abs_residual_printed, r.k_df, r.observed_decay_rate,
        r.max_decay_error, r.max_V5_dot_nominal, r.max_rel_V5_identity,
        r.V5_nonincreasing ? "yes" : "NO", r.V5_jump_at_breakpoints);
    o << buf;
  }
  return o.str();
}

}  // namespace dobibs
