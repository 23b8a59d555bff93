// Theorem 1 numerically (errata "closed-loop error system"): in continuous
// mode with ideal actuators, no noise and d_f = [0, -0.45, -5] N, every variant's error states
// obey x1' = A x1 + B d~ + E to 1e-6 relative, d~(t) = d~(0) exp(-k_df t) to 1e-9, and V5 is
// non-increasing when d_f = 0. The paper's printed B fails the same check by O(100).
#include <gtest/gtest.h>

#include "dobibs/sim/verify.hpp"

using namespace dobibs;

namespace {
const std::vector<VerifyReport>& reports() {
  static const std::vector<VerifyReport> r = [] {
    Scenario s = verification_scenario();
    s.duration = 10.0;
    return verify_error_dynamics(s);
  }();
  return r;
}
}  // namespace

TEST(ErrorDynamics, CorrectedSystemHoldsForEveryVariant) {
  ASSERT_EQ(reports().size(), 4u);
  for (const auto& r : reports()) {
    EXPECT_EQ(r.status, "ok") << r.variant;
    EXPECT_GT(r.samples, 100) << r.variant;
    // rtol = atol = 1e-12 and a 4th-order stencil: the residual is integration and stencil
    // error, ~1e-8..1e-7 relative; 1e-6 is the bound.
    EXPECT_LT(r.max_rel_residual, 1e-6) << r.variant;
  }
}

TEST(ErrorDynamics, PrintedBFails) {
  for (const auto& r : reports()) {
    // Printed k (and, with the integral, the missing k3 in row 4) leave O(100) residuals.
    EXPECT_GT(r.max_abs_residual_printed, 50.0) << r.variant;
    EXPECT_GT(r.max_rel_residual_printed, 1.0) << r.variant;
  }
}

TEST(ErrorDynamics, ObserverErrorDecaysExponentially) {
  for (const auto& r : reports()) {
    const bool obs = r.variant.rfind("DOB", 0) == 0;
    EXPECT_DOUBLE_EQ(r.k_df, obs ? 0.5 : 0.0) << r.variant;
    EXPECT_LT(r.max_decay_error, 1e-9) << r.variant;
    EXPECT_NEAR(r.observed_decay_rate, r.k_df, 1e-9) << r.variant;
  }
}

TEST(ErrorDynamics, LyapunovFunctionNonIncreasingWithoutDisturbance) {
  for (const auto& r : reports()) {
    EXPECT_TRUE(r.V5_nonincreasing) << r.variant;
    // V5' = -sum k_i ||delta_i||^2 (E is orthogonal to delta5).
    EXPECT_LT(r.max_rel_V5_identity, 1e-8) << r.variant;
    // The figure-8's period ramp ends at t = 8 s with a jump in p_d'': the deltas jump there.
    EXPECT_GT(r.V5_jump_at_breakpoints, 0.1) << r.variant;
  }
}
