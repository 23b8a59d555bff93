// Test helper: derivatives along a closed-loop vector field by finite differences.
#pragma once

#include <vector>

namespace dobibs::test_support {

/// d/ds g(t + s, y + s f) at s = 0 by a 4th-order central stencil of step h (g returns an
/// Eigen vector or matrix).
template <class G>
auto flow_derivative(G g, double t, const std::vector<double>& y, const std::vector<double>& f,
                     double h) {
  auto at = [&](double a) {
    std::vector<double> ys(y.size());
    for (size_t i = 0; i < y.size(); ++i) ys[i] = y[i] + a * h * f[i];
    return g(t + a * h, ys);
  };
  using R = decltype(at(0.0));
  return R((-at(2) + 8.0 * at(1) - 8.0 * at(-1) + at(-2)) / (12.0 * h));
}

}  // namespace dobibs::test_support
