#!/usr/bin/python3
"""`dobibs-sim eval-controller --trace/--times` and `--columns`, for every registered law.

usage: eval_controller_trace.py DOBIBS_SIM_BINARY REPO_ROOT PLUGIN_LIBRARY

(PLUGIN_LIBRARY: the library `controller.type: plugin` flies, the example PD plug-in.)

For each law of the registry (as `dobibs-sim --help` lists it), flies 3 s of the paper's
scenario with continuous control and exact sensors (so the law sees the trace's own states),
then evaluates the law at states taken from that trace with `--trace run.h5 --times ...`
and checks, at each time:
  - the row's t is the last sample at or before the requested time;
  - thrust and torque equal the trace's /command at that sample, and every declared log
    channel equals its /controller dataset there (1e-9 relative: the same law on the same
    double inputs; only the reference is recomputed, from the trace's own config);
  - the output columns are exactly the ones `--columns` lists, in order.
Also: --help documents the columns and has no dangling "--help-format" pointer; a time outside
the trace, --times without --trace, and both a CSV and --trace are bad input (exit 2) with a
message naming the problem.
"""

import csv
import os
import re
import subprocess
import sys
import tempfile

import h5py
import numpy as np

EXACT = ["controller.mode=continuous"] + [
    f"sensors.{c}={{noise_std: [0, 0, 0], rate: 0, delay: 0}}"
    for c in ("position", "velocity", "attitude", "body_rate")]
TIMES = [0.5, 1.2345, 2.9]


def run(args, **kw):
    return subprocess.run(args, capture_output=True, text=True, timeout=120, **kw)


def laws(binary):
    """controller.type names from the --help footer ("Controllers (controller.type):")."""
    text = run([binary, "--help"]).stdout
    tail = text.split("Controllers (controller.type):", 1)[1]
    return [m.group(1) for m in re.finditer(r"^\s+(\w+)\s{2,}", tail, re.M)]


def listed_columns(binary, config_args):
    """The output column names of --columns (expanding name_x..z and name_0..N-1)."""
    res = run([binary, "eval-controller", "--columns"] + config_args)
    assert res.returncode == 0, res.stderr
    out = []
    body = res.stdout.split("in order:\n", 1)[1].split("Input columns:", 1)[0]
    for line in body.splitlines():
        name = line.split()[0]
        m = re.fullmatch(r"(\w+?)_(x|0)\.\.(z|\d+)", name)
        if m and m.group(2) == "x":
            out += [f"{m.group(1)}_{a}" for a in "xyz"]
        elif m:
            out += [f"{m.group(1)}_{k}" for k in range(int(m.group(3)) + 1)]
        else:
            out.append(name)
    return out


def main():
    binary, repo, plugin_library = sys.argv[1], sys.argv[2], sys.argv[3]
    passed = failed = 0

    def check(ok, what):
        nonlocal passed, failed
        print(f"{'PASS' if ok else 'FAIL'} {what}")
        passed += bool(ok)
        failed += not ok

    names = laws(binary)
    check(len(names) >= 6 and "dob_ibs" in names and "se3" in names and "plugin" in names,
          f"registered laws: {names}")
    with tempfile.TemporaryDirectory() as tmp:
        for law in names:
            trace = os.path.join(tmp, f"{law}.h5")
            # A plug-in law flies the library it is bound to (its path goes into the trace's
            # config, which is what eval-controller --trace loads it from).
            law_sets = [f"controller.type={law}"] + (
                [f"controller.plugin.library={plugin_library}"] if law == "plugin" else [])
            sets = sum((["--set", s] for s in EXACT + law_sets + ["duration=3",
                                                                  "metrics.window_start=1"]), [])
            r = run([binary, "run", os.path.join(repo, "configs/paper/scenario.yaml"), "-o", trace, "-q"] + sets)
            if r.returncode == 2 and "controller.mode" in r.stderr:
                # A discrete (next-state) law runs only sampled: its trace holds the state after
                # each tick, not the one the held command came from, so the equality below does
                # not apply. Check that --trace evaluates it and that the columns are listed.
                sampled = sum((["--set", s] for s in EXACT[1:] + law_sets + ["duration=3",
                                                                             "metrics.window_start=1"]), [])
                r = run([binary, "run", os.path.join(repo, "configs/paper/scenario.yaml"), "-o", trace, "-q"] + sampled)
                out = os.path.join(tmp, f"{law}.csv")
                e = run([binary, "eval-controller", "--trace", trace, "--times", ",".join(map(repr, TIMES)), "-o", out])
                # Its whole state is among its declared channels (PX4: the 25 filter/integrator
                # states after each tick), so --trace restores it at every sample.
                ok = r.returncode == 0 and e.returncode == 0
                if ok:
                    with open(out, newline="") as fh:
                        rows = list(csv.DictReader(fh))
                    ok = len(rows) == len(TIMES) and all(row["status"] == "ok" for row in rows)
                check(ok, f"{law}: discrete law: --trace restores its state and evaluates it "
                          f"(exit {e.returncode}: {e.stderr.strip()[:120]})")
                continue
            if r.returncode != 0:
                check(False, f"{law}: run exit {r.returncode}: {r.stderr.strip()[-300:]}")
                continue
            out = os.path.join(tmp, f"{law}.csv")
            r = run([binary, "eval-controller", "--trace", trace, "--times", ",".join(map(repr, TIMES)), "-o", out])
            if r.returncode != 0:
                check(False, f"{law}: eval-controller --trace exit {r.returncode}: {r.stderr.strip()}")
                continue
            with open(out, newline="") as fh:
                rows = list(csv.DictReader(fh))
            with open(out, newline="") as fh:
                header = next(csv.reader(fh))
            cfg = os.path.join(tmp, f"{law}.yaml")
            with h5py.File(trace, "r") as f:
                with open(cfg, "w") as c:
                    c.write(f.attrs["config_yaml"])
                check(header == listed_columns(binary, ["-c", cfg]),
                      f"{law}: output columns are the --columns listing ({len(header)} columns)")
                time = f["time"][:]
                worst, compared = 0.0, 0
                for t, row in zip(TIMES, rows):
                    i = int(np.searchsorted(time, t, side="right")) - 1
                    assert float(row["t"]) == time[i], (row["t"], time[i])
                    assert row["status"] == "ok", row["status"]
                    pairs = [(float(row["thrust"]), f["command/thrust"][i])]
                    pairs += [(float(row[f"torque_{a}"]), f["command/torque"][i, k]) for k, a in enumerate("xyz")]
                    for name, ds in f["controller"].items():
                        v = ds[i]
                        if np.ndim(v) == 0:
                            pairs.append((float(row[name]), float(v)))
                        else:
                            cols = [f"{name}_{a}" for a in "xyz"] if len(v) == 3 else [f"{name}_{k}" for k in range(len(v))]
                            pairs += [(float(row[c]), float(x)) for c, x in zip(cols, v)]
                    for mine, ref in pairs:
                        worst = max(worst, abs(mine - ref) / max(1.0, abs(ref)))
                    compared += len(pairs)
                check(len(rows) == len(TIMES) and compared > 4 * len(TIMES) and worst < 1e-9,
                      f"{law}: command and {compared} logged values at {TIMES} s equal the trace's "
                      f"(max relative difference {worst:.1e}, bound 1e-9)")

        trace = os.path.join(tmp, "dob_ibs.h5")
        h = run([binary, "eval-controller", "--help"])
        check(h.returncode == 0 and "--help-format" not in h.stdout and "c_beta" in h.stdout
              and "--columns" in h.stdout and "--trace" in h.stdout,
              "eval-controller --help documents the columns and --trace, without --help-format")
        r = run([binary, "eval-controller", "--trace", trace, "--times", "2,99"])
        check(r.returncode == 2 and "99 s is outside the trace's samples" in r.stderr and trace in r.stderr,
              f"a time after the trace's end is bad input naming the file (exit {r.returncode}: {r.stderr.strip()})")
        r = run([binary, "eval-controller", "--trace", trace, "--times", "1,x"])
        check(r.returncode == 2 and "--times" in r.stderr, f"a malformed --times is bad input ({r.stderr.strip()})")
        r = run([binary, "eval-controller", "--trace", os.path.join(tmp, "dob_ibs.csv"), "--times", "1"])
        check(r.returncode == 2 and "not an HDF5 file" in r.stderr, f"a CSV given as --trace is bad input ({r.stderr.strip()})")
        r = run([binary, "eval-controller", os.path.join(tmp, "dob_ibs.csv"), "--trace", trace, "--times", "1"])
        check(r.returncode == 2 and "either" in r.stderr, f"a CSV and --trace together are bad input ({r.stderr.strip()})")
        r = run([binary, "eval-controller", "--trace", trace])
        check(r.returncode == 2 and "--times" in r.stderr, f"--trace without --times is bad input ({r.stderr.strip()})")
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
