#!/usr/bin/python3
"""Costs of the Python interface, in process: dobibs.run against itself with a Python law.

usage: PYTHONPATH=python /usr/bin/python3 bench/python_bench.py [REPO_ROOT] [--rounds N]

Times, in interleaved rounds, the CPU time of one run of the 60-s paper scenario
(configs/paper/dob_ibs.yaml, 250 Hz sampled loop, 6001 output samples): `build/dobibs-sim run
-o FILE` as a whole process (start-up and HDF5 trace included), and dobibs.run in this process
(numpy already imported) with
  A  the built-in DOB-IBS law,
  B  a Python PD law (docs/python.md's: numpy, a geometric attitude PD, one log channel),
  C  the same law written on Python floats (no numpy inside step()),
and prints the medians and the medians of the per-round ratios B/A, C/A; then the cost of the PD's
step() alone (called 15000 times from Python on fixed arrays, the ticks of one run), which is
what the law costs without the simulator around it. The overhead of
dobibs.run against the command line is measured from outside with farm-bench (whole
processes), e.g.
  farm-bench -n 7 -- env PYTHONPATH=python /usr/bin/python3 -c \
    'import dobibs; dobibs.run("configs/paper/dob_ibs.yaml")' \
    --vs 'build/dobibs-sim run configs/paper/dob_ibs.yaml -o /tmp/bench.h5 -q'
"""

import math
import os
import resource
import subprocess
import tempfile
import statistics
import sys
import time

import numpy as np

sys.dont_write_bytecode = True


def laws(dobibs):
    class PD(dobibs.Controller):
        name = "PD (Python)"
        log_channels = [("e_p", 3, "m", "position error p - p_d in N")]

        def __init__(self, m=1.6, g=9.81, kp=6.5, kd=4.0, kr=4.0, kw=0.6):
            super().__init__()
            self.m, self.g, self.kp, self.kd, self.kr, self.kw = m, g, kp, kd, kr, kw

        def step(self, t, state, ref, dt):
            e = state.position - ref.position
            f = self.m * (ref.acceleration - self.kp * e - self.kd * (state.velocity - ref.velocity)
                          - np.array([0.0, 0.0, self.g]))
            R = state.R  # noqa: N806
            b3 = -f / np.linalg.norm(f)
            b2 = np.cross(b3, [1.0, 0.0, 0.0])
            b2 /= np.linalg.norm(b2)
            Rd = np.column_stack([np.cross(b2, b3), b2, b3])  # noqa: N806
            E = 0.5 * (Rd.T @ R - R.T @ Rd)  # noqa: N806
            self.log["e_p"] = e
            return -f @ R[:, 2], -self.kr * np.array([E[2, 1], E[0, 2], E[1, 0]]) - self.kw * state.omega

    class FloatPD(dobibs.Controller):
        """The same law on Python floats (numpy's per-call overhead dominates 3-vectors)."""
        name = "PD (Python floats)"
        log_channels = [("e_p", 3, "m", "position error p - p_d in N")]

        def __init__(self, m=1.6, g=9.81, kp=6.5, kd=4.0, kr=4.0, kw=0.6):
            super().__init__()
            self.m, self.g, self.kp, self.kd, self.kr, self.kw = m, g, kp, kd, kr, kw

        def step(self, t, state, ref, dt):
            px, py, pz = state.position.tolist()
            vx, vy, vz = state.velocity.tolist()
            (r0, r1, r2), (r3, r4, r5), (r6, r7, r8) = state.R.tolist()
            d = ref.derivatives.tolist()
            ex, ey, ez = px - d[0][0], py - d[0][1], pz - d[0][2]
            m, kp, kd = self.m, self.kp, self.kd
            fx = m * (d[2][0] - kp * ex - kd * (vx - d[1][0]))
            fy = m * (d[2][1] - kp * ey - kd * (vy - d[1][1]))
            fz = m * (d[2][2] - kp * ez - kd * (vz - d[1][2]) - self.g)
            n = math.sqrt(fx * fx + fy * fy + fz * fz)
            b3 = (-fx / n, -fy / n, -fz / n)
            b2 = (0.0, b3[2], -b3[1])  # b3 x [1, 0, 0]
            nb = math.hypot(b2[1], b2[2])
            b2 = (0.0, b2[1] / nb, b2[2] / nb)
            b1 = (b2[1] * b3[2] - b2[2] * b3[1], b2[2] * b3[0] - b2[0] * b3[2],
                  b2[0] * b3[1] - b2[1] * b3[0])
            R = ((r0, r1, r2), (r3, r4, r5), (r6, r7, r8))  # noqa: N806
            Rd = tuple(zip(b1, b2, b3))  # noqa: N806 - rows of [b1 b2 b3]

            def m_tr(a, b, i, j):  # (a^T b)[i][j]
                return a[0][i] * b[0][j] + a[1][i] * b[1][j] + a[2][i] * b[2][j]
            e_r = (0.5 * (m_tr(Rd, R, 2, 1) - m_tr(R, Rd, 2, 1)),
                   0.5 * (m_tr(Rd, R, 0, 2) - m_tr(R, Rd, 0, 2)),
                   0.5 * (m_tr(Rd, R, 1, 0) - m_tr(R, Rd, 1, 0)))
            w = state.omega.tolist()
            self.log["e_p"] = (ex, ey, ez)
            u = -(fx * r2 + fy * r5 + fz * r8)
            return u, [-self.kr * e_r[k] - self.kw * w[k] for k in range(3)]

    return PD, FloatPD


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    rounds = int(sys.argv[sys.argv.index("--rounds") + 1]) if "--rounds" in sys.argv else 5
    args = [a for a in args if a != str(rounds)]
    repo = os.path.abspath(args[0] if args else os.path.join(os.path.dirname(__file__), ".."))
    sys.path.insert(0, os.path.join(repo, "python"))
    import dobibs  # noqa: PLC0415
    PD, FloatPD = laws(dobibs)
    cfg = os.path.join(repo, "configs", "paper", "dob_ibs.yaml")
    cases = {"builtin DOB-IBS": lambda: dobibs.run(cfg),
             "Python PD": lambda: dobibs.run(cfg, controller=PD()),
             "Python PD floats": lambda: dobibs.run(cfg, controller=FloatPD())}
    binary = os.path.join(repo, "build", "dobibs-sim")
    out_h5 = os.path.join(tempfile.mkdtemp(prefix="dobibs-bench-"), "cli.h5")
    for f in cases.values():  # warm-up (and numpy's import)
        f()
    times = {k: [] for k in ["CLI process", *cases]}
    for _ in range(rounds):
        # The command line's whole process (start-up, run, HDF5 trace), as the children's CPU.
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run([binary, "run", cfg, "-o", out_h5, "-q"], check=True)
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        times["CLI process"].append(c1.ru_utime - c0.ru_utime + c1.ru_stime - c0.ru_stime)
        for k, f in cases.items():
            t0 = time.process_time()
            tr = f()
            times[k].append(time.process_time() - t0)
            assert len(tr.time) == 6001
    base, cli = times["builtin DOB-IBS"], times["CLI process"]
    print(f"60-s paper scenario, {rounds} interleaved rounds, CPU seconds (median):")
    for k, v in times.items():
        ratio = statistics.median(x / b for x, b in zip(v, base))
        rcli = statistics.median(x / b for x, b in zip(v, cli))
        print(f"  {k:18s} {statistics.median(v):.3f} s   x{ratio:.2f} of dobibs.run DOB-IBS, "
              f"x{rcli:.2f} of the CLI process")
    law = PD()
    st = dobibs.State(np.array([0.5, 0.5, -1.0]), np.zeros(3), np.eye(3), np.zeros(3))
    d = np.zeros((5, 3))
    ref = dobibs.Reference(d, d[0], d[1], d[2], d[3], d[4])
    alone = []
    for _ in range(rounds):
        t0 = time.process_time()
        for k in range(15000):
            law.step(k * 0.004, st, ref, 0.004)
        alone.append(time.process_time() - t0)
    print(f"  PD step() alone    {statistics.median(alone):.3f} s for 15000 calls "
          f"({statistics.median(alone) / 15000 * 1e6:.1f} us per call)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
