// The integrators' own machinery: the compiled N_Vector kernels (src/sim/fast_nvector.cpp) and
// the fixed-step RK4 solver (src/sim/rk4_solver.cpp).
#include <gtest/gtest.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "../src/sim/fast_nvector.hpp"
#include "dobibs/sim/integrator.hpp"

namespace {

// SUNDIALS' own serial kernels and the compiled ones on equal data must give equal bits:
// fast_nvector.cpp promises the same operations in the same order. Any reordering of a sum or
// any lost special case (a == b: a (x + y)) shows up as a differing last bit on random data.
class Kernels : public ::testing::Test {
 protected:
  static constexpr int kN = 37;    // odd: exercises any vectorised loop's remainder
  static constexpr int kVecs = 9;  // one more than a block of the linear combination
  void SetUp() override {
    ASSERT_EQ(SUNContext_Create(nullptr, &ctx_), 0);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    for (int k = 0; k < kVecs; ++k) {
      N_Vector a = N_VNew_Serial(kN, ctx_), b = N_VNew_Serial(kN, ctx_);
      dobibs::sundials::install_fast_kernels(b);
      for (int i = 0; i < kN; ++i) NV_Ith_S(a, i) = NV_Ith_S(b, i) = u(rng);
      ref_.push_back(a);
      fast_.push_back(b);
    }
  }
  void TearDown() override {
    for (auto* v : ref_) N_VDestroy(v);
    for (auto* v : fast_) N_VDestroy(v);
    SUNContext_Free(&ctx_);
  }
  void expect_same(int k, const char* what) {
    EXPECT_EQ(std::memcmp(NV_DATA_S(ref_[k]), NV_DATA_S(fast_[k]), kN * sizeof(double)), 0) << what;
  }
  SUNContext ctx_ = nullptr;
  std::vector<N_Vector> ref_, fast_;
};

TEST_F(Kernels, InstalledKernelsAreUsed) {
  N_Vector c = N_VClone(fast_[0]);
  EXPECT_NE(c->ops->nvlinearcombination, nullptr);  // SUNDIALS' default: none (fallback)
  EXPECT_NE(c->ops->nvlinearsum, ref_[0]->ops->nvlinearsum);
  N_VDestroy(c);
}

TEST_F(Kernels, LinearSumBitIdenticalForEverySpecialCase) {
  const double cs[] = {1.0, -1.0, 0.3, -0.3, 2.5, 0.0};
  for (double a : cs)
    for (double b : cs) {
      N_VLinearSum(a, ref_[1], b, ref_[2], ref_[0]);
      N_VLinearSum(a, fast_[1], b, fast_[2], fast_[0]);
      expect_same(0, "z = a x + b y");
      N_VLinearSum(a, ref_[1], b, ref_[0], ref_[0]);  // z aliases y
      N_VLinearSum(a, fast_[1], b, fast_[0], fast_[0]);
      expect_same(0, "y = a x + b y");
      N_VLinearSum(a, ref_[0], b, ref_[2], ref_[0]);  // z aliases x
      N_VLinearSum(a, fast_[0], b, fast_[2], fast_[0]);
      expect_same(0, "x = a x + b y");
    }
}

TEST_F(Kernels, LinearCombinationBitIdenticalToScaleThenAxpy) {
  // SUNDIALS without fused operations: z = c0 x0, then z = c_i x_i + z.
  std::vector<double> c = {0.1, 1.0, -0.7, -1.0, 0.25, 3.0, -2.0, 0.5, 1e-3};
  for (int nvec = 1; nvec <= kVecs - 1; ++nvec) {
    std::vector<N_Vector> xr(ref_.begin() + 1, ref_.begin() + 1 + nvec);
    std::vector<N_Vector> xf(fast_.begin() + 1, fast_.begin() + 1 + nvec);
    ASSERT_EQ(N_VLinearCombination(nvec, c.data(), xr.data(), ref_[0]), 0);
    ASSERT_EQ(N_VLinearCombination(nvec, c.data(), xf.data(), fast_[0]), 0);
    expect_same(0, "z = sum c_i x_i");
    xr[0] = ref_[0];  // z aliases x0, as ARKODE's stage updates do
    xf[0] = fast_[0];
    ASSERT_EQ(N_VLinearCombination(nvec, c.data(), xr.data(), ref_[0]), 0);
    ASSERT_EQ(N_VLinearCombination(nvec, c.data(), xf.data(), fast_[0]), 0);
    expect_same(0, "x0 = sum c_i x_i");
  }
  // More vectors than one block (8).
  std::vector<N_Vector> xr(ref_.begin(), ref_.end()), xf(fast_.begin(), fast_.end());
  N_VLinearCombination(kVecs, c.data(), xr.data(), ref_[0]);
  N_VLinearCombination(kVecs, c.data(), xf.data(), fast_[0]);
  expect_same(0, "9 vectors");
}

TEST_F(Kernels, ElementwiseOpsAndNormsBitIdentical) {
  N_VScale(0.37, ref_[1], ref_[0]);
  N_VScale(0.37, fast_[1], fast_[0]);
  expect_same(0, "scale");
  N_VAbs(ref_[1], ref_[3]);
  N_VAbs(fast_[1], fast_[3]);
  expect_same(3, "abs");
  N_VProd(ref_[1], ref_[2], ref_[0]);
  N_VProd(fast_[1], fast_[2], fast_[0]);
  expect_same(0, "prod");
  N_VDiv(ref_[1], ref_[3], ref_[0]);
  N_VDiv(fast_[1], fast_[3], fast_[0]);
  expect_same(0, "div");
  N_VInv(ref_[3], ref_[0]);
  N_VInv(fast_[3], fast_[0]);
  expect_same(0, "inv");
  N_VAddConst(ref_[1], 0.125, ref_[0]);
  N_VAddConst(fast_[1], 0.125, fast_[0]);
  expect_same(0, "addconst");
  N_VConst(-4.5, ref_[0]);
  N_VConst(-4.5, fast_[0]);
  expect_same(0, "const");
  double ar[] = {0.5, -1.0, 2.0}, af[] = {0.5, -1.0, 2.0};
  N_Vector yr[] = {ref_[4], ref_[5], ref_[6]}, yf[] = {fast_[4], fast_[5], fast_[6]};
  N_Vector zr[] = {ref_[4], ref_[7], ref_[8]}, zf[] = {fast_[4], fast_[7], fast_[8]};
  N_VScaleAddMulti(3, ar, ref_[1], yr, zr);
  N_VScaleAddMulti(3, af, fast_[1], yf, zf);
  for (int k : {4, 7, 8}) expect_same(k, "scaleaddmulti");
  const double wr = N_VWrmsNorm(ref_[1], ref_[2]), wf = N_VWrmsNorm(fast_[1], fast_[2]);
  EXPECT_EQ(std::memcmp(&wr, &wf, sizeof wr), 0) << wr << " " << wf;
  EXPECT_EQ(N_VMaxNorm(ref_[1]), N_VMaxNorm(fast_[1]));
}

// Classical RK4 (src/sim/rk4_solver.cpp) on the harmonic oscillator y1' = y2, y2' = -y1,
// y(0) = (1, 0), whose solution is (cos t, -sin t).
namespace rk4 {

int oscillator(double, const double* y, double* ydot, void*) {
  ydot[0] = y[1];
  ydot[1] = -y[0];
  return 0;
}

double error_at(double t, std::span<const double> y) {
  return std::hypot(y[0] - std::cos(t), y[1] + std::sin(t));
}

/// Integrate to T = 2 in steps of h; tout (if > 0) is taken from the dense output first.
std::pair<double, double> errors(double h, double tout) {
  dobibs::IntegratorParams p;
  p.method = dobibs::IntegratorParams::Method::kRk4;
  p.max_step = h;
  auto solver = dobibs::make_integrator(2, p, &oscillator, nullptr);
  const double y0[2] = {1.0, 0.0};
  solver->reinit(0.0, y0);
  EXPECT_EQ(solver->advance(tout, 2.0), dobibs::Integrator::Outcome::kReachedTout);
  EXPECT_DOUBLE_EQ(solver->time(), tout);
  const double e_dense = error_at(tout, solver->state());
  EXPECT_EQ(solver->advance(2.0, 2.0), dobibs::Integrator::Outcome::kReachedStop);
  EXPECT_EQ(solver->stats().steps, std::lround(2.0 / h));  // fixed steps, none extra for tout
  return {error_at(2.0, solver->state()), e_dense};
}

TEST(Rk4, ConvergesAtFourthOrderAtStepsAndInBetween) {
  // Global error C h^4 (1 + O(h)): halving h divides it by 16 (measured 16.00, 16.00, 16.00 for
  // h = 0.1 ... 0.0125). The continuous extension at a fixed fraction theta = 0.3 of a step has
  // local error O(h^4) on top of the global one: also 16 (measured 16.2, 16.1, 16.05). A
  // third-order method (or a second-order interpolant) would give 8 (or 4).
  double prev = 0.0, prev_dense = 0.0;
  for (double h : {0.1, 0.05, 0.025, 0.0125}) {
    const auto [e, e_dense] = errors(h, 1.0 + 0.3 * h);
    if (prev > 0.0) {
      EXPECT_NEAR(prev / e, 16.0, 0.5) << "h = " << h;
      EXPECT_NEAR(prev_dense / e_dense, 16.0, 1.0) << "h = " << h;
    }
    prev = e;
    prev_dense = e_dense;
  }
  EXPECT_LT(prev, 1e-9);  // 4.1e-10 at h = 0.0125
}

int root_cos(double, const double* y, double* g, void*) {
  g[0] = y[0];  // cos t: a root at pi / 2
  return 0;
}

TEST(Rk4, LocatesARootOnItsDenseOutput) {
  // The root of y1 = cos t at pi/2 is bisected on the continuous extension: its error is the
  // interpolant's, ~h^4 / 100 (h = 0.05: measured ~1e-7 in y, so ~1e-7 in t as |y1'| = 1); a root
  // taken at the end of the step would be off by up to h.
  dobibs::IntegratorParams p;
  p.method = dobibs::IntegratorParams::Method::kRk4;
  p.max_step = 0.05;
  auto solver = dobibs::make_integrator(2, p, &oscillator, nullptr, 1, &root_cos);
  const double y0[2] = {1.0, 0.0};
  solver->reinit(0.0, y0);
  ASSERT_EQ(solver->advance(3.0, 3.0), dobibs::Integrator::Outcome::kRoot);
  EXPECT_NEAR(solver->time(), M_PI / 2.0, 1e-6);
  EXPECT_EQ(solver->roots()[0], -1);  // decreasing through zero
  EXPECT_NEAR(solver->state()[0], 0.0, 1e-6);
}

}  // namespace rk4

}  // namespace
