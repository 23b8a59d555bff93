"""The LPE-like estimator's steady-state gain against scipy's discrete Riccati solution.

Runs the GoogleTest that iterates the estimator's covariance (one prediction with
P = Phi P Phi^T + Qc dt, then the GPS and the baro corrections, per cycle) and dumps the
matrices; solves X = A^T X A - A^T X B (R + B^T X B)^-1 B^T X A + Q with A = Phi^T, B = H^T,
Q = Qd, which is the steady prior covariance of the same filter (sequential GPS-then-baro
updates equal the joint update of independent measurements), and compares covariance and GPS
gain. Also reports how far LPE's own Euler covariance step moves the fixed point.
"""
import os
import subprocess
import sys
import tempfile

import numpy as np
from scipy.linalg import solve_discrete_are


def read(path):
    out = {}
    with open(path) as f:
        lines = f.read().split("\n")
    i = 0
    while i < len(lines) and lines[i].strip():
        name, r, c = lines[i].split()
        r, c = int(r), int(c)
        out[name] = np.array([[float(v) for v in lines[i + 1 + k].split()] for k in range(r)])
        i += 1 + r
    return out


def main():
    tests = sys.argv[1]
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "riccati.txt")
        env = dict(os.environ, DOBIBS_SITL_RICCATI_OUT=path)
        subprocess.run([tests, "--gtest_filter=SitlLpeRiccati.*"], check=True, env=env,
                       stdout=subprocess.DEVNULL)
        m = read(path)
    X = solve_discrete_are(m["Phi"].T, m["H"].T, m["Qd"], m["R"])
    C = m["H"][:6]
    K = X @ C.T @ np.linalg.inv(C @ X @ C.T + m["R"][:6, :6])
    dP = np.linalg.norm(m["P_prior"] - X) / np.linalg.norm(X)
    dK = np.linalg.norm(m["K_gps"] - K) / np.linalg.norm(K)
    print(f"relative difference to the DARE: covariance {dP:.2e}, GPS gain {dK:.2e}")
    print("steady GPS gain (x on x, vx on x, x on vx, vx on vx, bx on vx):",
          K[0, 0], K[3, 0], K[0, 3], K[3, 3], K[6, 3])
    dKe = np.linalg.norm(m["K_gps_euler"] - K) / np.linalg.norm(K)
    print(f"LPE's Euler covariance step: gain differs from the DARE by {dKe:.2e} (relative)")
    ok = dP < 1e-8 and dK < 1e-8
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
