// The statistics of a sweep's summaries: Student's t (two-sided p-value, 97.5 % quantile) from
// the regularised incomplete beta function, paired differences over seeds and Holm's
// step-down adjustment of a family of p-values (declared in dobibs/io/sweep.hpp).
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <vector>

#include "dobibs/io/sweep.hpp"

namespace dobibs {

namespace {

/// Continued fraction of the regularised incomplete beta function I_x(a, b), evaluated with the
/// modified Lentz method; converges quickly for x < (a + 1) / (a + b + 2).
double beta_continued_fraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300, kEps = 4e-16;
  double c = 1.0, d = 1.0 - (a + b) * x / (a + 1.0);
  if (std::fabs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double f = d;
  for (int m = 1; m <= 1000; ++m) {
    const double m2 = 2.0 * m;
    // Even step: d_{2m} = m (b - m) x / ((a + 2m - 1)(a + 2m)).
    double num = m * (b - m) * x / ((a + m2 - 1.0) * (a + m2));
    d = 1.0 + num * d;
    c = 1.0 + num / c;
    if (std::fabs(d) < kTiny) d = kTiny;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    f *= d * c;
    // Odd step: d_{2m+1} = -(a + m)(a + b + m) x / ((a + 2m)(a + 2m + 1)).
    num = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1.0));
    d = 1.0 + num * d;
    c = 1.0 + num / c;
    if (std::fabs(d) < kTiny) d = kTiny;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    f *= delta;
    if (std::fabs(delta - 1.0) < kEps) break;
  }
  return f;
}

/// Regularised incomplete beta function I_x(a, b) for a, b > 0 and x in [0, 1].
double incomplete_beta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  const double log_front =
      std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  const double front = std::exp(log_front);
  // Use the symmetry I_x(a, b) = 1 - I_{1-x}(b, a) where the fraction converges slowly.
  if (x < (a + 1.0) / (a + b + 2.0)) return front * beta_continued_fraction(a, b, x) / a;
  return 1.0 - front * beta_continued_fraction(b, a, 1.0 - x) / b;
}

}  // namespace

double student_t_two_sided_p(double t, double dof) {
  if (!std::isfinite(t)) return std::isnan(t) ? NAN : 0.0;
  if (!(dof > 0)) return NAN;
  return incomplete_beta(0.5 * dof, 0.5, dof / (dof + t * t));
}

double t_quantile_975(long dof) {
  // A bisection of about a hundred incomplete-beta evaluations: a summary needs it for a few
  // seed counts, many times each, so each thread keeps the ones it computed.
  thread_local std::map<long, double> cache;
  if (const auto it = cache.find(dof); it != cache.end()) return it->second;
  if (dof < 1) return NAN;
  // The two-sided p falls monotonically in t: bisect to the last representable bit.
  double lo = 0.0, hi = 16.0;
  while (student_t_two_sided_p(hi, static_cast<double>(dof)) > 0.05) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (student_t_two_sided_p(mid, static_cast<double>(dof)) > 0.05 ? lo : hi) = mid;
  }
  return cache.emplace(dof, 0.5 * (lo + hi)).first->second;
}

PairedStatistics paired_statistics(const std::vector<double>& d) {
  PairedStatistics s;
  s.n = static_cast<long>(d.size());
  if (s.n == 0) return s;
  const double n = static_cast<double>(s.n);
  double sum = 0;
  for (double x : d) sum += x;
  s.mean = sum / n;
  if (s.n < 2) return s;
  double ss = 0;
  for (double x : d) ss += (x - s.mean) * (x - s.mean);
  s.stddev = std::sqrt(ss / (n - 1));
  const double se = s.stddev / std::sqrt(n);
  s.ci95 = t_quantile_975(s.n - 1) * se;
  if (se > 0)
    s.p = student_t_two_sided_p(s.mean / se, n - 1);
  else if (s.mean == 0)
    s.p = 1.0;
  return s;
}

std::vector<double> holm_adjust(const std::vector<double>& p) {
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!std::isnan(p[i])) order.push_back(i);
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return p[a] < p[b]; });
  std::vector<double> out(p.size(), NAN);
  const double m = static_cast<double>(order.size());
  double running = 0.0;
  for (std::size_t j = 0; j < order.size(); ++j) {
    running = std::max(running, std::min(1.0, (m - static_cast<double>(j)) * p[order[j]]));
    out[order[j]] = running;
  }
  return out;
}

}  // namespace dobibs
