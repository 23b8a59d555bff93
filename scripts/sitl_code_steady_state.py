#!/usr/bin/python3
"""Steady-state hover predictions for the authors' two code histories (docs/sitl-code-as-flown.md).

Vertical, level (R = I), v = 0, p_d vertical derivatives 0: the vertical components of the
authors' law as described in the doc, in the paper's symbols. Everything here is derived by hand
from the doc's equations; nothing is copied from the fork.
"""
import numpy as np
from scipy.optimize import brentq

M, G_CODE, G_TRUE, T_MAX = 1.6, 9.81, 9.80665, 31.0   # kg, code's g, jMAVSim g, 4 x 7.75 N
W_TRUE = M * G_TRUE                                     # real weight, N


def udot_ibs(e, u, dhat, k, dt_reset):
    """Vertical u' of the IBS law with delta1 = dt_reset * e (2019 reset-every-loop), v = 0."""
    k1, k2, k3, k4 = k[:4]
    d1 = dt_reset * e
    d2 = e + k1 * d1
    d2dot = k1 * e
    a2 = -d1 - k1 * e - k2 * d2
    d3 = -M * a2
    a3 = d2 / M + k3 * d3 + M * G_CODE + dhat + M * e + M * k2 * d2dot
    d4 = a3 - u
    f = M * G_CODE - u + dhat
    beta = d2dot / M + k3 * (f + M * e + M * k2 * d2dot) + k1 * f + k2 * f
    return beta + d3 + k4 * d4


def udot_bs(e, u, dhat, k):
    """Vertical u' of the commented-out BS block (gains k1..k3 used), v = 0."""
    k1, k2, k3 = k[:3]
    dd2 = M * k1 * e
    a2 = M * G_CODE + dhat + e / M + k2 * dd2
    dd3 = a2 - u
    f = M * G_CODE - u + dhat
    beta = k1 * f + k2 * f
    return beta + dd2 + k3 * dd3


def thrust_2019(F):
    """Real total thrust for the 2019 command F (N): 31 N x clamp((F - 15.68)/110 + 0.63)."""
    return T_MAX * np.clip((F - 15.68) / 110.0 + 0.63, 0.25, 0.70)


def thrust_2020(u):
    return T_MAX * np.clip((u - 15.7) / 60.0 + 0.51, 0.25, 0.70)


def hover_2019(observer, dt, law="ibs", k=(4, 4, 4, 4, 4), z3_stall=-6.0):
    """2019, ANCL2 steady state: u_law = dt*u'(u_law) (integrators zeroed every loop),
    thrust = u_law + 4(8.1 e + 4.5 dt e) (+ 4*4.5 v, v = 0); observer z3 stalls at -6."""
    dhat = z3_stall if observer else 0.0

    def u_law(e):
        # fixed point u = dt * u'(e, u): u' is affine in u
        f = (lambda uu: udot_ibs(e, uu, dhat, k, dt)) if law == "ibs" else (lambda uu: udot_bs(e, uu, dhat, k))
        a0, a1 = f(0.0), f(1.0) - f(0.0)
        return dt * a0 / (1.0 - dt * a1)

    def residual(e):
        F = u_law(e) + 4.0 * (8.1 * e + 4.5 * dt * e)
        return thrust_2019(F) - W_TRUE

    e = brentq(residual, -1.0, 1.0)
    u = u_law(e)
    # observer fixed point check: h3 = -k_df (dhat + m g - u); negative -> z3 keeps pushing on the -6 stall
    h3_sign = np.sign(-(dhat + M * G_CODE - u))
    return e, u, u + 4.0 * (8.1 * e + 4.5 * dt * e), h3_sign


def hover_2020():
    u = brentq(lambda uu: thrust_2020(uu) - W_TRUE, 0.0, 30.0)
    return u, -(M * G_CODE - u)


def bs_2020_no_dob_error(k):
    """BS (source edit) without observer, 2020 map: steady e solving u'(e, u_hover, 0) = 0."""
    u, _ = hover_2020()
    return brentq(lambda e: udot_bs(e, u, 0.0, k), -2.0, 2.0)


if __name__ == "__main__":
    print("real weight m g (jMAVSim) = %.4f N; model m g (code) = %.4f N" % (W_TRUE, M * G_CODE))
    u20, d20 = hover_2020()
    print("2020: hover u = %.3f N (normalised %.4f); DOB steady d3_hat = -(m g - u) = %.3f N"
          % (u20, (u20 - 15.7) / 60 + 0.51, d20))
    for k in ((2, 2, 2, 2, 2), (4, 4, 4, 4, 4)):
        print("2020 BS (edited in), no DOB, gains %g: steady e_z = %+.4f m" % (k[0], bs_2020_no_dob_error(k)))
    F_req = 15.68 + 110.0 * (W_TRUE / T_MAX - 0.63)
    print("2019: thrust command needed at hover F = %.3f N (normalised %.4f)" % (F_req, W_TRUE / T_MAX))
    for law in ("ibs", "bs"):
        for obs in (False, True):
            for dt in (0.020, 0.0225, 0.025):
                e, u, F, s = hover_2019(obs, dt, law)
                print("2019 %-3s %-6s dt=%.4f: u_law = %.3f N, e_z = %+.4f m, F = %.3f N, d3_hat = %s, h3 %s"
                      % (law.upper(), "DOB" if obs else "no-DOB", dt, u, e, F,
                         "-6.0 (stall)" if obs else "0", ("<0 (stall holds)" if s < 0 else ">=0") if obs else "n/a"))
