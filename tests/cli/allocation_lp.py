"""Thrust-priority allocation of six- and eight-rotor layouts against scipy.

Runs the GoogleTest AllocationExport.ThrustPriority (hexa_x, hexa_plus, octo_x, and a canted,
off-centre hexa with unequal rotors and an idle thrust; random demands, many saturating), then
recomputes every demand independently with scipy.optimize.linprog (HiGHS):
  T* = T clamped to [min, max of B_0 f s.t. B_1..3 f = 0, lo <= f <= hi],
  s* = max s s.t. B f = [T*, s tau_x, s tau_y, 0],            0 <= s <= 1,
  k* = max k s.t. B f = [T*, tau_x, tau_y, k tau_z] if s* = 1, 0 <= k <= 1 (else k* = 0),
and the rotor thrusts as the point of {B f = w*, lo <= f <= hi} nearest to B^+ w* (scipy's SLSQP).
The C++ wrench must equal w* within 1e-8 (relative to the demand), its rotor thrusts be within
the limits and within 1e-5 of the nearest point (SLSQP's accuracy).
"""
import os
import subprocess
import sys
import tempfile

import numpy as np
from scipy.optimize import linprog, minimize


def read(path):
    layouts = []
    cur = None
    with open(path) as f:
        for line in f:
            tok = line.split()
            k, v = tok[0], [float(x) for x in tok[1:]]
            if k == "layout":
                cur = {"B": [], "cases": []}
                layouts.append(cur)
            elif k == "B":
                cur["B"].append(v)
            elif k in ("lo", "hi"):
                cur[k] = np.array(v)
            elif k == "demand":
                cur["cases"].append({"demand": np.array(v)})
            elif k == "result":
                cur["cases"][-1]["result"] = np.array(v)
    for lay in layouts:
        lay["B"] = np.array(lay["B"])
    return layouts


def largest_fraction(B, lo, hi, base, d):
    """max s in [0, 1] with B f = base + s d, lo <= f <= hi."""
    n = B.shape[1]
    c = np.zeros(n + 1)
    c[-1] = -1.0
    A = np.hstack([B, -d[:, None]])
    res = linprog(c, A_eq=A, b_eq=base, bounds=list(zip(lo, hi)) + [(0.0, 1.0)], method="highs")
    return res.x[-1] if res.status == 0 else None


def main():
    tests = sys.argv[1]
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "alloc.txt")
        env = dict(os.environ, DOBIBS_ALLOCATION_EXPORT=path)
        subprocess.run([tests, "--gtest_filter=AllocationExport.*"], check=True, env=env,
                       stdout=subprocess.DEVNULL)
        layouts = read(path)
    worst_w = worst_f = worst_bound = 0.0
    saturated = total = 0
    for lay in layouts:
        B, lo, hi = lay["B"], lay["lo"], lay["hi"]
        n = B.shape[1]
        Bp = np.linalg.pinv(B)
        bounds = list(zip(lo, hi))
        t_hi = -linprog(-B[0], A_eq=B[1:], b_eq=np.zeros(3), bounds=bounds, method="highs").fun
        t_lo = linprog(B[0], A_eq=B[1:], b_eq=np.zeros(3), bounds=bounds, method="highs").fun
        for case in lay["cases"]:
            T, tau = case["demand"][0], case["demand"][1:]
            total += 1
            exact = Bp @ np.array([T, *tau])
            if np.all(exact >= lo) and np.all(exact <= hi):
                w = np.array([T, *tau])
                f_ref = exact
            else:
                saturated += 1
                Ts = min(max(T, t_lo), t_hi)
                s = largest_fraction(B, lo, hi, np.array([Ts, 0, 0, 0]),
                                     np.array([0, tau[0], tau[1], 0]))
                if s > 1 - 1e-9:
                    s = 1.0
                w = np.array([Ts, s * tau[0], s * tau[1], 0.0])
                if s == 1.0:
                    k = largest_fraction(B, lo, hi, w, np.array([0, 0, 0, tau[2]]))
                    w[3] = k * tau[2]
                fp = Bp @ w
                res = minimize(lambda f: (f - fp) @ (f - fp), case["result"],
                               jac=lambda f: 2 * (f - fp), bounds=bounds,
                               constraints=[{"type": "eq", "fun": lambda f: B @ f - w,
                                             "jac": lambda f: B}],
                               method="SLSQP", options={"ftol": 1e-15, "maxiter": 1000})
                f_ref = res.x
            f = case["result"]
            scale = np.abs(case["demand"]).max() + 1
            worst_w = max(worst_w, np.abs(B @ f - w).max() / scale)
            worst_f = max(worst_f, np.abs(f - f_ref).max() / (hi.max()))
            worst_bound = max(worst_bound, max((lo - f).max(), (f - hi).max(), 0.0))
    print(f"{len(layouts)} layouts, {total} demands ({saturated} saturated): worst wrench "
          f"difference {worst_w:.2e} (relative), worst rotor difference to the nearest point "
          f"{worst_f:.2e} (of T_max), worst limit violation {worst_bound:.1e} N")
    ok = saturated >= total // 2 and worst_w < 1e-8 and worst_f < 1e-5 and worst_bound < 1e-12
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
