// Compiled replacements for the serial N_Vector kernels the integrators spend their time in.
//
// Why: the distribution's SUNDIALS libraries are built without optimisation (their kernels keep
// every loop variable on the stack: ~14 instructions per multiply-add), and the state vectors
// here are short (17-40 components), so a profile of the paper scenario put half the run in
// N_VLinearSum / N_VScale / N_VLinearCombination (callgrind, docs/integrator-study.md).
//
// Each kernel performs the same floating-point operations, in the same order, as the path
// SUNDIALS takes for a serial vector with fused operations disabled (its default): the special
// cases of N_VLinearSum that round differently (a == b: a (x + y); a == -b: a (x - y)) are kept,
// and a linear combination is z = c0 x0, then z = c_i x_i + z for i = 1, 2, ... So the results
// are bit-identical to SUNDIALS' own kernels (tests/test_integrators.cpp compares them).
// Every kernel works element by element, so z may be any of its inputs.
#include "fast_nvector.hpp"

#include <nvector/nvector_serial.h>

#include <cmath>

namespace dobibs::sundials {

namespace {

inline double* data(N_Vector v) { return NV_DATA_S(v); }
inline long length(N_Vector v) { return static_cast<long>(NV_LENGTH_S(v)); }

void linear_sum(double a, N_Vector x, double b, N_Vector y, N_Vector z) {
  const double* xd = data(x);
  const double* yd = data(y);
  double* zd = data(z);
  const long n = length(z);
  if (a == b && a != 1.0 && a != -1.0) {
    for (long i = 0; i < n; ++i) zd[i] = a * (xd[i] + yd[i]);
  } else if (a == -b && a != 1.0 && a != -1.0) {
    for (long i = 0; i < n; ++i) zd[i] = a * (xd[i] - yd[i]);
  } else {
    // a x + b y; a coefficient of +-1 multiplies exactly, so this rounds as SUNDIALS' special
    // cases (x + y, x - y, c x + y, c x - y) do.
    for (long i = 0; i < n; ++i) zd[i] = a * xd[i] + b * yd[i];
  }
}

void scale(double c, N_Vector x, N_Vector z) {
  const double* xd = data(x);
  double* zd = data(z);
  const long n = length(z);
  for (long i = 0; i < n; ++i) zd[i] = c * xd[i];
}

void constant(double c, N_Vector z) {
  double* zd = data(z);
  const long n = length(z);
  for (long i = 0; i < n; ++i) zd[i] = c;
}

void prod(N_Vector x, N_Vector y, N_Vector z) {
  const double* xd = data(x);
  const double* yd = data(y);
  double* zd = data(z);
  const long n = length(z);
  for (long i = 0; i < n; ++i) zd[i] = xd[i] * yd[i];
}

void div(N_Vector x, N_Vector y, N_Vector z) {
  const double* xd = data(x);
  const double* yd = data(y);
  double* zd = data(z);
  const long n = length(z);
  for (long i = 0; i < n; ++i) zd[i] = xd[i] / yd[i];
}

void abs_value(N_Vector x, N_Vector z) {
  const double* xd = data(x);
  double* zd = data(z);
  const long n = length(z);
  for (long i = 0; i < n; ++i) zd[i] = std::fabs(xd[i]);
}

void inv(N_Vector x, N_Vector z) {
  const double* xd = data(x);
  double* zd = data(z);
  const long n = length(z);
  for (long i = 0; i < n; ++i) zd[i] = 1.0 / xd[i];
}

void add_const(N_Vector x, double b, N_Vector z) {
  const double* xd = data(x);
  double* zd = data(z);
  const long n = length(z);
  for (long i = 0; i < n; ++i) zd[i] = xd[i] + b;
}

double wsqr_sum(N_Vector x, N_Vector w) {
  const double* xd = data(x);
  const double* wd = data(w);
  const long n = length(x);
  double sum = 0.0;
  for (long i = 0; i < n; ++i) {
    const double p = xd[i] * wd[i];
    sum += p * p;
  }
  return sum;
}

double wrms_norm(N_Vector x, N_Vector w) {
  return std::sqrt(wsqr_sum(x, w) / static_cast<double>(length(x)));
}

double max_norm(N_Vector x) {
  const double* xd = data(x);
  const long n = length(x);
  double m = 0.0;
  for (long i = 0; i < n; ++i)
    if (std::fabs(xd[i]) > m) m = std::fabs(xd[i]);
  return m;
}

// z = (z if kAccumulate) + sum_k c[k] x_k[j], k = 0..M-1, term by term in k's order; M is a
// compile-time count so the k loop unrolls and the j loop vectorises.
template <int M, bool kAccumulate>
void combine(long n, const double* c, const double* const* x, double* z) {
  for (long j = 0; j < n; ++j) {
    double s = kAccumulate ? c[0] * x[0][j] + z[j] : c[0] * x[0][j];
    for (int k = 1; k < M; ++k) s = c[k] * x[k][j] + s;
    z[j] = s;
  }
}

template <bool kAccumulate>
void combine(int m, long n, const double* c, const double* const* x, double* z) {
  switch (m) {
    case 1:
      combine<1, kAccumulate>(n, c, x, z);
      break;
    case 2:
      combine<2, kAccumulate>(n, c, x, z);
      break;
    case 3:
      combine<3, kAccumulate>(n, c, x, z);
      break;
    case 4:
      combine<4, kAccumulate>(n, c, x, z);
      break;
    case 5:
      combine<5, kAccumulate>(n, c, x, z);
      break;
    case 6:
      combine<6, kAccumulate>(n, c, x, z);
      break;
    case 7:
      combine<7, kAccumulate>(n, c, x, z);
      break;
    default:
      combine<8, kAccumulate>(n, c, x, z);
      break;
  }
}

int linear_combination(int nvec, double* c, N_Vector* X, N_Vector z) {
  if (nvec < 1) return -1;
  double* zd = data(z);
  const long n = length(z);
  // ARKODE's largest tables combine 8 vectors at once (7-stage Dormand-Prince plus y); more are
  // taken 8 at a time. z = c0 x0 first, then z = c_i x_i + z: SUNDIALS' order.
  constexpr int kBlock = 8;
  const double* xs[kBlock];
  for (int i0 = 0; i0 < nvec; i0 += kBlock) {
    const int m = nvec - i0 < kBlock ? nvec - i0 : kBlock;
    for (int k = 0; k < m; ++k) xs[k] = data(X[i0 + k]);
    if (i0 == 0)
      combine<false>(m, n, c, xs, zd);
    else
      combine<true>(m, n, c + i0, xs, zd);
  }
  return 0;
}

int scale_add_multi(int nvec, double* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  if (nvec < 1) return -1;
  const double* xd = data(x);
  const long n = length(x);
  for (int i = 0; i < nvec; ++i) {
    const double* yd = data(Y[i]);
    double* zd = data(Z[i]);
    for (long j = 0; j < n; ++j) zd[j] = a[i] * xd[j] + yd[j];
  }
  return 0;
}

}  // namespace

void install_fast_kernels(N_Vector v) {
  N_Vector_Ops ops = v->ops;
  ops->nvlinearsum = &linear_sum;
  ops->nvconst = &constant;
  ops->nvprod = &prod;
  ops->nvdiv = &div;
  ops->nvscale = &scale;
  ops->nvabs = &abs_value;
  ops->nvinv = &inv;
  ops->nvaddconst = &add_const;
  ops->nvwrmsnorm = &wrms_norm;
  ops->nvwsqrsumlocal = &wsqr_sum;
  ops->nvmaxnorm = &max_norm;
  ops->nvmaxnormlocal = &max_norm;
  ops->nvlinearcombination = &linear_combination;
  ops->nvscaleaddmulti = &scale_add_multi;
}

}  // namespace dobibs::sundials
