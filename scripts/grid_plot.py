#!/usr/bin/python3
"""Mean RMSE (with a shaded 95% confidence band) against one swept grid parameter.

usage: grid_plot.py SWEEP_DIR --key KEY [-o OUT_PREFIX] [--component I] [--scenario NAME]
                    [--log-x]

Reads SWEEP_DIR/summary.h5, table /aggregates: one row per (scenario, grid point, controller),
with `grid_label` holding the grid point as "key=value ..." text. The value of KEY is the x
axis; a vector value (e.g. wind.sigma=[3, 4, 0]) is reduced to its Euclidean norm, or to
component I with --component I. One line per controller (and per combination of the other
grid keys, if the grid has several). The y axis fits the data (means ± CI), it does not start
at 0; --log-x labels every decade of a logarithmic x axis (and 2 and 5 when fewer than two
decades are in view). Writes OUT_PREFIX.png and OUT_PREFIX.pdf (default OUT_PREFIX:
SWEEP_DIR/grid_<KEY>).

Exit status: 0 on success, 2 on bad input (missing directory, KEY not in the grid, component
out of range, values that are not numbers, --log-x with values that are not positive).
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

LINESTYLES = ("-", "--", ":", "-.")
# Units of common grid keys (summary.h5 does not record the units of grid values).
UNITS = {"wind.sigma": "m/s", "wind.mean": "m/s", "wind.time_constant": "s", "wind.step": "s",
         "duration": "s", "controller.rate": "Hz", "actuator.time_constant": "s",
         "actuator.max_rotor_thrust": "N", "disturbance.linear_coefficient": "N s/m",
         "disturbance.force": "N", "vehicle.mass": "kg", "metrics.window_start": "s"}


def fmt_value(v):
    """A parsed grid value for a legend: 4.0 -> '4', [3.0, 4.0, 0.0] -> '[3, 4, 0]'."""
    if isinstance(v, list):
        return "[" + ", ".join(fmt_value(x) for x in v) + "]"
    return f"{v:g}" if dh.is_number(v) else str(v)


def x_value(value, key, component):
    """The number to plot for one grid value, and a description of the reduction."""
    if isinstance(value, list):
        if not value or not all(dh.is_number(v) for v in value):
            raise dh.InputError(f"{key}: value {value!r} is not a list of numbers")
        if component is None:
            return math.sqrt(sum(v * v for v in value)), "norm"
        if not -len(value) <= component < len(value):
            raise dh.InputError(f"--component {component}: {key} has {len(value)} components")
        return value[component], "component"
    if component is not None:
        raise dh.InputError(f"--component: {key} is a scalar ({value!r})")
    if dh.is_number(value):
        return value, "scalar"
    return None, "category"


def parse_args(argv=None):
    ap = argparse.ArgumentParser(
        description="Plot the mean steady-state RMSE (shaded: 95% confidence half-width) against "
                    "one grid parameter of a sweep, one line per controller; writes PNG and PDF.",
        epilog="Exit status: 0 on success, 2 on bad input.")
    ap.add_argument("sweep_dir", metavar="SWEEP_DIR", help="output directory of `dobibs-sim sweep`")
    ap.add_argument("--key", required=True, metavar="KEY",
                    help="grid key for the x axis, as in the sweep file (e.g. wind.sigma)")
    ap.add_argument("-o", "--output", metavar="OUT_PREFIX",
                    help="output path without extension (default: SWEEP_DIR/grid_<KEY>)")
    ap.add_argument("--component", type=int, metavar="I",
                    help="for a vector-valued KEY: plot component I (0-based) instead of the norm")
    ap.add_argument("--scenario", metavar="NAME", help="sweep scenario (default: the first)")
    ap.add_argument("--log-x", action="store_true",
                    help="logarithmic x axis (every decade labelled, minor ticks at 2-9; the "
                         "values must be positive)")
    return ap.parse_args(argv)


def log_tick_label(x, _pos=None):
    """A tick value as plain text: 0.1, 1, 20, 5000 (no 10^k notation)."""
    return f"{x:g}"


def decades_in(lo, hi):
    """The powers of ten in [lo, hi]."""
    return [10.0 ** k for k in range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1)
            if lo <= 10.0 ** k <= hi]


def set_log_x(ax, xs):
    """Logarithmic x axis fitted to `xs`: a labelled major tick on every decade, minor ticks at
    2-9 times each decade; when fewer than two decades are in view, the minor ticks at 2 and 5
    are labelled too, so that every axis has at least two labels."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter  # noqa: PLC0415
    lo, hi = min(xs), max(xs)
    pad = (hi / lo) ** 0.05 if hi > lo else 1.5
    ax.set_xscale("log")
    ax.set_xlim(lo / pad, hi * pad)
    ax.xaxis.set_major_locator(LogLocator(base=10, numticks=100))
    ax.xaxis.set_major_formatter(FuncFormatter(log_tick_label))
    ax.xaxis.set_minor_locator(LogLocator(base=10, subs=range(2, 10), numticks=100))
    if len(decades_in(lo / pad, hi * pad)) < 2:
        def minor_label(x, _pos=None):
            lead = round(x / 10.0 ** math.floor(math.log10(x) + 1e-9))
            return log_tick_label(x) if lead in (2, 5) else ""
        ax.xaxis.set_minor_formatter(FuncFormatter(minor_label))
    else:
        ax.xaxis.set_minor_formatter(NullFormatter())


def fit_y(ax, lows, highs):
    """y limits around the data (mean ± CI of every point) with a 6% margin rather than from 0;
    never below 0, since an RMSE is not negative."""
    lows = [v for v in lows if math.isfinite(v)]
    highs = [v for v in highs if math.isfinite(v)]
    if not lows or not highs:
        return
    lo, hi = max(min(lows), 0.0), max(highs)
    margin = 0.06 * (hi - lo) if hi > lo else 0.06 * abs(hi) or 1e-3
    ax.set_ylim(max(lo - margin, 0.0), hi + margin)


def main():
    args = parse_args()
    fig, prefix = figure(args)
    for p in dh.save_png_pdf(fig, prefix):
        print(p)
    return 0


def figure(args):
    """The figure for parsed arguments, and the output prefix."""
    s = dobibs.load_sweep(args.sweep_dir)
    scenario = s.resolve_scenario(args.scenario)
    rows = [r for r in s.aggregates if r["scenario"] == scenario]

    # Group the rows into lines: controller x (the other grid keys' values).
    lines, keys_seen, kinds = {}, set(), set()
    for r in rows:
        values = dobibs.parse_grid_label(r["grid_label"])
        keys_seen.update(values)
        if args.key not in values:
            continue
        x, kind = x_value(values[args.key], args.key, args.component)
        kinds.add(kind)
        rest = " ".join(f"{k}={fmt_value(v)}" for k, v in values.items() if k != args.key)
        lines.setdefault((r["controller"], rest), []).append(
            (x, values[args.key], r["rmse_mean"], r["rmse_ci95"], int(r["n"]), int(r["failed"])))
    if not lines:
        have = ", ".join(sorted(keys_seen)) or "none (the sweep has no grid)"
        raise dh.InputError(f"{s.path}: no grid key {args.key!r} in scenario {scenario!r} "
                            f"(grid keys: {have})")
    if "category" in kinds and kinds != {"category"}:
        raise dh.InputError(f"{args.key}: mixes numbers and other values")
    categorical = kinds == {"category"}
    if categorical:
        cats = list(dict.fromkeys(str(p[1]) for pts in lines.values() for p in pts))
        lines = {k: [(cats.index(str(p[1])),) + p[1:] for p in pts] for k, pts in lines.items()}
    n_values = len({p[0] for pts in lines.values() for p in pts})
    log_x = args.log_x and not categorical
    if log_x:
        bad = sorted({p[0] for pts in lines.values() for p in pts if not p[0] > 0})
        if bad:
            raise dh.InputError(f"--log-x: {args.key} has values that are not positive "
                                f"({', '.join(f'{b:g}' for b in bad)})")

    plt = dh.pyplot()
    fig, ax = plt.subplots(figsize=(6.8 + (2.6 if len(lines) > 6 else 0), 4.0))
    controllers = s.controllers()
    rests = list(dict.fromkeys(rest for _, rest in lines))
    lows, highs = [], []
    for (ctrl, rest), pts in sorted(lines.items(),
                                    key=lambda kv: (controllers.index(kv[0][0]), rests.index(kv[0][1]))):
        pts.sort(key=lambda p: p[0])
        xs = [p[0] for p in pts]
        mean = [p[2] if dh.is_number(p[2]) else math.nan for p in pts]
        ci = [p[3] if dh.is_number(p[3]) else 0.0 for p in pts]
        color = dh.controller_color(ctrl, controllers.index(ctrl))
        ls = LINESTYLES[rests.index(rest) % len(LINESTYLES)]
        failed = sum(p[5] for p in pts)
        label = ctrl + (f" ({rest})" if rest else "") + (f" — {failed} failed runs" if failed else "")
        ax.plot(xs, mean, ls, marker="o", ms=3.5, color=color, label=label)
        ax.fill_between(xs, [m - c for m, c in zip(mean, ci)], [m + c for m, c in zip(mean, ci)],
                        color=color, alpha=0.18, lw=0)
        lows += [m - c for m, c in zip(mean, ci)]
        highs += [m + c for m, c in zip(mean, ci)]

    key = args.key
    if categorical:
        ax.set_xticks(range(len(cats)))
        ax.set_xticklabels(cats, rotation=20 if max(len(c) for c in cats) > 6 else 0)
        xlabel = f"{key} (categories)"
    elif kinds == {"norm"}:
        xlabel = f"‖{key}‖ (Euclidean norm of the vector value)"
    elif kinds == {"component"}:
        xlabel = f"{key}[{args.component}] (component {args.component} of the vector value)"
    else:
        xlabel = key
    if key in UNITS and not categorical:
        xlabel += f" [{UNITS[key]}]"
    ax.set_xlabel(xlabel)
    ax.set_ylabel(r"steady-state RMSE of $\Vert p - p_d\Vert$ [m]")
    if log_x:
        set_log_x(ax, [p[0] for pts in lines.values() for p in pts])
    fit_y(ax, lows, highs)
    if len(lines) > 6:
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), borderaxespad=0, fontsize=7)
    else:
        ax.legend(loc="best")
    n_seeds = max((p[4] + p[5] for pts in lines.values() for p in pts), default=0)
    ax.set_title(f"RMSE against {key}: mean over seeds (up to {n_seeds}), shaded ± 95% CI\n"
                 f"sweep {s.name}, scenario {scenario}, {n_values} grid value(s)")
    fig.tight_layout()
    prefix = args.output or os.path.join(args.sweep_dir, "grid_" + key.replace("/", "_"))
    return fig, prefix


if __name__ == "__main__":
    dh.run_main(main)
