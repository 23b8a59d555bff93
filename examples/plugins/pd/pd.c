/* A cascaded PD law as a dobibs-sim plug-in (docs/plugins.md): position PD (with an optional
 * integral, the law's one state) -> desired thrust vector -> attitude PD on SO(3).
 * NED world frame N, FRD body frame B, thrust f along -b3:
 *   e_p = p - p_d,  e_v = v - p_d',  a = ff p_d'' - k_p e_p - k_d e_v - k_i xi,  xi' = e_p
 *   F = m (g e3 - a),  f = F . (R e3),  b3d = F / |F|,  b1d = [cos psi_d, sin psi_d, 0]
 *   b2d = b3d x b1d / |b3d x b1d|,  R_d = [b2d x b3d, b2d, b3d]
 *   e_R = 1/2 (R_d^T R - R^T R_d)^v,  omega_dot = -k_R e_R - k_omega omega
 *   tau = J omega_dot + omega x J omega */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "dobibs/plugin.h"

enum { K_P, K_D, K_I, K_R, K_OMEGA, PSI_D, FEEDFORWARD, N_PARAMS };

static const dobibs_param kParams[N_PARAMS] = {
    {"k_p", DOBIBS_PARAM_REAL, 4.0, 0.0, 1e4, "1/s^2", "position gain"},
    {"k_d", DOBIBS_PARAM_REAL, 3.0, 0.0, 1e4, "1/s", "velocity gain"},
    {"k_i", DOBIBS_PARAM_REAL, 0.0, 0.0, 1e4, "1/s^3", "integral gain on the position error"},
    {"k_R", DOBIBS_PARAM_REAL, 150.0, 0.0, 1e6, "1/s^2", "attitude gain"},
    {"k_omega", DOBIBS_PARAM_REAL, 25.0, 0.0, 1e4, "1/s", "body-rate gain"},
    {"psi_d", DOBIBS_PARAM_REAL, 0.0, -3.141592653589793, 3.141592653589793, "rad", "heading"},
    {"feedforward", DOBIBS_PARAM_BOOLEAN, 1.0, 0.0, 1.0, "1", "add the reference acceleration"},
};
static const dobibs_channel kStates[] = {
    {"xi", 3, "m s", "integral of the position error, xi' = e_p"}};
static const dobibs_channel kLogs[] = {
    {"xi", 3, "m s", "the state, logged so that traces carry it (eval-controller --trace)"},
    {"e_p", 3, "m", "position error p - p_d in N"},
    {"a_cmd", 3, "m/s^2", "commanded acceleration in N"},
    {"e_R", 3, "1", "attitude error (R_d^T R - R^T R_d)^v / 2"},
};

typedef struct {
  double k[N_PARAMS];
  double m, J[3], g;
} Pd;

static int fail(char* error, size_t size, const char* what) {
  snprintf(error, size, "%s", what);
  return DOBIBS_ERROR;
}

static int pd_create(const dobibs_setup* s, void** instance, char* error, size_t size) {
  Pd* pd;
  int i;
  if (s->param_count != N_PARAMS) return fail(error, size, "expected 7 parameters");
  if (s->params[K_R] <= 0.0 || s->params[K_OMEGA] <= 0.0)
    return fail(error, size, "k_R and k_omega must be positive (the attitude loop is unstable)");
  pd = (Pd*)calloc(1, sizeof *pd);
  if (!pd) return fail(error, size, "out of memory");
  for (i = 0; i < N_PARAMS; ++i) pd->k[i] = s->params[i];
  pd->m = s->model.mass;
  pd->g = s->model.gravity;
  for (i = 0; i < 3; ++i) pd->J[i] = s->model.inertia[i];
  *instance = pd;
  return DOBIBS_OK;
}

static int pd_reset(void* instance, const dobibs_input* in, double* x0, int32_t n, char* error,
                    size_t size) {
  (void)instance, (void)in, (void)error, (void)size;
  for (int32_t i = 0; i < n; ++i) x0[i] = 0.0;
  return DOBIBS_OK;
}

static int all_finite(const double* a, int n) {
  for (int i = 0; i < n; ++i)
    if (!isfinite(a[i])) return 0;
  return 1;
}

static void cross(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

static int pd_step(void* instance, const dobibs_input* in, dobibs_output* out, char* error,
                   size_t size) {
  const Pd* pd = (const Pd*)instance;
  double e_p[3], a[3], F[3], b1d[3], b2[3], b1[3], Rd[9], E[9], e_R[3], wd[3], Jw[3], wJw[3];
  double norm;
  int i, j, k;
  /* The host never passes non-finite numbers; a law should still refuse them. */
  if (!all_finite(in->p, 3) || !all_finite(in->v, 3) || !all_finite(in->R, 9) ||
      !all_finite(in->omega, 3) || !all_finite(in->ref[0], 15) || !all_finite(in->x, 3))
    return fail(error, size, "non-finite input");
  for (i = 0; i < 3; ++i) {
    e_p[i] = in->p[i] - in->ref[0][i];
    a[i] = pd->k[FEEDFORWARD] * in->ref[2][i] - pd->k[K_P] * e_p[i] -
           pd->k[K_D] * (in->v[i] - in->ref[1][i]) - pd->k[K_I] * in->x[i];
    F[i] = -pd->m * a[i];
    out->x_update[i] = e_p[i];
  }
  F[2] += pd->m * pd->g;
  norm = sqrt(F[0] * F[0] + F[1] * F[1] + F[2] * F[2]);
  if (!(norm > 1e-9)) return fail(error, size, "the desired thrust vector vanished");
  out->thrust = (F[0] * in->R[2] + F[1] * in->R[5] + F[2] * in->R[8]);
  for (i = 0; i < 3; ++i) F[i] /= norm; /* b3d */
  b1d[0] = cos(pd->k[PSI_D]);
  b1d[1] = sin(pd->k[PSI_D]);
  b1d[2] = 0.0;
  cross(F, b1d, b2);
  norm = sqrt(b2[0] * b2[0] + b2[1] * b2[1] + b2[2] * b2[2]);
  if (!(norm > 1e-9)) return fail(error, size, "the thrust vector is horizontal along b1d");
  for (i = 0; i < 3; ++i) b2[i] /= norm;
  cross(b2, F, b1);
  for (i = 0; i < 3; ++i) {
    Rd[3 * i + 0] = b1[i];
    Rd[3 * i + 1] = b2[i];
    Rd[3 * i + 2] = F[i];
  }
  /* E = R_d^T R - R^T R_d */
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) {
      double s = 0.0;
      for (k = 0; k < 3; ++k)
        s += Rd[3 * k + i] * in->R[3 * k + j] - in->R[3 * k + i] * Rd[3 * k + j];
      E[3 * i + j] = s;
    }
  e_R[0] = 0.5 * E[7];
  e_R[1] = 0.5 * E[2];
  e_R[2] = 0.5 * E[3];
  for (i = 0; i < 3; ++i) {
    wd[i] = -pd->k[K_R] * e_R[i] - pd->k[K_OMEGA] * in->omega[i];
    Jw[i] = pd->J[i] * in->omega[i];
  }
  cross(in->omega, Jw, wJw);
  for (i = 0; i < 3; ++i) {
    out->torque[i] = pd->J[i] * wd[i] + wJw[i];
    out->angular_acceleration[i] = wd[i];
  }
  out->has_angular_acceleration = 1;
  if (out->log)
    for (i = 0; i < 3; ++i) {
      out->log[i] = in->x[i];
      out->log[3 + i] = e_p[i];
      out->log[6 + i] = a[i];
      out->log[9 + i] = e_R[i];
    }
  return DOBIBS_OK;
}

static void pd_destroy(void* instance) { free(instance); }

static const dobibs_plugin kTable = {DOBIBS_PLUGIN_ABI_VERSION,
                                     sizeof(dobibs_plugin),
                                     "PD",
                                     "cascaded PD position/attitude law (examples/plugins/pd)",
                                     DOBIBS_STATE_DERIVATIVE,
                                     kParams,
                                     N_PARAMS,
                                     kStates,
                                     1,
                                     kLogs,
                                     sizeof kLogs / sizeof kLogs[0],
                                     pd_create,
                                     pd_reset,
                                     pd_step,
                                     pd_destroy};

DOBIBS_PLUGIN_EXPORT const dobibs_plugin* dobibs_plugin_entry(uint32_t host_abi_version) {
  return host_abi_version == DOBIBS_PLUGIN_ABI_VERSION ? &kTable : NULL;
}
