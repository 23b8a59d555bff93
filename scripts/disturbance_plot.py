#!/usr/bin/python3
"""Grid plot of a disturbance study: one panel per scenario, mean RMSE +- 95% CI per controller.

usage: disturbance_plot.py SUMMARY_CSV [SUMMARY_CSV ...] -o OUT.png

Reads the summary.csv of one or more sweeps (docs/configuration.md: rmse_mean, rmse_ci95 per
scenario and controller); scenarios whose runs all failed are drawn as 'failed'. The figure is
written atomically (a temporary file, then a rename), in the format its name gives.
Exit status 2 on bad input (a missing file or column, a value that is not a number), naming the
file, line and column.
"""
import argparse
import csv
import math
import os
import sys

sys.dont_write_bytecode = True
# The dobibs package of this checkout (python/dobibs).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "python"))
import dobibs  # noqa: E402
from dobibs import scripting as dh  # noqa: E402

COLUMNS = ("scenario", "controller", "rmse_mean", "rmse_ci95")


def read_summary(path):
    """The rows of one summary.csv as dicts; InputError naming the file, line and column."""
    dobibs._common.require_regular_file(path, "a sweep's summary.csv")
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
            if missing:
                raise dobibs.InputError(f"{path}:1: no column {', '.join(missing)} (expected the "
                                        "summary.csv of a sweep)")
            rows = []
            for r in reader:
                for c in ("rmse_mean", "rmse_ci95"):
                    v = r[c]
                    if v in ("", "nan", None):
                        r[c] = float("nan")
                        continue
                    try:
                        r[c] = float(v)
                    except ValueError:
                        raise dobibs.InputError(f"{path}:{reader.line_num}: column {c}: expected a "
                                                f"number, got {v!r}") from None
                rows.append(r)
    except OSError as e:
        raise dobibs.InputError(f"{path}: {e.strerror or e}") from e
    except UnicodeDecodeError as e:
        raise dobibs.InputError(f"{path}: not UTF-8 text ({e.reason} at byte {e.start})") from e
    except csv.Error as e:
        raise dobibs.InputError(f"{path}: not a CSV file ({e})") from e
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("summary", nargs="+")
    ap.add_argument("-o", "--out", required=True)
    a = ap.parse_args()
    rows = []
    for p in a.summary:
        rows += read_summary(p)
    if not rows:
        raise dobibs.InputError(f"{', '.join(a.summary)}: no rows (no scenario to plot)")
    try:
        import matplotlib  # noqa: PLC0415
    except ImportError as e:
        raise dobibs.InputError(f"{e}; run with /usr/bin/python3 (Debian python3-matplotlib)") from e
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    ncol = min(4, len(scenarios))
    nrow = math.ceil(len(scenarios) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.2 * ncol, 2.6 * nrow), squeeze=False)
    for k, sc in enumerate(scenarios):
        ax = axes[k // ncol][k % ncol]
        for i, c in enumerate(ctrls):
            r = [x for x in rows if x["scenario"] == sc and x["controller"] == c]
            m = r[0]["rmse_mean"] if r else float("nan")
            ci = r[0]["rmse_ci95"] if r and math.isfinite(r[0]["rmse_ci95"]) else 0.0
            if not math.isfinite(m):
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
    dh.savefig_atomic(fig, a.out, dpi=120)
    return 0


if __name__ == "__main__":
    dh.run_main(main)
