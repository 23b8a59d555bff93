#!/usr/bin/python3
"""Ablation table of a multi-scenario sweep: one row per scenario, one column per controller.

usage: ablation_table.py SWEEP_DIR [-o OUT.md] [--grid INDEX] [--baseline SCENARIO]

Reads SWEEP_DIR/summary.h5 (/aggregates). Each cell is the mean RMSE of ||p - p_d|| ± its 95%
confidence half-width over seeds, with the failed-run count when there are failures; a second
table gives each controller's RMSE relative to the baseline scenario's (default: `paper`), and
the last column says whether the paper's ordering BS > DOB-BS > IBS > DOB-IBS holds (means).
The paper's Table 1 row is appended for comparison. Writes Markdown to OUT.md and stdout.
Exit status 2 (with a message naming the file and field) for a grid point or baseline the sweep
does not have, or a summary without a row of a (scenario, controller) or with a count that is not
one.
"""

import argparse
import os
import sys

sys.dont_write_bytecode = True
# The dobibs package of this checkout (python/dobibs).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "python"))
import dobibs  # noqa: E402
from dobibs import scripting as dh  # noqa: E402

PAPER = {"BS": 0.26645, "DOB-BS": 0.14387, "IBS": 0.088845, "DOB-IBS": 0.052095}
ORDER = ["BS", "DOB-BS", "IBS", "DOB-IBS"]


def count(r, key, path):
    """A run count of an aggregate row (n, failed) as an int, InputError when it is not one."""
    v = r[key]
    if not dobibs.is_number(v) or v < 0 or v != int(v):
        raise dobibs.InputError(f"{path}: /aggregates: {key} = {v!r} for {r['scenario']}, "
                                f"{r['controller']}: expected a count of runs")
    return int(v)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sweep_dir")
    ap.add_argument("-o", "--output")
    ap.add_argument("--grid", type=int, default=0)
    ap.add_argument("--baseline", default=None,
                    help="scenario the second table is relative to (default: paper, if present)")
    a = ap.parse_args()
    s = dobibs.load_sweep(a.sweep_dir)
    # The sweep's scenarios and controllers, from its runs as well as its aggregates: an
    # aggregate row lost from the summary must show as missing, not as a controller not run.
    ctrls = list(dict.fromkeys(s.controllers() + list(s.runs["controller"])))
    scenarios = list(dict.fromkeys(s.scenarios() + list(s.runs["scenario"])))
    grids = sorted({int(r["grid"]) for r in s.aggregates})
    if a.grid not in grids:
        raise dobibs.InputError(f"{s.path}: no grid point {a.grid} (have: "
                                f"{', '.join(map(str, grids))}); choose with --grid")
    if a.baseline is not None and a.baseline not in scenarios:
        raise dobibs.InputError(f"{s.path}: --baseline: no scenario {a.baseline!r} (have: "
                                f"{', '.join(scenarios)})")
    baseline = a.baseline if a.baseline is not None else "paper"
    cells = {(r["scenario"], r["controller"]): r for r in s.aggregates if int(r["grid"]) == a.grid}
    # Every scenario has a row per controller at every grid point it has: a missing one means
    # the summary is incomplete (a merge that lost runs), not that the runs failed.
    ran = {(r["scenario"], r["controller"]) for r in s.runs if int(r["grid"]) == a.grid}
    absent = [f"{sc}/{c}" for sc in scenarios for c in ctrls if (sc, c) not in cells and (sc, c) in ran]
    if absent:
        raise dobibs.InputError(f"{s.path}: /aggregates has no row for grid point {a.grid} of "
                                f"{', '.join(absent[:6])}{' ...' if len(absent) > 6 else ''} "
                                "(an incomplete summary: merge the sweep again)")
    lines = ["| scenario | " + " | ".join(ctrls) + " | paper's ordering |",
             "|---|" + "---|" * len(ctrls) + "---|"]
    for sc in scenarios:
        if not any((sc, c) in cells for c in ctrls):
            continue  # this scenario has fewer grid points
        row, means = [], {}
        for c in ctrls:
            r = cells[(sc, c)]
            n, failed = count(r, "n", s.path), count(r, "failed", s.path)
            if n == 0:
                row.append(f"failed ({failed}/{failed})")
                continue
            means[c] = r["rmse_mean"]
            ci = r["rmse_ci95"]
            txt = (f"{r['rmse_mean']:.4f} ± {ci:.4f}" if dobibs.is_number(ci)
                   else f"{r['rmse_mean']:.4f}")
            if failed:
                txt += f" ({failed} failed)"
            row.append(txt)
        have = [c for c in ORDER if c in means]
        ordered = len(have) == len(ORDER) and all(means[x] > means[y] for x, y in zip(have, have[1:]))
        lines.append(f"| {sc} | " + " | ".join(row) + f" | {'yes' if ordered else 'no'} |")
    lines.append("| *paper, Table 1 (one SITL flight)* | " +
                 " | ".join(f"{PAPER[c]:.4f}" if c in PAPER else "" for c in ctrls) + " | yes |")
    base = {c: cells[(baseline, c)]["rmse_mean"] for c in ctrls
            if (baseline, c) in cells and count(cells[(baseline, c)], "n", s.path)}
    if base:
        lines += ["", f"RMSE relative to scenario `{baseline}`:", "",
                  "| scenario | " + " | ".join(ctrls) + " |", "|---|" + "---|" * len(ctrls)]
        for sc in scenarios:
            row = []
            for c in ctrls:
                r = cells.get((sc, c))
                row.append(f"{r['rmse_mean'] / base[c]:.2f}"
                           if r and count(r, "n", s.path) and c in base and base[c] else "—")
            lines.append(f"| {sc} | " + " | ".join(row) + " |")
    text = "\n".join(lines) + "\n"
    if a.output:
        dh.write_text_atomic(a.output, text)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    dh.run_main(main)
