#!/usr/bin/python3
"""Mean RMSE against swept grid parameters: a line plot over one key, or a heatmap over two.

usage: grid_plot.py SWEEP_DIR --key KEY [-o OUT_PREFIX] [--component I] [--scenario NAME]
                    [--log-x]
       grid_plot.py SWEEP_DIR --heatmap KEY_X KEY_Y [--controller NAME] [--fix KEY=VALUE ...]
                    [-o OUT_PREFIX] [--scenario NAME] [--log-x] [--log-y]

Reads SWEEP_DIR/summary.h5, table /aggregates: one row per (scenario, grid point, controller).
The grid values come from its grid-value columns (one per key; key[i] per component of a list)
or, for summaries written before those columns, from the `grid_label` text.

--key: the value of KEY is the x axis; a vector value (e.g. wind.sigma=[3, 4, 0]) is reduced to
its Euclidean norm, or to component I with --component I. One line per controller (and per
combination of the other grid keys, if the grid has several), with a shaded 95% confidence band.
The y axis fits the data (means ± CI), it does not start at 0; --log-x labels every decade of a
logarithmic x axis (and 2 and 5 when fewer than two decades are in view). Default OUT_PREFIX:
SWEEP_DIR/grid_<KEY>.

--heatmap KEY_X KEY_Y: one panel per controller (or only --controller NAME), a cell per pair of
values coloured by the mean RMSE (one colour scale for all panels) and labelled with it. A cell
where seeds were lost (failed runs, or runs missing from the summary) is hatched and labelled
"n/N" with the seeds that count; a cell without any successful seed is grey. Other grid keys
must be fixed with --fix KEY=VALUE. Default OUT_PREFIX: SWEEP_DIR/heatmap_<KEY_X>_<KEY_Y>.

Writes OUT_PREFIX.png and OUT_PREFIX.pdf.

Exit status: 0 on success, 2 on bad input (missing directory, KEY not in the grid, component
out of range, values that are not numbers, --log-x with values that are not positive, a heatmap
key that is not a numeric grid key, other grid keys not fixed, an unknown controller).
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
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--key", metavar="KEY",
                      help="grid key for the x axis, as in the sweep file (e.g. wind.sigma)")
    mode.add_argument("--heatmap", nargs=2, metavar=("KEY_X", "KEY_Y"),
                      help="a heatmap over two grid keys (numbers, or KEY[i] components)")
    ap.add_argument("--controller", metavar="NAME", help="--heatmap: only this controller")
    ap.add_argument("--fix", action="append", default=[], metavar="KEY=VALUE",
                    help="--heatmap: the value of another grid key (repeatable)")
    ap.add_argument("--log-y", action="store_true", help="--heatmap: logarithmic y axis")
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
    fig, prefix = heatmap(args) if args.heatmap else figure(args)
    for p in dh.save_png_pdf(fig, prefix):
        print(p)
    return 0


def grid_values(s, rows):
    """{grid key: value} of each row: from the grid-value columns, else parsed from grid_label.
    A list-valued key has components key[0], key[1], ... as columns; it is returned both ways."""
    keys = s.aggregates.grid_keys()
    out = []
    for r in rows:
        if keys:
            v = {k: r[k] for k in keys}
            lists = {}
            for k in keys:
                base, sep, rest = k.rpartition("[")
                if sep and rest.endswith("]") and rest[:-1].isdigit():
                    lists.setdefault(base, []).append(r[k])
            v.update(lists)
        else:
            v = dobibs.parse_grid_label(r["grid_label"])
            for k, x in list(v.items()):
                if isinstance(x, list):
                    v.update({f"{k}[{i}]": c for i, c in enumerate(x)})
        out.append(v)
    return out


def heatmap_value(values, key):
    if key not in values:
        return None
    v = values[key]
    if not dh.is_number(v):
        raise dh.InputError(f"--heatmap: {key} is not a number at every grid point ({v!r}); "
                            "name a numeric key or one component, e.g. wind.sigma[0]")
    return float(v)


def heatmap(args):
    """The heatmap figure for parsed arguments, and the output prefix."""
    import numpy as np  # noqa: PLC0415
    s = dobibs.load_sweep(args.sweep_dir)
    scenario = s.resolve_scenario(args.scenario)
    rows = [r for r in s.aggregates if r["scenario"] == scenario]
    values = grid_values(s, rows)
    kx, ky = args.heatmap
    have = sorted({k for v in values for k in v if not isinstance(v[k], list)})
    for k in (kx, ky):
        if not values or k not in values[0]:
            raise dh.InputError(f"{s.path}: no grid key {k!r} in scenario {scenario!r} "
                                f"(grid keys: {', '.join(have) or 'none'})")
    if kx == ky:
        raise dh.InputError("--heatmap: give two different keys")
    fixed = {}
    for item in args.fix:
        k, sep, v = item.partition("=")
        if not sep or k not in have:
            raise dh.InputError(f"--fix {item!r}: expected KEY=VALUE with KEY one of {', '.join(have)}")
        fixed[k] = dobibs.parse_grid_value(v)
    others = [k for k in have if k not in (kx, ky) and k not in fixed and
              "[" not in k and len({repr(v[k]) for v in values}) > 1]
    others += [k for k in have if "[" in k and k.split("[")[0] not in (kx, ky) and k not in (kx, ky)
               and k not in fixed and k.split("[")[0] not in fixed and len({repr(v[k]) for v in values}) > 1
               and k.split("[")[0] not in others]
    if others:
        raise dh.InputError(f"--heatmap {kx} {ky}: the grid also varies {', '.join(sorted(set(others)))}; "
                            "fix each with --fix KEY=VALUE")

    def matches(v):
        for k, want in fixed.items():
            got = v.get(k)
            if isinstance(want, float) and dh.is_number(got):
                if float(got) != want:
                    return False
            elif str(got) != str(want):
                return False
        return True
    controllers = s.controllers()
    if args.controller:
        if args.controller not in controllers:
            raise dh.InputError(f"--controller {args.controller!r}: the sweep has {', '.join(controllers)}")
        controllers = [args.controller]
    cells = {}
    for r, v in zip(rows, values):
        if r["controller"] in controllers and matches(v):
            cells[(r["controller"], heatmap_value(v, kx), heatmap_value(v, ky))] = r
    if not cells:
        raise dh.InputError(f"--fix {' '.join(args.fix)}: no grid point has these values")
    xs = sorted({c[1] for c in cells})
    ys = sorted({c[2] for c in cells})
    expected = max(int(r["n"]) + int(r["failed"]) for r in s.aggregates if r["scenario"] == scenario)
    finite = [r["rmse_mean"] for r in cells.values() if dh.is_number(r["rmse_mean"])]
    lo, hi = (min(finite), max(finite)) if finite else (0.0, 1.0)
    plt = dh.pyplot()
    from matplotlib.colors import Normalize  # noqa: PLC0415
    norm = Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1e-9)
    n = len(controllers)
    fig, axes = plt.subplots(1, n, figsize=(1.6 + 3.4 * n, 3.6), squeeze=False, sharey=True)
    lost_cells = 0
    for ax, ctrl in zip(axes[0], controllers):
        grid = np.full((len(ys), len(xs)), np.nan)
        for (c, x, y), r in cells.items():
            if c == ctrl and dh.is_number(r["rmse_mean"]):
                grid[ys.index(y), xs.index(x)] = r["rmse_mean"]
        cmap = plt.get_cmap("viridis").copy()
        cmap.set_bad("#bbbbbb")
        im = ax.imshow(np.ma.masked_invalid(grid), origin="lower", cmap=cmap, norm=norm,
                       aspect="auto", interpolation="nearest")
        for (c, x, y), r in cells.items():
            if c != ctrl:
                continue
            i, j = ys.index(y), xs.index(x)
            ok = int(r["n"])
            label = f"{r['rmse_mean']:.3g}" if dh.is_number(r["rmse_mean"]) else "–"
            if ok < expected:
                lost_cells += 1
                ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="///",
                                           edgecolor="white" if dh.is_number(r["rmse_mean"]) else "black",
                                           linewidth=0))
                label += f"\n{ok}/{expected}"
            shade = norm(r["rmse_mean"]) if dh.is_number(r["rmse_mean"]) else 1.0
            ax.text(j, i, label, ha="center", va="center", fontsize=7,
                    color="white" if shade < 0.55 else "black")
        ax.set_xticks(range(len(xs)))
        ax.set_xticklabels([fmt_value(x) for x in xs], rotation=30 if len(xs) > 6 else 0)
        ax.set_yticks(range(len(ys)))
        ax.set_yticklabels([fmt_value(y) for y in ys])
        ax.set_xlabel(kx + (f" [{UNITS[kx]}]" if kx in UNITS else ""))
        if ax is axes[0][0]:
            ax.set_ylabel(ky + (f" [{UNITS[ky]}]" if ky in UNITS else ""))
        ax.set_title(ctrl)
        ax.grid(False)
    fig.colorbar(im, ax=list(axes[0]), label=r"mean steady-state RMSE of $\Vert p - p_d\Vert$ [m]")
    note = (f"; hatched: seeds lost (n/{expected} succeeded)" if lost_cells else "")
    fixed_text = (", " + ", ".join(args.fix)) if args.fix else ""
    fig.suptitle(f"sweep {s.name}, scenario {scenario}{fixed_text}: mean RMSE over up to "
                 f"{expected} seeds{note}", fontsize=9)
    prefix = args.output or os.path.join(args.sweep_dir, "heatmap_" + kx.replace("/", "_") + "_" +
                                         ky.replace("/", "_"))
    return fig, prefix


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
