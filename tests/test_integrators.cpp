// The integrators' own machinery: the compiled N_Vector kernels (src/sim/fast_nvector.cpp).
#include <gtest/gtest.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <cstring>
#include <random>
#include <vector>

#include "../src/sim/fast_nvector.hpp"

namespace {

// SUNDIALS' own serial kernels and the compiled ones on equal data must give equal bits:
// fast_nvector.cpp promises the same operations in the same order. Any reordering of a sum or
// any lost special case (a == b: a (x + y)) shows up as a differing last bit on random data.
class Kernels : public ::testing::Test {
 protected:
  static constexpr int kN = 37;  // odd: exercises any vectorised loop's remainder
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
    EXPECT_EQ(std::memcmp(NV_DATA_S(ref_[k]), NV_DATA_S(fast_[k]), kN * sizeof(double)), 0)
        << what;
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

}  // namespace
