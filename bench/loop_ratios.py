#!/usr/bin/python3
"""Each case of dobibs_bench_loops as a ratio of CPU time per simulated second to the yardstick
loop's, from one JSON run (median of the repetitions; run with --benchmark_repetitions=N and
--benchmark_enable_random_interleaving=true so that the rounds are interleaved).

Usage: bench/loop_ratios.py loops.json [--markdown]
"""
import json
import statistics
import sys


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    with open(argv[1], encoding="utf-8") as f:
        data = json.load(f)
    per_case = {}
    for b in data["benchmarks"]:
        if b.get("run_type") != "iteration" or b.get("error_occurred"):
            continue
        sim_s = b.get("sim_s")
        if not sim_s:
            continue
        # cpu_time is per iteration in the benchmark's unit; convert to ms per simulated second.
        scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b.get("time_unit", "ns")]
        per_case.setdefault(b["run_name"], []).append(b["cpu_time"] * scale / sim_s)
    if "BM_Yardstick" not in per_case:
        print("loop_ratios: no BM_Yardstick in the file", file=sys.stderr)
        return 1
    yard = statistics.median(per_case["BM_Yardstick"])
    rows = []
    for name, v in per_case.items():
        med = statistics.median(v)
        rows.append((name, len(v), med, min(v), max(v), med / yard))
    md = "--markdown" in argv
    if md:
        print("| case | rounds | CPU ms per sim s (median) | min | max | ratio to yardstick |")
        print("|---|---:|---:|---:|---:|---:|")
    for name, n, med, lo, hi, ratio in rows:
        if md:
            print(f"| {name} | {n} | {med:.4f} | {lo:.4f} | {hi:.4f} | {ratio:.2f} |")
        else:
            print(f"{name:40s} n={n:2d} median {med:.4f} ms/sim-s [{lo:.4f}, {hi:.4f}]"
                  f"  x{ratio:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
