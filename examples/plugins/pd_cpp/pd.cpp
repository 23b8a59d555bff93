// The cascaded PD law of examples/plugins/pd/pd.c, written with dobibs/plugin.hpp: the same
// arithmetic in the same order (so the two fly bit-identical), the declarations as static
// members, channels by name and errors as exceptions (docs/plugins.md, "Writing it in C++").
//   e_p = p - p_d,  e_v = v - p_d',  a = ff p_d'' - k_p e_p - k_d e_v - k_i xi,  xi' = e_p
//   F = m (g e3 - a),  f = F . (R e3),  b3d = F / |F|,  b1d = [cos psi_d, sin psi_d, 0]
//   b2d = b3d x b1d / |b3d x b1d|,  R_d = [b2d x b3d, b2d, b3d]
//   e_R = 1/2 (R_d^T R - R^T R_d)^v,  omega_dot = -k_R e_R - k_omega omega
//   tau = J omega_dot + omega x J omega
#include <cmath>

#include "dobibs/plugin.hpp"

namespace {

using dobibs::plugin::Error;

void cross(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

bool all_finite(const double* a, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(a[i])) return false;
  return true;
}

struct Pd {
  static constexpr const char* name = "PD (C++)";
  static constexpr const char* description = "cascaded PD position/attitude law (pd_cpp)";
  static constexpr int32_t state_update = DOBIBS_STATE_DERIVATIVE;
  static constexpr dobibs_param params[] = {
      {"k_p", DOBIBS_PARAM_REAL, 4.0, 0.0, 1e4, "1/s^2", "position gain"},
      {"k_d", DOBIBS_PARAM_REAL, 3.0, 0.0, 1e4, "1/s", "velocity gain"},
      {"k_i", DOBIBS_PARAM_REAL, 0.0, 0.0, 1e4, "1/s^3", "integral gain on the position error"},
      {"k_R", DOBIBS_PARAM_REAL, 150.0, 0.0, 1e6, "1/s^2", "attitude gain"},
      {"k_omega", DOBIBS_PARAM_REAL, 25.0, 0.0, 1e4, "1/s", "body-rate gain"},
      {"psi_d", DOBIBS_PARAM_REAL, 0.0, -3.141592653589793, 3.141592653589793, "rad", "heading"},
      {"feedforward", DOBIBS_PARAM_BOOLEAN, 1.0, 0.0, 1.0, "1", "add the reference acceleration"},
  };
  static constexpr dobibs_channel states[] = {
      {"xi", 3, "m s", "integral of the position error, xi' = e_p"}};
  static constexpr dobibs_channel logs[] = {
      {"xi", 3, "m s", "the state, logged so that traces carry it (eval-controller --trace)"},
      {"e_p", 3, "m", "position error p - p_d in N"},
      {"a_cmd", 3, "m/s^2", "commanded acceleration in N"},
      {"e_R", 3, "1", "attitude error (R_d^T R - R^T R_d)^v / 2"},
  };

  explicit Pd(const dobibs::plugin::Setup& s)
      : k_p(s.param("k_p")),
        k_d(s.param("k_d")),
        k_i(s.param("k_i")),
        k_R(s.param("k_R")),
        k_omega(s.param("k_omega")),
        psi_d(s.param("psi_d")),
        ff(s.param("feedforward")),
        m(s.mass()),
        g(s.gravity()),
        J{s.inertia(0), s.inertia(1), s.inertia(2)} {
    if (k_R <= 0.0 || k_omega <= 0.0)
      throw Error("k_R and k_omega must be positive (the attitude loop is unstable)");
  }

  void reset(const dobibs::plugin::Input&, dobibs::plugin::Values) {}  // xi(0) = 0

  void step(const dobibs::plugin::Input& in, dobibs::plugin::Output& out) {
    const dobibs_input& x = in.raw();
    const auto xi = in.state("xi");
    // The host never passes non-finite numbers; a law should still refuse them.
    if (!all_finite(x.p, 3) || !all_finite(x.v, 3) || !all_finite(x.R, 9) ||
        !all_finite(x.omega, 3) || !all_finite(x.ref[0], 15) || !all_finite(xi.data, 3))
      throw Error("non-finite input");
    double e_p[3], a[3], F[3], b1d[3], b2[3], b1[3], Rd[9], E[9], e_R[3], wd[3], Jw[3], wJw[3];
    auto dxi = out.state_update("xi");
    for (int i = 0; i < 3; ++i) {
      e_p[i] = x.p[i] - x.ref[0][i];
      a[i] = ff * x.ref[2][i] - k_p * e_p[i] - k_d * (x.v[i] - x.ref[1][i]) - k_i * xi[i];
      F[i] = -m * a[i];
      dxi[i] = e_p[i];
    }
    F[2] += m * g;
    double norm = std::sqrt(F[0] * F[0] + F[1] * F[1] + F[2] * F[2]);
    if (!(norm > 1e-9)) throw Error("the desired thrust vector vanished");
    const double thrust = (F[0] * x.R[2] + F[1] * x.R[5] + F[2] * x.R[8]);
    for (double& f : F) f /= norm;  // b3d
    b1d[0] = std::cos(psi_d);
    b1d[1] = std::sin(psi_d);
    b1d[2] = 0.0;
    cross(F, b1d, b2);
    norm = std::sqrt(b2[0] * b2[0] + b2[1] * b2[1] + b2[2] * b2[2]);
    if (!(norm > 1e-9)) throw Error("the thrust vector is horizontal along b1d");
    for (double& b : b2) b /= norm;
    cross(b2, F, b1);
    for (int i = 0; i < 3; ++i) {
      Rd[3 * i + 0] = b1[i];
      Rd[3 * i + 1] = b2[i];
      Rd[3 * i + 2] = F[i];
    }
    // E = R_d^T R - R^T R_d
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double s = 0.0;
        for (int k = 0; k < 3; ++k)
          s += Rd[3 * k + i] * x.R[3 * k + j] - x.R[3 * k + i] * Rd[3 * k + j];
        E[3 * i + j] = s;
      }
    e_R[0] = 0.5 * E[7];
    e_R[1] = 0.5 * E[2];
    e_R[2] = 0.5 * E[3];
    for (int i = 0; i < 3; ++i) {
      wd[i] = -k_R * e_R[i] - k_omega * x.omega[i];
      Jw[i] = J[i] * x.omega[i];
    }
    cross(x.omega, Jw, wJw);
    out.command(thrust, J[0] * wd[0] + wJw[0], J[1] * wd[1] + wJw[1], J[2] * wd[2] + wJw[2]);
    out.angular_acceleration(wd[0], wd[1], wd[2]);
    if (out.logging()) {
      auto log_xi = out.log("xi"), log_e = out.log("e_p"), log_a = out.log("a_cmd"),
           log_R = out.log("e_R");
      for (int i = 0; i < 3; ++i) {
        log_xi[i] = xi[i];
        log_e[i] = e_p[i];
        log_a[i] = a[i];
        log_R[i] = e_R[i];
      }
    }
  }

  double k_p, k_d, k_i, k_R, k_omega, psi_d, ff, m, g, J[3];
};

}  // namespace

DOBIBS_PLUGIN(Pd)
