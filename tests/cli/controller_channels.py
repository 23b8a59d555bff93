#!/usr/bin/python3
"""Each law's trace holds exactly the /controller channels it declares.

usage: controller_channels.py DOBIBS_SIM_BINARY SOURCE_DIR

Runs a short DOB-IBS, SE3 and PX4 run, then checks with h5py: the backstepping trace has the
documented backstepping channels (docs/hdf5-layout.md), the SE3 and PX4 traces have their own
channels and none of the backstepping ones, every channel has units and a description, and every trace passes
scripts/check_trace.py. Exit 0 on success, 1 on a failed check.
"""
import os
import subprocess
import sys
import tempfile

import h5py

BACKSTEPPING = {"d_hat", "z", "delta1", "delta2", "delta3", "delta4", "delta5", "alpha1", "alpha2",
                "alpha3", "alpha4", "beta", "omega_dot", "u", "u_dot", "V5"}
SE3 = {"e_x", "e_v", "e_R", "e_Omega", "Omega_c", "Omega_c_dot", "f"}
PX4 = {"thr_sp", "vel_int", "rate_sp", "rate_int", "torque_sp", "motors", "saturation",
       "vel_prev", "vel_dot", "rate_prev", "rate_dot", "yaw_torque"}  # + the rest of its state


def main():
    binary, src = sys.argv[1], sys.argv[2]
    failures = []
    with tempfile.TemporaryDirectory() as d:
        for ctype, expected in (("dob_ibs", BACKSTEPPING), ("se3", SE3), ("px4", PX4)):
            out = os.path.join(d, ctype + ".h5")
            subprocess.run([binary, "run", os.path.join(src, "configs/paper/scenario.yaml"),
                            "--set", f"controller.type={ctype}", "--set", "duration=0.5",
                            "--set", "metrics.window_start=0", "--set", "initial.position=[1,0,-0.85]",
                            "-o", out, "-q"], check=True)
            with h5py.File(out, "r") as f:
                names = set(f["controller"].keys())
                if ctype != "dob_ibs" and names & BACKSTEPPING:
                    failures.append(f"{ctype}: backstepping channels {sorted(names & BACKSTEPPING)}")
                if names != expected:
                    failures.append(f"{ctype}: /controller has {sorted(names)}, expected {sorted(expected)}")
                for n in names:
                    ds = f["controller"][n]
                    if "units" not in ds.attrs or not ds.attrs.get("description"):
                        failures.append(f"{ctype}: /controller/{n} lacks units or description")
            r = subprocess.run([sys.executable, os.path.join(src, "scripts/check_trace.py"), out],
                               capture_output=True, text=True)
            if r.returncode != 0:
                failures.append(f"{ctype}: check_trace.py failed: {r.stdout}{r.stderr}")
    for m in failures:
        print("FAIL:", m)
    print("ok" if not failures else f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
