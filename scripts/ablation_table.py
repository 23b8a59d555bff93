#!/usr/bin/python3
"""Ablation table of a multi-scenario sweep: one row per scenario, one column per controller.

usage: ablation_table.py SWEEP_DIR [-o OUT.md] [--grid INDEX] [--baseline SCENARIO]

Reads SWEEP_DIR/summary.h5 (/aggregates). Each cell is the mean RMSE of ||p - p_d|| ± its 95%
confidence half-width over seeds, with the failed-run count when there are failures; a second
table gives each controller's RMSE relative to the baseline scenario's (default: `paper`), and
the last column says whether the paper's ordering BS > DOB-BS > IBS > DOB-IBS holds (means).
The paper's Table 1 row is appended for comparison. Writes Markdown to OUT.md and stdout.
"""

import argparse
import math
import os
import sys

sys.dont_write_bytecode = True
# The dobibs package of this checkout (python/dobibs).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "python"))
import dobibs  # noqa: E402
from dobibs import scripting as dh  # noqa: E402

PAPER = {"BS": 0.26645, "DOB-BS": 0.14387, "IBS": 0.088845, "DOB-IBS": 0.052095}
ORDER = ["BS", "DOB-BS", "IBS", "DOB-IBS"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sweep_dir")
    ap.add_argument("-o", "--output")
    ap.add_argument("--grid", type=int, default=0)
    ap.add_argument("--baseline", default="paper")
    a = ap.parse_args()
    s = dobibs.load_sweep(a.sweep_dir)
    ctrls = s.controllers()
    cells = {(r["scenario"], r["controller"]): r for r in s.aggregates if int(r["grid"]) == a.grid}
    lines = ["| scenario | " + " | ".join(ctrls) + " | paper's ordering |",
             "|---|" + "---|" * len(ctrls) + "---|"]
    for sc in s.scenarios():
        row, means = [], {}
        for c in ctrls:
            r = cells.get((sc, c))
            if r is None or not r["n"]:
                row.append(f"failed ({int(r['failed']) if r else '?'}/{int(r['failed']) if r else '?'})")
                continue
            means[c] = r["rmse_mean"]
            txt = f"{r['rmse_mean']:.4f} ± {r['rmse_ci95']:.4f}" if math.isfinite(r["rmse_ci95"]) else f"{r['rmse_mean']:.4f}"
            if r["failed"]:
                txt += f" ({int(r['failed'])} failed)"
            row.append(txt)
        have = [c for c in ORDER if c in means]
        ordered = len(have) == len(ORDER) and all(means[x] > means[y] for x, y in zip(have, have[1:]))
        lines.append(f"| {sc} | " + " | ".join(row) + f" | {'yes' if ordered else 'no'} |")
    lines.append("| *paper, Table 1 (one SITL flight)* | " +
                 " | ".join(f"{PAPER[c]:.4f}" if c in PAPER else "" for c in ctrls) + " | yes |")
    base = {c: cells[(a.baseline, c)]["rmse_mean"] for c in ctrls
            if (a.baseline, c) in cells and cells[(a.baseline, c)]["n"]}
    if base:
        lines += ["", f"RMSE relative to scenario `{a.baseline}`:", "",
                  "| scenario | " + " | ".join(ctrls) + " |", "|---|" + "---|" * len(ctrls)]
        for sc in s.scenarios():
            row = []
            for c in ctrls:
                r = cells.get((sc, c))
                row.append(f"{r['rmse_mean'] / base[c]:.2f}" if r and r["n"] and c in base else "—")
            lines.append(f"| {sc} | " + " | ".join(row) + " |")
    text = "\n".join(lines) + "\n"
    if a.output:
        dh.write_text_atomic(a.output, text)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    dh.run_main(main)
