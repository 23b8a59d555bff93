#!/usr/bin/python3
"""Sweep engine benchmarks: a real 10^5-run sweep, resume and merge against its own CPU time,
summaries from 10^4 to 10^6 runs, memory, files, and the per-run overhead beyond the simulation.

usage: sweep_scale.py BUILD_DIR REPO_ROOT WORK_DIR [--rounds R] [--jobs J] [--skip-real]
                      [--skip-scale] [--skip-callgrind] [--max-runs N] [--real-runs N]

Every sweep here flies 0.5-s runs of the paper's scenario (configs/paper/scenario.yaml, window
from 0.25 s) with `traces: none`, 4 controllers x 20 seeds x a two-key grid (k1 x k_df), so
N runs are N/80 grid points.

  real       the 10^5-run sweep (1250 grid points; --real-runs 1000000: 12500), run R times
             into fresh directories; then,
             interleaved R times, its resume scan (the same command on the finished directory:
             every record read and checked, the summaries rewritten) and `merge`. Reported: the
             median CPU time (user + system, the processes' own accounting) of each, the
             resume/sweep and merge/sweep ratios (target <= 5 %), wall times, peak RSS, the
             files in the directory and its size, and the merge split into its scan and its
             summaries (dobibs_sweep_synth --summarise).
  scale      journals of 10^4, 10^5 and 10^6 runs synthesised by dobibs_sweep_synth (valid
             records of this build, made-up metrics, in seconds rather than flying them); `merge`
             and the resume scan of each, R interleaved rounds. Reported: median CPU, peak RSS,
             and the scaling exponent log(t(10^6) / t(10^4)) / log(100) (target <= 1.05).
             The two halves of a merge are also timed on their own (dobibs_sweep_synth
             --summarise, in one process): the scan of the journals and write_summaries, with
             the exponent of each.
  callgrind  `sweep` of 160 runs (-j 1) under callgrind: the instructions inside simulate() and
             those of run_sweep() outside it, per run; converted to time with the native run's
             CPU time per instruction. Reported: the per-run overhead beyond the simulation
             (target <= 0.1 ms).

Medians are over interleaved rounds (size A, size B, ..., then again), so that a machine that
gets slower or faster during the benchmark moves every size alike. WORK_DIR needs about 2 GB
(the 10^6-run directory is 0.6 GB).
"""

import argparse
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import time

SEEDS = 20
CONTROLLERS = "[bs, dob_bs, ibs, dob_ibs]"


def sweep_file(work, root, name, a, b):
    k1 = ", ".join(f"{2 + 0.01 * i:g}" for i in range(a))
    kdf = ", ".join(f"{0.1 + 0.01 * i:g}" for i in range(b))
    path = os.path.join(work, name + ".yaml")
    with open(path, "w", encoding="utf-8") as f:
        f.write(f"name: {name}\ncontrollers: {CONTROLLERS}\nscenarios:\n"
                f"  - {{name: paper, file: {os.path.join(root, 'configs/paper/scenario.yaml')}, "
                "set: {duration: 0.5, metrics.window_start: 0.25}}\n"
                f"seeds: {SEEDS}\ntraces: none\ngrid:\n"
                f"  controller.gains.k1: [{k1}]\n  controller.gains.k_df: [{kdf}]\n")
    return path


def measure(argv, cwd=None):
    """Run argv; returns (exit code, cpu seconds (user + sys), wall seconds, peak RSS MB, stderr)."""
    t0 = time.monotonic()
    p = subprocess.Popen(argv, cwd=cwd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE)
    err = p.stderr.read().decode(errors="replace")
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.monotonic() - t0
    rc = os.waitstatus_to_exitcode(status)
    return rc, ru.ru_utime + ru.ru_stime, wall, ru.ru_maxrss / 1024.0, err


def summarise(synth, sweep, d):
    """The merge of d in two halves, timed in one process: (scan CPU, summary CPU, summary wall,
    peak RSS MB)."""
    p = subprocess.run([synth, "--summarise", sweep, d], capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"dobibs_sweep_synth --summarise failed: {p.stderr[-500:]}")
    v = p.stdout.split()
    f = dict(zip(v[0::2], v[1::2]))
    return (float(f["scan_cpu"]), float(f["summary_cpu"]), float(f["summary_wall"]),
            float(f["peak_rss_mb"]))


def files_and_size(d):
    n, size = 0, 0
    for dp, _, names in os.walk(d):
        for x in names:
            n += 1
            size += os.path.getsize(os.path.join(dp, x))
    return n, size


def fmt_row(cells):
    return "| " + " | ".join(cells) + " |"


REAL_GRIDS = {10 ** 5: (50, 25), 10 ** 6: (125, 100)}  # k1 x k_df values: N / 80 grid points


def real(args, bin_, synth, work, root):
    n_runs = args.real_runs
    a, b = REAL_GRIDS[n_runs]
    exp = round(math.log10(n_runs))
    sweep = sweep_file(work, root, f"real1e{exp}", a, b)
    print(f"## A real sweep of 10^{exp} runs ({args.rounds} rounds, -j {args.jobs})\n")
    sweeps, resumes, merges = [], [], []
    d = None
    for r in range(args.rounds):
        d = os.path.join(work, f"real-{r}")
        shutil.rmtree(d, ignore_errors=True)
        rc, cpu, wall, rss, err = measure([bin_, "sweep", sweep, "-o", d, "-j", str(args.jobs), "-q"])
        if rc != 0:
            sys.exit(f"sweep failed: exit {rc}: {err[-500:]}")
        sweeps.append((cpu, wall, rss))
        print(f"# round {r + 1}: sweep {cpu:.1f} s CPU, {wall:.1f} s wall, {rss:.0f} MB", flush=True)
        if r + 1 < args.rounds:
            shutil.rmtree(d, ignore_errors=True)
    for r in range(args.rounds):
        rc, cpu, wall, rss, err = measure([bin_, "sweep", sweep, "-o", d, "-j", str(args.jobs), "-q"])
        if rc != 0:
            sys.exit(f"resume failed: exit {rc}: {err[-500:]}")
        resumes.append((cpu, wall, rss))
        rc, cpu, wall, rss, err = measure([bin_, "merge", d])
        if rc != 0:
            sys.exit(f"merge failed: exit {rc}: {err[-500:]}")
        merges.append((cpu, wall, rss))
    halves = [summarise(synth, sweep, d) for _ in range(args.rounds)]
    med = lambda xs, i: statistics.median(x[i] for x in xs)  # noqa: E731
    s_cpu = med(sweeps, 0)
    n_files, size = files_and_size(d)
    print(fmt_row(["command", "CPU [s] median (min-max)", "wall [s]", "peak RSS [MB]", "CPU / sweep's"]))
    print(fmt_row(["---"] * 5))
    for name, xs in (("sweep", sweeps), ("resume (all done)", resumes), ("merge", merges)):
        lo, hi = min(x[0] for x in xs), max(x[0] for x in xs)
        print(fmt_row([name, f"{med(xs, 0):.2f} ({lo:.2f}-{hi:.2f})", f"{med(xs, 1):.1f}",
                       f"{max(x[2] for x in xs):.0f}", f"{100 * med(xs, 0) / s_cpu:.2f} %"]))
    print(f"\nmerge in two halves (one process, median of {len(halves)}): scan {med(halves, 0):.2f} s CPU, "
          f"summaries {med(halves, 1):.2f} s CPU ({med(halves, 2):.2f} s wall), peak RSS "
          f"{max(x[3] for x in halves):.0f} MB")
    print(f"\nper run: {1e3 * s_cpu / n_runs:.3f} ms CPU; directory: {n_files} files, "
          f"{size / 1e6:.1f} MB (journal/0-of-1.journal, shards/0-of-1.status, sweep.origin, "
          "sweep.lock and the four summaries)\n")


def scale(args, bin_, synth, work, root):
    sizes = [(10 ** 4, 25, 5), (10 ** 5, 50, 25), (10 ** 6, 125, 100)]
    sizes = [s for s in sizes if s[0] <= args.max_runs]
    dirs = {}
    for n, a, b in sizes:
        f = sweep_file(work, root, f"synth{n}", a, b)
        d = os.path.join(work, f"synth-{n}")
        shutil.rmtree(d, ignore_errors=True)
        p = subprocess.run([synth, f, d], capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"dobibs_sweep_synth failed: {p.stderr[-500:]}")
        dirs[n] = (f, d)
    print(f"## Summaries and scans from 10^4 to {sizes[-1][0]:.0e} runs (synthesised records, "
          f"{args.rounds} interleaved rounds)\n")
    res = {(n, c): [] for n in dirs for c in ("merge", "resume", "halves")}
    for r in range(args.rounds):
        for n, (f, d) in dirs.items():
            for c, argv in (("merge", [bin_, "merge", d]),
                            ("resume", [bin_, "sweep", f, "-o", d, "-j", "2", "-q"])):
                rc, cpu, wall, rss, err = measure(argv)
                if rc != 0:
                    sys.exit(f"{c} {n} failed: exit {rc}: {err[-500:]}")
                res[(n, c)].append((cpu, wall, rss))
            res[(n, "halves")].append(summarise(synth, f, d))
        print(f"# round {r + 1} done", flush=True)
    print(fmt_row(["runs", "merge CPU [s]", "merge wall [s]", "merge peak RSS [MB]", "resume CPU [s]",
                   "resume peak RSS [MB]", "merge CPU per run [us]", "scan CPU [s]", "summaries CPU [s]"]))
    print(fmt_row(["---"] * 9))
    med = {}
    for n in dirs:
        m = statistics.median(x[0] for x in res[(n, "merge")])
        mw = statistics.median(x[1] for x in res[(n, "merge")])
        s = statistics.median(x[0] for x in res[(n, "resume")])
        sc = statistics.median(x[0] for x in res[(n, "halves")])
        su = statistics.median(x[1] for x in res[(n, "halves")])
        med[n] = (m, s, sc, su)
        print(fmt_row([f"{n:.0e}", f"{m:.2f}", f"{mw:.1f}", f"{max(x[2] for x in res[(n, 'merge')]):.0f}",
                       f"{s:.2f}", f"{max(x[2] for x in res[(n, 'resume')]):.0f}", f"{1e6 * m / n:.1f}",
                       f"{sc:.2f}", f"{su:.2f}"]))
    lo, hi = min(dirs), max(dirs)
    for i, c in enumerate(("merge", "resume", "scan", "summaries")):
        e = math.log(med[hi][i] / med[lo][i]) / math.log(hi / lo)
        ns = sorted(dirs)
        steps = ", ".join(f"{math.log(med[b][i] / med[a][i]) / math.log(b / a):.3f} from {a:.0e} to {b:.0e}"
                          for a, b in zip(ns, ns[1:]))
        print(f"\nscaling exponent of {c} from {lo:.0e} to {hi:.0e} runs: {e:.3f} (target <= 1.05); "
              f"by decade: {steps}")
    print()


def callgrind(args, bin_, work, root):
    if not shutil.which("valgrind"):
        print("## callgrind: valgrind not installed, skipped\n")
        return
    sweep = sweep_file(work, root, "cg", 1, 2)  # 2 grid points x 20 seeds x 4 = 160 runs
    runs = 2 * SEEDS * 4
    out = os.path.join(work, "cg-out")
    shutil.rmtree(out, ignore_errors=True)
    cg = os.path.join(work, "callgrind.out")
    p = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={cg}", bin_, "sweep", sweep,
                        "-o", out, "-j", "1", "-q"], capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"callgrind failed: {p.stderr[-500:]}")
    ann = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", cg],
                         capture_output=True, text=True).stdout

    def ir(pattern):
        best = 0
        for line in ann.splitlines():
            m = re.match(r"^\s*([\d,]+)\s", line)
            if m and re.search(pattern, line):
                best = max(best, int(m.group(1).replace(",", "")))
        return best
    total = ir(r"PROGRAM TOTALS")
    sim = ir(r"dobibs::simulate\(")
    sweep_ir = ir(r"dobibs::run_sweep\(")
    # Native time per instruction: the same command, CPU over its instruction count.
    cpus = []
    for _ in range(max(args.rounds, 3)):
        shutil.rmtree(out, ignore_errors=True)
        rc, cpu, wall, rss, err = measure([bin_, "sweep", sweep, "-o", out, "-j", "1", "-q"])
        cpus.append(cpu)
    ns_per_ir = 1e9 * statistics.median(cpus) / total
    over = (sweep_ir - sim) / runs
    print("## Per-run overhead beyond the simulation (callgrind, 160 runs, -j 1)\n")
    print(fmt_row(["instructions", "total", "per run"]))
    print(fmt_row(["---"] * 3))
    print(fmt_row(["whole process", f"{total:,}", f"{total / runs:,.0f}"]))
    print(fmt_row(["run_sweep (inclusive)", f"{sweep_ir:,}", f"{sweep_ir / runs:,.0f}"]))
    print(fmt_row(["simulate (inclusive)", f"{sim:,}", f"{sim / runs:,.0f}"]))
    print(fmt_row(["run_sweep outside simulate", f"{sweep_ir - sim:,}", f"{over:,.0f}"]))
    print(f"\nnative: {statistics.median(cpus):.3f} s CPU for the whole command (median of "
          f"{len(cpus)}), {ns_per_ir:.3f} ns per instruction -> overhead {over * ns_per_ir / 1e6:.4f} ms "
          f"per run (target <= 0.1 ms); the simulation is {sim / runs * ns_per_ir / 1e6:.3f} ms per run\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("build_dir")
    ap.add_argument("repo_root")
    ap.add_argument("work_dir")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--skip-real", action="store_true")
    ap.add_argument("--skip-scale", action="store_true")
    ap.add_argument("--skip-callgrind", action="store_true")
    ap.add_argument("--max-runs", type=int, default=10 ** 6)
    ap.add_argument("--real-runs", type=int, default=10 ** 5, choices=sorted(REAL_GRIDS),
                    help="runs of the real sweep: 10^5 (default) or 10^6 (about 7 CPU-minutes "
                         "per round and 0.25 GB per directory here)")
    args = ap.parse_args()
    bin_ = os.path.abspath(os.path.join(args.build_dir, "dobibs-sim"))
    synth = os.path.abspath(os.path.join(args.build_dir, "bench", "dobibs_sweep_synth"))
    root = os.path.abspath(args.repo_root)
    work = os.path.abspath(args.work_dir)
    os.makedirs(work, exist_ok=True)
    p = subprocess.run([bin_, "--version"], capture_output=True, text=True)
    print(f"# {p.stdout.strip()}, {os.cpu_count()} cores, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}\n")
    if not args.skip_callgrind:
        callgrind(args, bin_, work, root)
    if not args.skip_scale:
        scale(args, bin_, synth, work, root)
    if not args.skip_real:
        real(args, bin_, synth, work, root)
    return 0


if __name__ == "__main__":
    sys.exit(main())
