"""The Hummingbird preset's open-loop response against RotorPy's published multirotor model.

Usage:
    /usr/bin/python3 scripts/compare_rotorpy.py --rotorpy PATH --tests build/tests/dobibs_tests

PATH is a checkout of github.com/spencerfolk/rotorpy (not part of this repository; its
rotorpy/vehicles/multirotor.py needs only numpy and scipy). The script runs the GoogleTest
HummingbirdExport.OpenLoop, which flies dobibs' plant with RotorPy's Hummingbird parameters for
2 s under constant, unequal rotor-speed commands through a constant wind (classical RK4,
h = 1e-5 s), then integrates RotorPy's Multirotor._s_dot_fn (aero on, no ground, no motor noise)
from the same state with scipy's DOP853 at rtol = atol = 1e-12 (max_step 1 ms: the 5 ms rotor
lag otherwise dominates its error), and prints the largest
differences of position, velocity, attitude, body rate and rotor speed.

Frames: dobibs uses NED / FRD, RotorPy an up-pointing world and FLU body axes; both are mapped
by S = diag(1, -1, -1) (x kept, y and z negated), quaternions by (w, x, y, z) -> (x, -y, -z, w)
(RotorPy stores scalar last). Rotor order: dobibs' quad_x 0..3 (front-right, rear-left,
front-left, rear-right) are RotorPy's r2, r4, r1, r3.
"""
import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np


def read(path):
    out = {"samples": []}
    with open(path) as f:
        for line in f:
            tok = line.split()
            vals = np.array([float(v) for v in tok[1:]])
            if tok[0] == "sample":
                out["samples"].append(vals)
            else:
                out[tok[0]] = vals
    out["samples"] = np.array(out["samples"])
    return out


S = np.diag([1.0, -1.0, -1.0])
ORDER = [1, 3, 0, 2]  # RotorPy index of dobibs rotor i


def to_rotorpy(x, wind):
    p, v, q, w = x[0:3], x[3:6], x[6:10], x[10:13]
    s = np.zeros(20)
    s[0:3], s[3:6] = S @ p, S @ v
    s[6:10] = [q[1], -q[2], -q[3], q[0]]
    s[10:13] = S @ w
    s[13:16] = S @ wind
    s[16 + np.array(ORDER)] = x[13:17]
    return s


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rotorpy", required=True, help="a rotorpy checkout (the directory holding "
                                                     "the rotorpy package)")
    ap.add_argument("--tests", required=True, help="build/tests/dobibs_tests")
    args = ap.parse_args()
    sys.path.insert(0, os.path.abspath(args.rotorpy))
    from scipy.integrate import solve_ivp
    from scipy.spatial.transform import Rotation
    from rotorpy.vehicles.hummingbird_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor

    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "hb.txt")
        env = dict(os.environ, DOBIBS_HUMMINGBIRD_EXPORT=path)
        subprocess.run([args.tests, "--gtest_filter=HummingbirdExport.*"], check=True, env=env,
                       stdout=subprocess.DEVNULL)
        ex = read(path)
    t = ex["samples"][:, 0]
    X = ex["samples"][:, 1:]
    wind = ex["wind"]
    cmd = np.zeros(4)
    cmd[ORDER] = ex["command"]
    mr = Multirotor(quad_params, control_abstraction="cmd_motor_speeds", aero=True,
                    enable_ground=False)
    s0 = to_rotorpy(X[0], wind)
    sol = solve_ivp(lambda tt, s: mr._s_dot_fn(tt, s, cmd), (t[0], t[-1]), s0, method="DOP853",
                    rtol=1e-12, atol=1e-12, t_eval=t, max_step=1e-3)
    assert sol.success, sol.message
    worst = {"position [m]": 0.0, "velocity [m/s]": 0.0, "attitude [rad]": 0.0,
             "body rate [rad/s]": 0.0, "rotor speed [rad/s]": 0.0}
    for k in range(len(t)):
        ref = to_rotorpy(X[k], wind)
        s = sol.y[:, k]
        worst["position [m]"] = max(worst["position [m]"], np.abs(s[0:3] - ref[0:3]).max())
        worst["velocity [m/s]"] = max(worst["velocity [m/s]"], np.abs(s[3:6] - ref[3:6]).max())
        Ra = Rotation.from_quat(s[6:10]).as_matrix()
        Rb = Rotation.from_quat(ref[6:10]).as_matrix()
        ang = Rotation.from_matrix(Ra @ Rb.T).magnitude()
        worst["attitude [rad]"] = max(worst["attitude [rad]"], ang)
        worst["body rate [rad/s]"] = max(worst["body rate [rad/s]"], np.abs(s[10:13] - ref[10:13]).max())
        worst["rotor speed [rad/s]"] = max(worst["rotor speed [rad/s]"],
                                          np.abs(s[16:20] - ref[16:20]).max())
    travel = np.linalg.norm(X[-1, 0:3] - X[0, 0:3])
    turn = Rotation.from_matrix(
        Rotation.from_quat(to_rotorpy(X[-1], wind)[6:10]).as_matrix()
        @ Rotation.from_quat(s0[6:10]).as_matrix().T).magnitude()
    print(f"Hummingbird, open loop for {t[-1]:.1f} s: travelled {travel:.3f} m, turned "
          f"{turn:.3f} rad; rotor speeds {X[-1, 13:17].round(3)} rad/s at the end")
    for name, v in worst.items():
        print(f"  largest difference dobibs - RotorPy, {name}: {v:.2e}")
    ok = all(v < 1e-9 for v in worst.values())
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
