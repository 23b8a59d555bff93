#!/usr/bin/python3
"""How close `sweep --plan`'s core-hour estimate is to the CPU the sweep then takes.

For each size (1e3, 1e4, 1e5 runs by default) a grid sweep of the paper's scenario -- four
controllers x run durations {1, 3} s x observer gains k_df x seeds, so runs differ in cost by
3x and more -- is planned (`sweep --plan -j 2`), then run exactly as the plan's array tasks
would run it: `sweep --shard k/T -j J -q` for every k of the plan's T tasks (J = --jobs,
default 1; the plan's tasks have 2 CPUs, on a cluster each their own), one after the other, each as a child process whose CPU time (user + system, from wait4) is summed. The
merge is timed apart (it is its own job). The plan is repeated (--plans, default 3) to show
the spread of the estimate itself.

    bench/plan_accuracy.py build/dobibs-sim [--sizes 1e3,1e4,1e5] [--plans 3] [--json FILE]

Prints one line per size: estimated and measured core-hours (CPU of the tasks and the merge
job), their ratio, and the plan's 95 % interval. The target is |ratio - 1| <= 0.30 at every size. Takes ~20 min for the three
sizes on one core (the 1e5 sweep is ~10 min of CPU).
"""
import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

CONTROLLERS = 4
DURATIONS = [1, 3]


def grid_for(size):
    """(gains, seeds) with 4 x 2 x gains x seeds == size."""
    table = {1000: (5, 25), 10000: (25, 50), 100000: (125, 100)}
    if size in table:
        return table[size]
    per = size // (CONTROLLERS * len(DURATIONS))
    gains = max(1, int(round(math.sqrt(per / 4))))
    return gains, max(1, per // gains)


def sweep_yaml(repo, gains, seeds):
    kdf = [round(10 ** (-1 + 2 * i / max(1, gains - 1)), 6) for i in range(gains)]
    return (f"name: plan-accuracy\n"
            f"controllers: [bs, dob_bs, ibs, dob_ibs]\n"
            f"scenarios:\n"
            f"  - name: paper\n"
            f"    file: {repo}/configs/paper/scenario.yaml\n"
            f"    set: {{metrics.window_start: 0.5}}\n"
            f"seeds: {seeds}\n"
            f"grid:\n"
            f"  duration: {DURATIONS}\n"
            f"  controller.gains.k_df: {kdf}\n"
            f"traces: none\n")


def run_child(argv):
    """(exit code, stdout, stderr, wall seconds); its CPU time: children_cpu() before and after."""
    t0 = time.monotonic()
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    out, err = p.communicate()
    return p.returncode, out, err, time.monotonic() - t0


def children_cpu():
    import resource
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def plan(binary, sweep, out_dir):
    shutil.rmtree(out_dir, ignore_errors=True)
    c0 = children_cpu()
    rc, out, err, wall = run_child([binary, "sweep", sweep, "-o", out_dir, "--plan", "-j", "2"])
    cpu = children_cpu() - c0
    if rc != 0:
        sys.exit(f"plan failed ({rc}): {err}")
    est = re.search(r"^estimate\s+([0-9.eE+-]+) core-hours of CPU(?: \(95% interval ([0-9.eE+-]+) to ([0-9.eE+-]+)\))?",
                    out, re.M)
    tasks = re.search(r"^tasks\s+(\d+) of", out, re.M)
    per_run = re.search(r"^calibration .*?: ([0-9.]+) ms CPU per run", out, re.M)
    return {"core_hours": float(est.group(1)),
            "interval": [float(est.group(2)), float(est.group(3))] if est.group(2) else None,
            "tasks": int(tasks.group(1)), "per_run_ms": float(per_run.group(1)) if per_run else None,
            "plan_cpu_s": cpu, "plan_wall_s": wall, "text": out}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("binary")
    ap.add_argument("--sizes", default="1e3,1e4,1e5")
    ap.add_argument("--plans", type=int, default=3)
    ap.add_argument("--json")
    ap.add_argument("--jobs", default="1",
                    help="threads of each task (default 1: on a machine whose cores are shared, more "
                         "threads than free cores inflate the CPU time; a cluster task has its own)")
    ap.add_argument("--keep", action="store_true", help="keep the scratch directory")
    ap.add_argument("--measured", help="a --json FILE of an earlier run: plan again (--plans times) and "
                                       "compare with its measured core-hours instead of running the sweeps")
    a = ap.parse_args()
    binary = os.path.realpath(a.binary)
    repo = os.path.realpath(os.path.join(os.path.dirname(__file__), ".."))
    work = tempfile.mkdtemp(prefix="dobibs-plan-accuracy-")
    results = []
    try:
        for size in [int(float(s)) for s in a.sizes.split(",")]:
            gains, seeds = grid_for(size)
            runs = CONTROLLERS * len(DURATIONS) * gains * seeds
            sweep = os.path.join(work, f"sweep{runs}.yaml")
            with open(sweep, "w") as f:
                f.write(sweep_yaml(repo, gains, seeds))
            plans = [plan(binary, sweep, os.path.join(work, f"plan{runs}_{i}")) for i in range(a.plans)]
            p = plans[0]
            if a.measured:
                old = [r for r in json.load(open(a.measured)) if r["runs"] == runs]
                if not old:
                    sys.exit(f"{a.measured} has no measurement of {runs} runs")
                m = old[0]
                if any(q["tasks"] != m["tasks"] for q in plans):
                    sys.exit(f"{runs} runs: the plans' task counts {[q['tasks'] for q in plans]} differ from "
                             f"the measured sweep's {m['tasks']}")
                est = [q["core_hours"] for q in plans]
                r = dict(m, estimate_core_hours=est, estimate_interval=p["interval"],
                         plan_per_run_ms=[q["per_run_ms"] for q in plans],
                         ratio=[e / m["measured_core_hours"] for e in est])
                results.append(r)
                print(f"{runs:>7} runs, {p['tasks']} task(s): estimates {', '.join(f'{e:.4g}' for e in est)} core-h; "
                      f"measured earlier {m['measured_core_hours']:.4g} core-h; ratio {min(r['ratio']):.3f} to "
                      f"{max(r['ratio']):.3f}", flush=True)
                continue
            out_dir = os.path.join(work, f"run{runs}")
            shutil.rmtree(out_dir, ignore_errors=True)
            c0, t0 = children_cpu(), time.monotonic()
            for k in range(p["tasks"]):
                rc, _, err, _ = run_child([binary, "sweep", sweep, "-o", out_dir, "--shard", f"{k}/{p['tasks']}",
                                           "-j", a.jobs, "-q"])
                if rc != 0:
                    sys.exit(f"task {k} failed ({rc}): {err}")
            cpu, wall = children_cpu() - c0, time.monotonic() - t0
            c1, t1 = children_cpu(), time.monotonic()
            rc, _, err, _ = run_child([binary, "merge", out_dir])
            if rc != 0:
                sys.exit(f"merge failed ({rc}): {err}")
            merge_cpu, merge_wall = children_cpu() - c1, time.monotonic() - t1
            measured = (cpu + merge_cpu) / 3600.0  # the array tasks and the merge job
            est = [q["core_hours"] for q in plans]
            r = {"runs": runs, "gains": gains, "seeds": seeds, "tasks": p["tasks"],
                 "estimate_core_hours": est, "estimate_interval": p["interval"],
                 "plan_per_run_ms": [q["per_run_ms"] for q in plans],
                 "plan_cpu_s": [round(q["plan_cpu_s"], 2) for q in plans],
                 "measured_core_hours": measured, "measured_cpu_s": cpu, "measured_wall_s": wall,
                 "measured_per_run_ms": 1e3 * cpu / runs,
                 "ratio": [e / measured for e in est], "merge_cpu_s": merge_cpu, "merge_wall_s": merge_wall}
            results.append(r)
            print(f"{runs:>7} runs, {p['tasks']} task(s): estimate {est[0]:.4g} core-h "
                  f"(of {len(est)} plans: {min(est):.4g} to {max(est):.4g}; 95% interval of the first "
                  f"{p['interval']}), measured {measured:.4g} core-h (tasks {cpu:.1f} s CPU = "
                  f"{1e3 * cpu / runs:.2f} ms per run, {wall:.0f} s wall; merge {merge_cpu:.1f} s CPU); "
                  f"ratio {min(r['ratio']):.3f} to {max(r['ratio']):.3f}", flush=True)
    finally:
        if a.keep:
            print(f"kept {work}")
        else:
            shutil.rmtree(work, ignore_errors=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1)
    bad = [r for r in results if any(abs(x - 1) > 0.30 for x in r["ratio"])]
    print(f"{len(results) - len(bad)} of {len(results)} sizes within +-30 %")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
