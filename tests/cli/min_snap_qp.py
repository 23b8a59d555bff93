"""Minimum snap against an independent solve of the same quadratic program.

Runs the GoogleTest MinSnapExport.Cases (waypoints with times given or allocated, with yaw; a
single segment; twelve random waypoints), then solves, per channel, the minimum-snap problem in
coefficient space - degree-7 polynomials per segment in normalised time, the cost
sum_k T_k^-7 c_k^T Q c_k, equality constraints for the waypoints at both ends of every segment,
continuity of the 1st to 4th derivatives at interior waypoints (in seconds) and rest (velocity,
acceleration, jerk zero) at both ends - as one KKT system with numpy. For the first case the same
program is also solved with scipy.optimize.minimize (SLSQP) from a perturbed start. The C++
solution (Hermite knot form, unconstrained in the free knot derivatives) must match: sampled
p..p'''' within 1e-7 of each channel's scale and costs within 1e-9 relative (KKT), 1e-5 (SLSQP).
"""
import math
import os
import subprocess
import sys
import tempfile

import numpy as np
from scipy.optimize import minimize


def read(path):
    cases, cur = [], None
    with open(path) as f:
        for line in f:
            tok = line.split()
            if tok[0] == "case":
                cur = {"t": [], "w": [], "cost": {}, "samples": []}
                cases.append(cur)
            elif tok[0] == "waypoint":
                vals = [float(v) for v in tok[1:]]
                cur["t"].append(vals[0])
                cur["w"].append(vals[1:])
            elif tok[0] == "cost":
                cur["cost"][int(tok[1])] = float(tok[2])
            elif tok[0] == "sample":
                cur["samples"].append((float(tok[1]), int(tok[2]), [float(v) for v in tok[3:]]))
    return cases


def fall(k, j):
    return math.factorial(k) // math.factorial(k - j) if j <= k else 0


def snap_cost(D=7, m=4):
    Q = np.zeros((D + 1, D + 1))
    for k in range(m, D + 1):
        for l in range(m, D + 1):
            Q[k, l] = fall(k, m) * fall(l, m) / (k + l - 2 * m + 1)
    return Q


def deriv_row(tau, j, T, D=7):
    """Row r with r . c = d^j p / dt^j at normalised time tau (segment length T)."""
    return np.array([fall(k, j) * tau ** (k - j) if k >= j else 0.0 for k in range(D + 1)]) / T ** j


def problem(times, values):
    M = len(times) - 1
    n = 8 * M
    T = np.diff(times)
    H = np.zeros((n, n))
    Q = snap_cost()
    for k in range(M):
        H[8 * k:8 * k + 8, 8 * k:8 * k + 8] = Q / T[k] ** 7
    A, b = [], []

    def row(k, tau, j):
        r = np.zeros(n)
        r[8 * k:8 * k + 8] = deriv_row(tau, j, T[k])
        return r

    for k in range(M):
        A.append(row(k, 0.0, 0)), b.append(values[k])
        A.append(row(k, 1.0, 0)), b.append(values[k + 1])
    for k in range(M - 1):
        for j in range(1, 5):
            A.append(row(k, 1.0, j) - row(k + 1, 0.0, j)), b.append(0.0)
    for j in range(1, 4):
        A.append(row(0, 0.0, j)), b.append(0.0)
        A.append(row(M - 1, 1.0, j)), b.append(0.0)
    return H, np.array(A), np.array(b), T


def kkt(H, A, b):
    n, p = H.shape[0], A.shape[0]
    K = np.block([[2 * H, A.T], [A, np.zeros((p, p))]])
    sol = np.linalg.lstsq(K, np.concatenate([np.zeros(n), b]), rcond=None)[0]
    return sol[:n]


def evaluate(c, times, T, t, j):
    k = min(max(np.searchsorted(times, t, side="right") - 1, 0), len(T) - 1)
    tau = (t - times[k]) / T[k]
    return deriv_row(tau, j, T[k]) @ c[8 * k:8 * k + 8]


def main():
    tests = sys.argv[1]
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "minsnap.txt")
        env = dict(os.environ, DOBIBS_MINSNAP_EXPORT=path)
        subprocess.run([tests, "--gtest_filter=MinSnapExport.*"], check=True, env=env,
                       stdout=subprocess.DEVNULL)
        cases = read(path)
    ok = True
    worst_sample = worst_cost = 0.0
    for ci, case in enumerate(cases):
        times = np.array(case["t"])
        W = np.array(case["w"])
        for ch in range(W.shape[1]):
            H, A, b, T = problem(times, W[:, ch])
            c = kkt(H, A, b)
            J = c @ H @ c
            rel = abs(J - case["cost"][ch]) / max(J, 1e-300)
            worst_cost = max(worst_cost, rel)
            samples = [(t, d) for t, chs, d in case["samples"] if chs == ch]
            scale = [max(abs(d[j]) for _, d in samples) + 1e-12 for j in range(5)]
            for t, dv in samples:
                for j in range(5):
                    e = abs(evaluate(c, times, T, t, j) - dv[j]) / scale[j]
                    worst_sample = max(worst_sample, e)
            if ci == 0:
                # scipy's SLSQP on the same program, from the KKT solution perturbed.
                rng = np.random.default_rng(ch)
                x0 = c + 0.1 * rng.standard_normal(c.size)
                res = minimize(lambda x: x @ H @ x, x0, jac=lambda x: 2 * H @ x,
                               constraints=[{"type": "eq", "fun": lambda x: A @ x - b,
                                             "jac": lambda x: A}],
                               method="SLSQP", options={"ftol": 1e-14, "maxiter": 500})
                Js = res.x @ H @ res.x
                rs = abs(Js - case["cost"][ch]) / J
                print(f"case 0 channel {ch}: C++ cost {case['cost'][ch]:.12g}, KKT {J:.12g}, "
                      f"SLSQP {Js:.12g} (relative difference {rs:.1e}; {res.message})")
                # SLSQP may stop on "positive directional derivative" at the optimum: judge it
                # by its cost and its constraint residual, not its status flag.
                viol = np.abs(A @ res.x - b).max()
                ok = ok and rs < 1e-5 and viol < 1e-8
    print(f"{len(cases)} cases: worst sample difference {worst_sample:.2e} (of the channel's "
          f"scale per derivative), worst cost difference {worst_cost:.2e} (relative)")
    ok = ok and worst_sample < 1e-7 and worst_cost < 1e-9
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
