#!/usr/bin/python3
"""`dobibs-sim eval-controller` against an independent implementation of the law.

usage: eval_controller.py DOBIBS_SIM_BINARY

Writes random states (positions, velocities, attitudes, rates, controller states, times on the
figure-8 and a supplied reference) to a CSV, runs eval-controller for each variant with CSV and
JSON output, and compares every intermediate with a NumPy implementation written directly from
the errata's appendix (docs/errata.md), not from the C++ code. Agreement must be
1e-10 relative (the two evaluate the same algebra in a different order; round-off is ~1e-13).
"""

import csv
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

M, G = 1.6, 9.81
J = np.array([0.03, 0.03, 0.05])
K1 = K2 = K3 = K4 = K5 = 4.0
KDF = 0.5
N3 = np.array([0.0, 0.0, 1.0])


def quat_to_R(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def law(iota, o, p, v, R, w, d1, z, u, pd):
    """The errata's appendix, line by line."""
    b1, b2, b3 = R[:, 0], R[:, 1], R[:, 2]
    b3d = R @ np.array([w[1], -w[0], 0.0])
    P = np.eye(3) - np.outer(b3, b3)
    F = M * G * N3 - u * b3
    dh = (z + KDF * M * v) if o else np.zeros(3)
    zdot = -KDF * dh - KDF * F
    e, ev = p - pd[0], v - pd[1]
    d1dot = iota * e
    a1 = pd[0] - iota * K1 * d1
    d2 = e + iota * K1 * d1
    d2dot = ev + iota * K1 * e
    a2 = pd[1] - iota * d1 - iota * K1 * e - K2 * d2
    d3 = M * (v - a2)
    h = M * iota * e + M * iota * K1 * ev - M * pd[2] + M * K2 * d2dot
    a3 = d2 / M + K3 * d3 + M * G * N3 + dh + h
    d4 = a3 - u * b3
    ahat = (F + dh) / M
    d3dot = F + dh + h
    beta = (d2dot / M + K3 * d3dot + M * iota * (1 + K1 * K2) * ev
            + M * (iota * K1 + K2) * (ahat - pd[2]) - M * pd[3])
    q = beta + d3 + K4 * d4
    udot = b3 @ q
    a4 = q - udot * b3
    d5 = a4 - u * b3d
    Tdot = udot * b3 + u * b3d
    d2dd = ahat - pd[2] + iota * K1 * ev
    hdot = M * iota * (1 + K1 * K2) * ev + M * (iota * K1 + K2) * (ahat - pd[2]) - M * pd[3]
    d3dd = -Tdot + hdot
    betadot = (d2dd / M + K3 * d3dd + M * iota * (1 + K1 * K2) * (ahat - pd[2])
               + M * (iota * K1 + K2) * (-Tdot / M - pd[3]) - M * pd[4])
    d4dot = beta - Tdot
    qdot = betadot + d3dot + K4 * d4dot
    a4dot = -(np.outer(b3d, b3) + np.outer(b3, b3d)) @ q + P @ qdot
    S2n3 = np.array([w[0] * w[2], w[1] * w[2], -(w[0] ** 2 + w[1] ** 2)])
    r = a4dot + d4 + K5 * d5 - udot * b3d - u * (R @ S2n3)
    wdot = np.array([-(b2 @ r) / u, (b1 @ r) / u, 0.0])
    tau = J * wdot + np.cross(w, J * w)
    V5 = 0.5 * sum(x @ x for x in (iota * d1, d2, d3, d4, d5))
    return {"thrust": u, "torque": tau, "d_hat": dh, "delta1": iota * d1, "delta2": d2,
            "delta3": d3, "delta4": d4, "delta5": d5, "alpha1": a1, "alpha2": a2, "alpha3": a3,
            "alpha4": a4, "beta": beta, "omega_dot": wdot, "u_dot": udot, "V5": V5,
            "xdot_delta1": d1dot, "xdot_z": zdot}


def main():
    binary = sys.argv[1]
    rng = np.random.default_rng(20201214)
    passed = failed = 0
    variants = {"bs": (0, 0), "dob_bs": (0, 1), "ibs": (1, 0), "dob_ibs": (1, 1)}
    with tempfile.TemporaryDirectory() as tmp:
        rows = []
        for _ in range(50):
            q = rng.normal(size=4)
            q[1:3] *= 0.3
            row = {"t": rng.uniform(0, 40)}
            row.update({f"p_{a}": x for a, x in zip("xyz", rng.normal(size=3) + [1, 0, -1])})
            row.update({f"v_{a}": x for a, x in zip("xyz", rng.normal(size=3))})
            row.update({f"q_{a}": x for a, x in zip("wxyz", q)})
            row.update({f"omega_{a}": x for a, x in zip("xyz", 0.5 * rng.normal(size=3))})
            row.update({f"delta1_{a}": x for a, x in zip("xyz", 0.3 * rng.normal(size=3))})
            row.update({f"z_{a}": x for a, x in zip("xyz", rng.normal(size=3))})
            row["u"] = rng.uniform(8, 25)
            for d in range(5):
                row.update({f"pd{d}_{a}": x for a, x in zip("xyz", rng.normal(size=3) / (1 + d))})
            rows.append(row)
        src = os.path.join(tmp, "states.csv")
        with open(src, "w", newline="") as f:
            wr = csv.DictWriter(f, fieldnames=list(rows[0]))
            wr.writeheader()
            for r in rows:
                wr.writerow({k: repr(v) for k, v in r.items()})
        for name, (iota, o) in variants.items():
            out = os.path.join(tmp, f"{name}.json")
            res = subprocess.run([binary, "eval-controller", src, "--set", f"controller.type={name}",
                                  "-o", out], capture_output=True, text=True, timeout=60)
            if res.returncode != 0:
                print(f"FAIL {name}: exit {res.returncode}: {res.stderr.strip()}")
                failed += 1
                continue
            got = json.load(open(out))
            worst = 0.0
            for r, g in zip(rows, got):
                vec = lambda pre: np.array([r[f"{pre}_{a}"] for a in "xyz"])
                pd = [np.array([r[f"pd{d}_{a}"] for a in "xyz"]) for d in range(5)]
                R = quat_to_R(np.array([r[f"q_{a}"] for a in "wxyz"]))
                ref = law(iota, o, vec("p"), vec("v"), R, vec("omega"), vec("delta1"), vec("z"),
                          r["u"], pd)
                for key, val in ref.items():
                    if key == "xdot_delta1" and not iota or key == "xdot_z" and not o:
                        continue
                    val = np.atleast_1d(val)
                    mine = np.array([g[f"{key}_{a}"] for a in "xyz"]) if val.size == 3 else np.array([g[key]])
                    scale = max(1.0, float(np.max(np.abs(val))))
                    worst = max(worst, float(np.max(np.abs(mine - val))) / scale)
            ok = worst < 1e-10 and len(got) == len(rows)
            print(f"{'PASS' if ok else 'FAIL'} {name}: {len(got)} states, max relative difference "
                  f"{worst:.2e} (bound 1e-10)")
            passed += ok
            failed += not ok
        # CSV output carries the same numbers as the JSON output.
        out_csv = os.path.join(tmp, "dob_ibs.csv")
        res = subprocess.run([binary, "eval-controller", src, "-o", out_csv], capture_output=True,
                             text=True, timeout=60)
        js = json.load(open(os.path.join(tmp, "dob_ibs.json")))
        with open(out_csv) as f:
            rd = list(csv.DictReader(f))
        same = res.returncode == 0 and len(rd) == len(js) and all(
            float(a["torque_x"]) == b["torque_x"] and float(a["V5"]) == b["V5"] for a, b in zip(rd, js))
        print(f"{'PASS' if same else 'FAIL'} csv output equals json output")
        passed += same
        failed += not same
        # A missing column is bad input (exit 2) naming the column.
        bad = os.path.join(tmp, "bad.csv")
        with open(bad, "w") as f:
            f.write("t,p_x\n0,1\n")
        res = subprocess.run([binary, "eval-controller", bad], capture_output=True, text=True, timeout=60)
        ok = res.returncode == 2 and "missing column" in res.stderr
        print(f"{'PASS' if ok else 'FAIL'} missing column -> exit 2 ({res.returncode})")
        passed += ok
        failed += not ok
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
