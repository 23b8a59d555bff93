#!/usr/bin/python3
"""Table 1 of the paper (steady-state RMSE of ||p~|| per controller) from a sweep's summary.h5.

usage: table1.py SWEEP_DIR [-o OUT_PREFIX] [--scenario NAME] [--grid INDEX] [--paper LIST]

Reads SWEEP_DIR/summary.h5 (layout `dobibs-sweep-summary`, docs/hdf5-layout.md), table
/aggregates, one row per controller of the chosen scenario and grid point, and writes
OUT_PREFIX.md (Markdown) and OUT_PREFIX.tex (a LaTeX booktabs tabular; needs
\\usepackage{booktabs}). Columns: controller, n (successful runs), failed runs, mean RMSE
± 95% confidence half-width (Student t over seeds, as computed by the sweep), standard
deviation, the paper's value and the ratio ours/paper ("not in the paper" for the baselines,
e.g. SE3 from configs/paper/table1-baselines.yaml). A controller none of whose seeds succeeded has
empty statistics cells and "all N" in the failed column. Below the table, each controller's
paired difference against the sweep's reference controller (paired.reference; default DOB-IBS
when the sweep has it, else the first listed; named in the heading):
"IBS − DOB-IBS = +0.00031 ± 0.00052 m (paired, 20 seeds, p = 0.23)", the mean over seed indices
where both runs succeeded ± its 95% CI, and the paired t-test p-value, as computed by the sweep;
the controllers without a single pair are listed together on one line. The Markdown is also
printed to stdout. OUT_PREFIX.md and .tex must not be files the sweep wrote (summary.md, ...).

Exit status: 0 on success, 2 on bad input (missing directory, not a sweep summary, unknown
scenario or grid point, malformed --paper, an output that is one of the sweep's files).
"""

import argparse
import math
import os
import sys

sys.dont_write_bytecode = True  # no __pycache__ next to the scripts
# The dobibs package of this checkout (python/dobibs).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "python"))
import dobibs  # noqa: E402
from dobibs import scripting as dh  # noqa: E402

# Table 1 of Moeini et al. (one jMAVSim SITL flight per controller), RMSE of ||p~|| [m].
PAPER_RMSE = {"BS": 0.26645, "DOB-BS": 0.14387, "IBS": 0.088845, "DOB-IBS": 0.052095}
DEFAULT_PAPER = ",".join(f"{k}={v:g}" for k, v in PAPER_RMSE.items())
DECIMALS = 5  # of the RMSE columns [m]
# Rows of controllers the paper did not fly (the baselines: SE3, PX4, ...) say so in the paper
# column, so a reader never mistakes a baseline for a reproduced number.
NOT_IN_PAPER = "not in the paper"


def in_paper(row):
    return row["controller"] in PAPER_RMSE


def parse_paper(text):
    """'BS=0.26645,DOB-BS=0.14387' -> {'BS': 0.26645, ...}; '' or 'none' -> {}."""
    out = {}
    if text.strip().lower() in ("", "none"):
        return out
    for item in text.split(","):
        name, sep, value = item.partition("=")
        name = name.strip()
        try:
            v = float(value)
        except ValueError:
            v = math.nan
        if not sep or not name or not math.isfinite(v) or v <= 0:
            raise dh.InputError(f"--paper: expected NAME=VALUE with a positive VALUE, got {item!r}")
        out[name] = v
    return out


def fmt(x, decimals=DECIMALS):
    return f"{x:.{decimals}f}" if dh.is_number(x) else ""


def failed_cell(r):
    """The failed count; "all N" when no seed succeeded (then the statistics cells are empty)."""
    return f"all {r['failed']}" if r["n"] == 0 and r["failed"] > 0 else str(r["failed"])


def build_rows(cell, paper):
    rows = []
    for a in cell:
        p = paper.get(a["controller"])
        ratio = a["rmse_mean"] / p if p and dh.is_number(a["rmse_mean"]) else math.nan
        rows.append({
            "controller": a["controller"], "n": int(a["n"]), "failed": int(a["failed"]),
            "mean": a["rmse_mean"], "ci95": a["rmse_ci95"], "std": a["rmse_std"],
            "paper": p, "ratio": ratio,
        })
    return rows


def paired_lines(cell, reference):
    """'IBS − DOB-IBS = +0.00031 ± 0.00052 m (paired, 20 seeds, p = 0.23)' per non-reference row;
    the controllers without a single pair (every seed failed in one of the two) on one line."""
    out = []
    if not reference:  # a summary without summary.h5's attributes: the row compared with none
        reference = next((a["controller"] for a in cell if a.get("ref_pairs", 0) == 0), "")
    unpaired = []
    for a in cell:
        if a["controller"] == reference:
            continue
        if not a.get("ref_pairs", 0):
            unpaired.append(a["controller"])
            continue
        ci = f" ± {fmt(a['ref_diff_ci95'])}" if dh.is_number(a["ref_diff_ci95"]) else ""
        mean = f"{a['ref_diff_mean']:+.{DECIMALS}f}"
        p = f", p = {a['ref_diff_p']:.2g}" if dh.is_number(a["ref_diff_p"]) else ""
        out.append(f"{a['controller']} − {reference} = {mean}{ci} m "
                   f"(paired, {int(a['ref_pairs'])} seeds{p})")
    if unpaired:
        out.append(f"not compared with {reference} (no seed where both succeeded): "
                   + ", ".join(unpaired))
    return out


def markdown(rows, title, source, paired=(), reference=""):
    lines = [f"**Table 1.** {title}", "",
             "| Controller | n | failed | RMSE mean ± 95% CI [m] | std [m] | paper [m] | ours / paper |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        ci = f" ± {fmt(r['ci95'])}" if dh.is_number(r["ci95"]) else ""
        paper = f"{r['paper']:g}" if r["paper"] else ("" if in_paper(r) else NOT_IN_PAPER)
        ratio = f"{r['ratio']:.2f}" if dh.is_number(r["ratio"]) else ""
        lines.append(f"| {r['controller']} | {r['n']} | {failed_cell(r)} | {fmt(r['mean'])}{ci} | "
                     f"{fmt(r['std'])} | {paper} | {ratio} |")
    if paired:
        against = f" against {reference} (the sweep's reference controller)" if reference else ""
        lines += ["", f"Paired differences of the RMSE{against} (same seed index: same wind and "
                  "noise), mean ± 95% CI:", ""] + [f"- {x}" for x in paired]
    lines += ["", source, ""]
    return "\n".join(lines)


def tex_escape(s):
    rep = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
           "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\^{}"}
    return "".join(rep.get(c, c) for c in s)


def latex(rows, title, source):
    out = [f"% Table 1: {tex_escape(title)}", f"% {tex_escape(source)}",
           "% Needs \\usepackage{booktabs}.",
           "\\begin{tabular}{lrrrrrr}", "\\toprule",
           "Controller & $n$ & failed & RMSE [m] & std [m] & paper [m] & ours/paper \\\\",
           "\\midrule"]
    for r in rows:
        mean = (f"${fmt(r['mean'])} \\pm {fmt(r['ci95'])}$" if dh.is_number(r["ci95"])
                else (f"${fmt(r['mean'])}$" if dh.is_number(r["mean"]) else ""))
        std = f"${fmt(r['std'])}$" if dh.is_number(r["std"]) else ""
        paper = f"${r['paper']:g}$" if r["paper"] else ("" if in_paper(r) else NOT_IN_PAPER)
        ratio = f"${r['ratio']:.2f}$" if dh.is_number(r["ratio"]) else ""
        out.append(f"{tex_escape(r['controller'])} & {r['n']} & {tex_escape(failed_cell(r))} & "
                   f"{mean} & {std} & {paper} & {ratio} \\\\")
    out += ["\\bottomrule", "\\end{tabular}", ""]
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(
        description="Regenerate the paper's Table 1 (steady-state RMSE of ||p~|| per controller) "
                    "from SWEEP_DIR/summary.h5; writes OUT_PREFIX.md and OUT_PREFIX.tex and "
                    "prints the Markdown.",
        epilog="Exit status: 0 on success, 2 on bad input.")
    ap.add_argument("sweep_dir", metavar="SWEEP_DIR", help="output directory of `dobibs-sim sweep`")
    ap.add_argument("-o", "--output", metavar="OUT_PREFIX",
                    help="output path without extension (default: SWEEP_DIR/table1)")
    ap.add_argument("--scenario", metavar="NAME", help="sweep scenario (default: the first)")
    ap.add_argument("--grid", metavar="INDEX", type=int, help="grid point index (default: 0)")
    ap.add_argument("--paper", metavar="LIST", default=DEFAULT_PAPER,
                    help="the paper's values, NAME=RMSE[,...] by controller display name, or "
                         f"'none' (default: {DEFAULT_PAPER})")
    args = ap.parse_args()

    paper = parse_paper(args.paper)
    s = dobibs.load_sweep(args.sweep_dir)
    scenario = s.resolve_scenario(args.scenario)
    grid, label = s.resolve_grid(scenario, args.grid)
    rows = build_rows(s.cell(scenario, grid), paper)

    where = f"scenario `{scenario}`" + ("" if label == "-" else f", grid point {grid} ({label})")
    title = (f"Steady-state RMSE of ‖p̃‖ = ‖p − p_d‖, sweep `{s.name}`, {where}; mean over seeds "
             "± 95% confidence half-width (Student t); paper: one SITL flight per controller.")
    source = (f"Source: {os.path.join(args.sweep_dir, 'summary.h5')}"
              + (f" (code {s.attrs['code_version']})" if s.attrs.get("code_version") else ""))
    cell = s.cell(scenario, grid)
    reference = s.attrs.get("paired_reference", "")
    paired = paired_lines(cell, reference)
    md = markdown(rows, title, source, paired, reference)
    tex_title = (f"steady-state RMSE of ||p - p_d||, sweep {s.name}, scenario {scenario}"
                 + ("" if label == "-" else f", grid point {grid} ({label})")
                 + "; mean +- 95% CI over seeds")
    tex = latex(rows, tex_title, source)

    prefix = args.output or os.path.join(args.sweep_dir, "table1")
    for path in (prefix + ".md", prefix + ".tex"):  # both checked before either is written
        dh.require_replaceable_output(path)
    dh.write_text_atomic(prefix + ".md", md)
    dh.write_text_atomic(prefix + ".tex", tex)
    sys.stdout.write(md)
    print(f"wrote {prefix}.md, {prefix}.tex", file=sys.stderr)
    return 0


if __name__ == "__main__":
    dh.run_main(main)
