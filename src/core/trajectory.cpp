#include "dobibs/core/trajectory.hpp"

#include <cmath>
#include <stdexcept>

namespace dobibs {

std::array<double, 5> sin_chain(double k, const std::array<double, 5>& th) {
  // f(theta) = sin(k theta); f^(n) with respect to theta:
  const double s = std::sin(k * th[0]), c = std::cos(k * th[0]);
  const double f1 = k * c, f2 = -k * k * s, f3 = -k * k * k * c, f4 = k * k * k * k * s;
  const double t1 = th[1], t2 = th[2], t3 = th[3], t4 = th[4];
  // Faa di Bruno's formula up to the 4th derivative.
  return {s, f1 * t1, f2 * t1 * t1 + f1 * t2, f3 * t1 * t1 * t1 + 3.0 * f2 * t1 * t2 + f1 * t3,
          f4 * t1 * t1 * t1 * t1 + 6.0 * f3 * t1 * t1 * t2 + 3.0 * f2 * t2 * t2 +
              4.0 * f2 * t1 * t3 + f1 * t4};
}

std::array<double, 5> Figure8::phase(double t) const {
  // theta' = 2 pi / T(t); T(t) = T0 + s t on [0, t_r], T1 afterwards (s = (T1 - T0) / t_r).
  const double T0 = p_.period_start, T1 = p_.period_end, tr = p_.ramp_duration;
  const double two_pi = 2.0 * M_PI;
  if (tr <= 0.0 || T0 == T1) return {two_pi * t / T1, two_pi / T1, 0, 0, 0};
  if (t < 0.0) return {two_pi * t / T0, two_pi / T0, 0, 0, 0};  // before the ramp: T = T0
  const double s = (T1 - T0) / tr;
  if (t >= tr) {
    const double theta_r = two_pi / s * std::log(T1 / T0);
    return {theta_r + two_pi * (t - tr) / T1, two_pi / T1, 0, 0, 0};
  }
  const double T = T0 + s * t;
  // theta = (2 pi / s) ln(T / T0); theta^(n+1) = 2 pi (-s)^n n! / T^(n+1).
  return {two_pi / s * std::log(T / T0), two_pi / T, -two_pi * s / (T * T),
          2.0 * two_pi * s * s / (T * T * T), -6.0 * two_pi * s * s * s / (T * T * T * T)};
}

ReferenceSample Figure8::evaluate(double t) const {
  if (p_.phase == Figure8Params::Phase::kAuthors) return evaluate_authors(t);
  const auto th = phase(t);
  const auto x = sin_chain(1.0, th);
  const auto y = sin_chain(2.0, th);
  ReferenceSample r;
  for (int k = 0; k < 5; ++k) r.d[k] = Vec3(p_.A * x[k], p_.B * y[k], 0.0);
  r.d[0] += p_.center;
  return r;
}

double Figure8::period(double t) const {
  const double T0 = p_.period_start, T1 = p_.period_end, tr = p_.ramp_duration;
  if (tr <= 0.0 || t >= tr) return T1;
  if (t <= 0.0) return T0;
  return T0 + (T1 - T0) * t / tr;
}

ReferenceSample Figure8::evaluate_authors(double t) const {
  // The authors' mc_dobibs_control: theta = 2 pi_a t / T(t), recomputed at every call, and the
  // feed-forward derivatives of A sin(theta), B sin(2 theta) taken with T frozen at T(t), i.e.
  // d^k/dt^k sin(n w t) = (n w)^k sin(n w t + k pi/2) with w = 2 pi_a / T(t). While T ramps these
  // are not the derivatives of the p_d they come with (docs/model.md).
  const double w = 2.0 * p_.authors_pi / period(t);
  const double theta = w * t;
  ReferenceSample r;
  double wk = 1.0, w2k = 1.0;
  for (int k = 0; k < 5; ++k) {
    const double shift = k * M_PI / 2.0;
    r.d[k] =
        Vec3(p_.A * wk * std::sin(theta + shift), p_.B * w2k * std::sin(2.0 * theta + shift), 0.0);
    wk *= w;
    w2k *= 2.0 * w;
  }
  r.d[0] += p_.center;
  return r;
}

std::vector<double> Figure8::breakpoints() const {
  if (p_.ramp_duration > 0.0 && p_.period_start != p_.period_end) return {p_.ramp_duration};
  return {};
}

ReferenceSample Hover::evaluate(double) const {
  ReferenceSample r;
  for (auto& d : r.d) d.setZero();
  r.d[0] = p_.position;
  return r;
}

ReferenceSample Circle::evaluate(double t) const {
  const double w = 2.0 * M_PI / p_.period;
  ReferenceSample r;
  double wk = 1.0;
  for (int k = 0; k < 5; ++k) {
    // d^k/dt^k cos(w t) = w^k cos(w t + k pi/2), likewise for sin.
    const double a = w * t + k * M_PI / 2.0;
    r.d[k] = Vec3(p_.radius * wk * std::cos(a), p_.radius * wk * std::sin(a), 0.0);
    wk *= w;
  }
  r.d[0] += p_.center;
  return r;
}

std::unique_ptr<Trajectory> make_trajectory_for(const Figure8Params& p) {
  return std::make_unique<Figure8>(p);
}
std::unique_ptr<Trajectory> make_trajectory_for(const HoverParams& p) {
  return std::make_unique<Hover>(p);
}
std::unique_ptr<Trajectory> make_trajectory_for(const CircleParams& p) {
  return std::make_unique<Circle>(p);
}

std::unique_ptr<Trajectory> make_trajectory(const TrajectoryParams& params) {
  return std::visit([](const auto& p) { return make_trajectory_for(p); }, params);
}

}  // namespace dobibs
