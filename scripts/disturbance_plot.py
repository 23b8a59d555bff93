#!/usr/bin/python3
"""Grid plot of a disturbance study: one panel per scenario, mean RMSE +- 95% CI per controller.

usage: disturbance_plot.py SUMMARY_CSV [SUMMARY_CSV ...] -o OUT.png

Reads the summary.csv of one or more sweeps (docs/configuration.md: rmse_mean, rmse_ci95 per
scenario and controller); scenarios whose runs all failed are drawn as 'failed'.
Exit status 2 on bad input.
"""
import argparse
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("summary", nargs="+")
    ap.add_argument("-o", "--out", required=True)
    a = ap.parse_args()
    rows = []
    try:
        for p in a.summary:
            with open(p, newline="") as f:
                rows += list(csv.DictReader(f))
    except OSError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    ncol = min(4, len(scenarios))
    nrow = math.ceil(len(scenarios) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.2 * ncol, 2.6 * nrow), squeeze=False)
    for k, sc in enumerate(scenarios):
        ax = axes[k // ncol][k % ncol]
        for i, c in enumerate(ctrls):
            r = [x for x in rows if x["scenario"] == sc and x["controller"] == c]
            m = float(r[0]["rmse_mean"]) if r and r[0]["rmse_mean"] not in ("", "nan") else float("nan")
            ci = float(r[0]["rmse_ci95"]) if r and r[0]["rmse_ci95"] not in ("", "nan") else 0.0
            if math.isnan(m):
                ax.text(i, 0, "failed", rotation=90, ha="center", va="bottom", fontsize=8)
                continue
            ax.bar(i, m, yerr=ci, color=f"C{i}", capsize=3)
        ax.set_xticks(range(len(ctrls)))
        ax.set_xticklabels(ctrls, rotation=30, fontsize=7)
        ax.set_title(sc, fontsize=9)
        ax.set_ylabel("RMSE [m]", fontsize=8)
        ax.tick_params(labelsize=7)
    for k in range(len(scenarios), nrow * ncol):
        axes[k // ncol][k % ncol].axis("off")
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    return 0


if __name__ == "__main__":
    sys.exit(main())
