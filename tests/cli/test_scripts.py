#!/usr/bin/python3
"""Tests of the figure and table scripts (scripts/table1.py, figures.py, grid_plot.py).

usage: test_scripts.py DOBIBS_SIM_BINARY REPO_ROOT

Runs a small sweep (the paper scenario shortened to 6 s, 2 seeds, 2 wind.sigma grid points,
traces of seed 0) in a temporary directory, runs the three scripts on it with this Python
(sys.executable; it needs Debian's python3-numpy, python3-h5py and python3-matplotlib, so run
it with /usr/bin/python3) and checks what they wrote against summary.h5. Prints one line per
check and a final line "N passed, M failed"; exits 1 if any check failed, 2 on bad usage.
"""

import importlib
import importlib.util
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import time

TIMEOUT_S = 120
BINARY = REPO = WORK = None
RESULTS = []  # (name, ok, detail)

CONTROLLERS = ["BS", "DOB-BS", "IBS", "DOB-IBS"]
PAPER = {"BS": 0.26645, "DOB-BS": 0.14387, "IBS": 0.088845, "DOB-IBS": 0.052095}
FIGURES = ["fig3_trajectories", "fig4_error_norm", "fig5_dobibs_position_error",
           "fig6_dobibs_disturbance_estimate", "fig7_dobibs_euler", "fig8_dobibs_inputs"]
SWEEP_YAML = """\
name: scripts_test
controllers: [bs, dob_bs, ibs, dob_ibs]
scenarios:
  - name: paper
    file: {scenario}
    set: {{duration: 6, metrics.window_start: 3}}
seeds: 2
traces: {{first: 1}}
grid:
  wind.sigma: [[3, 4, 0], [6, 8, 0]]
"""
# A take-off before switch-on (the SITL procedure: the trace starts at t = -2 s) with jMAVSim's
# quadratic drag, and the paper scenario with rotor aerodynamics instead of its drag.
TAKEOFF_YAML = """\
name: takeoff
controllers: [dob_ibs]
scenarios:
  - name: takeoff
    file: {sitl}
    set: {{duration: 3, metrics.window_start: 1, sitl.procedure.enabled: true, sitl.procedure.hover_duration: 2}}
  - name: aero
    file: {scenario}
    set: {{duration: 3, metrics.window_start: 1, disturbance.model: none, disturbance.aero.rotor_drag: 0.005,
           disturbance.aero.parasitic_quadratic: [0.01, 0.01, 0.02]}}
seeds: 1
traces: all
"""
KDF_YAML = """\
name: kdf
controllers: [dob_bs, dob_ibs]
scenarios:
  - name: paper
    file: {scenario}
    set: {{duration: 6, metrics.window_start: 3}}
seeds: 3
grid:
  controller.gains.k_df: [0.1, 0.3, 1, 3, 10]
"""


def run(cmd, timeout=TIMEOUT_S):
    """Run a command in WORK; returns (exit code, stdout, stderr); exit code None on timeout."""
    try:
        p = subprocess.run(cmd, cwd=WORK, capture_output=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, "", f"timed out after {timeout} s"
    return p.returncode, p.stdout.decode("utf-8", "replace"), p.stderr.decode("utf-8", "replace")


def script(name, *args):
    return run([sys.executable, os.path.join(REPO, "scripts", name), *args])


def check(name):
    """Decorator: a check passes unless it raises; AssertionError text is the failure detail."""

    def wrap(fn):
        t0 = time.monotonic()
        try:
            fn()
            ok, detail = True, ""
        except AssertionError as e:
            ok, detail = False, str(e)
        except Exception as e:  # noqa: BLE001 - a crashing check is a failure, not an abort
            ok, detail = False, f"{type(e).__name__}: {e}"
        ms = (time.monotonic() - t0) * 1e3
        RESULTS.append((name, ok, detail))
        print(f"{'ok  ' if ok else 'FAIL'} {name} ({ms:.0f} ms)" + ("" if ok else f"\n     {detail}"))
        return fn

    return wrap


def expect_exit(result, want, what):
    code, _, err = result
    assert code == want, f"{what}: exit code {code}, expected {want}; stderr: {err.strip()[-600:]!r}"
    assert "Traceback" not in err, f"{what}: Python traceback on stderr: {err.strip()[-600:]!r}"


def png_size(path):
    """(width, height) from the PNG signature and IHDR chunk; AssertionError if not a PNG."""
    with open(path, "rb") as fh:
        head = fh.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path}: no PNG signature"
    length, kind = struct.unpack(">I4s", head[8:16])
    assert kind == b"IHDR" and length == 13, f"{path}: first chunk is {kind!r}, not IHDR"
    return struct.unpack(">II", head[16:24])


def check_png(path, max_bytes=300_000):
    assert os.path.isfile(path), f"{path} missing"
    size = os.path.getsize(path)
    assert 0 < size < max_bytes, f"{path}: {size} bytes (expected 1 .. {max_bytes})"
    w, h = png_size(path)
    assert 300 <= w <= 2500 and 200 <= h <= 2500, f"{path}: implausible image size {w} x {h}"


def check_pdf(path):
    assert os.path.isfile(path), f"{path} missing"
    assert os.path.getsize(path) > 0, f"{path} is empty"
    with open(path, "rb") as fh:
        assert fh.read(5) == b"%PDF-", f"{path}: no PDF header"


def no_temp_files(d):
    left = [f for f in os.listdir(d) if ".tmp" in f]
    assert not left, f"temporary files left in {d}: {left}"


def aggregates(summary_h5, grid):
    """{controller: row} of /aggregates at one grid point, read directly with h5py."""
    import h5py  # noqa: PLC0415

    def col(ds):
        if h5py.check_string_dtype(ds.dtype) is not None:
            return [v.decode("utf-8") if isinstance(v, bytes) else str(v) for v in ds[()]]
        return list(ds[()])

    with h5py.File(summary_h5, "r") as f:
        cols = {k: col(ds) for k, ds in f["aggregates"].items()}
    out = {}
    for i in range(len(cols["controller"])):
        if int(cols["grid"][i]) == grid:
            out[cols["controller"][i]] = {k: v[i] for k, v in cols.items()}
    return out


def close(printed, value):
    """`printed` (text) equals `value` to the precision it is printed with."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return abs(float(printed) - float(value)) <= 0.5 * 10 ** -decimals + 1e-12


def md_rows(text):
    """Data rows of the Markdown table: lists of cell strings (header and rule left out)."""
    rows = [ln for ln in text.splitlines() if ln.startswith("|")]
    assert len(rows) >= 2 and re.match(r"^\|[-:| ]+\|$", rows[1]), "no Markdown table found"
    return [[c.strip() for c in r.strip().strip("|").split("|")] for r in rows[2:]]


def check_table(md, agg, paper):
    rows = md_rows(md)
    names = [r[0] for r in rows]
    assert names == CONTROLLERS, f"table rows {names}, expected {CONTROLLERS}"
    for r in rows:
        a = agg[r[0]]
        assert int(r[1]) == int(a["n"]), f"{r[0]}: n {r[1]} != {a['n']}"
        assert int(r[2]) == int(a["failed"]), f"{r[0]}: failed {r[2]} != {a['failed']}"
        m = re.fullmatch(r"([0-9.]+) ± ([0-9.]+)", r[3])
        assert m, f"{r[0]}: cannot read mean ± CI from {r[3]!r}"
        assert close(m.group(1), a["rmse_mean"]), f"{r[0]}: mean {m.group(1)} != {a['rmse_mean']}"
        assert close(m.group(2), a["rmse_ci95"]), f"{r[0]}: CI {m.group(2)} != {a['rmse_ci95']}"
        assert close(r[4], a["rmse_std"]), f"{r[0]}: std {r[4]} != {a['rmse_std']}"
        assert close(r[5], paper[r[0]]), f"{r[0]}: paper {r[5]} != {paper[r[0]]}"
        assert close(r[6], a["rmse_mean"] / paper[r[0]]), f"{r[0]}: ratio {r[6]} wrong"


def band_range(summary_h5):
    """(lowest mean - CI, highest mean + CI) over the aggregates of a summary."""
    import h5py  # noqa: PLC0415
    with h5py.File(summary_h5, "r") as f:
        mean, ci = f["aggregates/rmse_mean"][()], f["aggregates/rmse_ci95"][()]
    return float(min(mean - ci)), float(max(mean + ci))


def grid_plot_module():
    """scripts/grid_plot.py imported as a module (its figure() returns the matplotlib figure)."""
    spec = importlib.util.spec_from_file_location("grid_plot", os.path.join(REPO, "scripts", "grid_plot.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def axis_ticks(fig):
    """(major [(label, x)], minor [(label, x)], x limits, y limits) of the figure's axes, with
    only the ticks inside the x limits."""
    ax = fig.axes[0]
    fig.canvas.draw()
    x0, x1 = ax.get_xlim()

    def ticks(minor):
        return [(t.get_text(), x) for t, x in zip(ax.get_xticklabels(minor=minor), ax.get_xticks(minor=minor))
                if x0 <= x <= x1]
    return ticks(False), ticks(True), (x0, x1), ax.get_ylim()


def sweep_spec(name, template):
    """Write WORK/NAME.yaml from a sweep template; returns (output directory, sweep file)."""
    spec = os.path.join(WORK, name + ".yaml")
    with open(spec, "w", encoding="utf-8") as fh:
        fh.write(template.format(scenario=os.path.join(REPO, "configs", "paper", "scenario.yaml"),
                                 sitl=os.path.join(REPO, "configs", "sitl", "2019.yaml")))
    return os.path.join(WORK, name), spec


def figures_module():
    """scripts/figures.py imported as a module."""
    spec = importlib.util.spec_from_file_location("figures", os.path.join(REPO, "scripts", "figures.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def drawn_figures(sweep_dir, scenario):
    """{name: matplotlib figure} of figures 4 and 6 as figures.py draws them for one scenario,
    with the first trace's time axis."""
    fm = figures_module()
    import dobibs  # noqa: PLC0415 - on the path once figures.py is imported
    sw = dobibs.load_sweep(sweep_dir)
    paths = sw.trace_paths(scenario, 0, 0)
    traces = {name: dobibs.load_trace(p) for name, p in paths.items()}
    plt = fm.dh.pyplot()
    figs = fm.Figures(plt, traces, os.path.join(WORK, "unused"), "test", 1.0)
    kept = {}
    figs.save = lambda fig, name: kept.__setitem__(name, fig)
    figs.fig4()
    figs.fig6(traces["DOB-IBS"])
    return kept, next(iter(traces.values()))["time"]


def span_labels(fig):
    return [p.get_label() for ax in fig.axes for p in ax.patches]


def run_all():
    for module in ("numpy", "h5py", "matplotlib"):  # a missing module is one failed check
        importlib.import_module(module)

    sweep, spec = sweep_spec("sweep", SWEEP_YAML)

    @check("a small sweep with traces runs (16 runs, 6 s each)")
    def _():
        r = run([BINARY, "sweep", spec, "-o", sweep, "-j", "2", "-q"])
        expect_exit(r, 0, "dobibs-sim sweep")
        assert os.path.isfile(os.path.join(sweep, "summary.h5")), "no summary.h5"
        traces = [os.path.join(sweep, "traces", "paper", f"g00{g}", c, "s000.h5")
                  for g in (0, 1) for c in ("bs", "dob_bs", "ibs", "dob_ibs")]
        missing = [t for t in traces if not os.path.isfile(t)]
        assert not missing, f"traces missing: {missing}"

    summary = os.path.join(sweep, "summary.h5")

    for name, words in (("table1.py", ["--paper", "--grid", "OUT_PREFIX"]),
                        ("figures.py", ["--seed", "--window-start", "OUT_DIR"]),
                        ("grid_plot.py", ["--key", "--component", "OUT_PREFIX"])):
        @check(f"{name} --help exits 0 and lists its options")
        def _(name=name, words=words):
            r = script(name, "--help")
            expect_exit(r, 0, f"{name} --help")
            for w in words:
                assert w in r[1], f"--help lacks {w!r}"

    out1 = os.path.join(WORK, "t1", "table1")

    @check("table1.py writes .md and .tex, prints the Markdown")
    def _():
        r = script("table1.py", sweep, "-o", out1)
        expect_exit(r, 0, "table1.py")
        with open(out1 + ".md", encoding="utf-8") as fh:
            md = fh.read()
        assert r[1] == md, "stdout differs from the .md file"
        no_temp_files(os.path.dirname(out1))

    @check("table1.py Markdown: one row per controller, numbers equal to summary.h5 (grid 0)")
    def _():
        with open(out1 + ".md", encoding="utf-8") as fh:
            check_table(fh.read(), aggregates(summary, 0), PAPER)

    @check("table1.py Markdown: paired differences against DOB-IBS (the default reference), as in summary.h5")
    def _():
        with open(out1 + ".md", encoding="utf-8") as fh:
            md = fh.read()
        agg = aggregates(summary, 0)
        ref = CONTROLLERS[-1]
        lines = re.findall(r"^- (\S+) − (\S+) = ([+-][0-9.]+) ± ([0-9.]+) m \(paired, (\d+) seeds, p = (\S+)\)$",
                           md, re.M)
        assert [x[0] for x in lines] == list(CONTROLLERS[:-1]) and all(x[1] == ref for x in lines), lines
        for c, _, mean, ci, n, p in lines:
            a = agg[c]
            assert close(mean, a["ref_diff_mean"]) and close(ci, a["ref_diff_ci95"]), (c, mean, ci)
            assert int(n) == a["ref_pairs"] and abs(float(p) - a["ref_diff_p"]) <= 0.05 * a["ref_diff_p"], (c, n, p)

    @check("table1.py LaTeX: booktabs tabular with one row per controller")
    def _():
        with open(out1 + ".tex", encoding="utf-8") as fh:
            tex = fh.read()
        for s in ("\\begin{tabular}", "\\toprule", "\\midrule", "\\bottomrule", "\\end{tabular}"):
            assert s in tex, f".tex lacks {s}"
        rows = [ln for ln in tex.splitlines() if ln.split(" & ")[0] in CONTROLLERS]
        assert len(rows) == 4, f"{len(rows)} controller rows in the .tex, expected 4"
        agg = aggregates(summary, 0)
        m = re.search(r"\$([0-9.]+) \\pm ([0-9.]+)\$", rows[3])
        assert m and close(m.group(1), agg["DOB-IBS"]["rmse_mean"]), f"DOB-IBS row {rows[3]!r}"

    @check("table1.py --grid 1 --paper: values of grid point 1, ratios to the given values")
    def _():
        paper = {"BS": 0.2, "DOB-BS": 0.1, "IBS": 0.05, "DOB-IBS": 0.04}
        out = os.path.join(WORK, "t1", "grid1")
        r = script("table1.py", sweep, "-o", out, "--grid", "1",
                   "--paper", ",".join(f"{k}={v}" for k, v in paper.items()))
        expect_exit(r, 0, "table1.py --grid 1")
        check_table(r[1], aggregates(summary, 1), paper)
        assert "wind.sigma" in r[1], "the grid point is not named in the table caption"

    figs = os.path.join(WORK, "figs")

    @check("figures.py writes figures 3-8 as PNG and PDF")
    def _():
        r = script("figures.py", sweep, "-o", figs)
        expect_exit(r, 0, "figures.py")
        for f in FIGURES:
            check_png(os.path.join(figs, f + ".png"))
            check_pdf(os.path.join(figs, f + ".pdf"))
        no_temp_files(figs)

    @check("figures.py --grid 1 --window-start 4 --seed 0 works")
    def _():
        out = os.path.join(WORK, "figs_g1")
        r = script("figures.py", sweep, "-o", out, "--grid", "1", "--window-start", "4")
        expect_exit(r, 0, "figures.py --grid 1")
        for f in FIGURES:
            check_png(os.path.join(out, f + ".png"))

    @check("figures.py: a run from t = 0 is drawn from 0, Fig. 6 names the paper's drag c (w - v)")
    def _():
        kept, t = drawn_figures(sweep, "paper")
        for name in ("fig4_error_norm", "fig6_dobibs_disturbance_estimate"):
            x0 = kept[name].axes[0].get_xlim()[0]
            assert t[0] == 0 and x0 == 0, f"{name}: x from {x0}, trace from {t[0]}"
            assert "before switch-on" not in span_labels(kept[name]), f"{name}: take-off shaded"
        title = kept["fig6_dobibs_disturbance_estimate"]._suptitle.get_text()
        assert r"$c\,(w - v)$, c = 0.03 N s/m" in title, title

    takeoff, takeoff_spec = sweep_spec("takeoff", TAKEOFF_YAML)

    @check("figures.py: the take-off (t < 0) is shown and shaded, Fig. 6 names the run's drag")
    def _():
        r = run([BINARY, "sweep", takeoff_spec, "-o", takeoff, "-j", "2", "-q"])
        expect_exit(r, 0, "dobibs-sim sweep (take-off)")
        r = script("figures.py", takeoff, "--scenario", "takeoff", "-o", os.path.join(WORK, "figs_tk"))
        expect_exit(r, 0, "figures.py --scenario takeoff")
        for f in FIGURES:
            check_png(os.path.join(WORK, "figs_tk", f + ".png"))
        kept, t = drawn_figures(takeoff, "takeoff")
        assert abs(t[0] + 2.0) < 1e-9, f"the take-off trace starts at {t[0]}, expected -2"
        for name in ("fig4_error_norm", "fig6_dobibs_disturbance_estimate"):
            x0 = kept[name].axes[0].get_xlim()[0]
            assert x0 == t[0], f"{name}: x from {x0}, the trace from {t[0]}"
            assert "before switch-on" in span_labels(kept[name]), f"{name}: {span_labels(kept[name])}"
        title = kept["fig6_dobibs_disturbance_estimate"]._suptitle.get_text()
        assert r"$k\,\Vert w - v\Vert\,(w - v)$, k = 0.01" in title and "c\\," not in title, title
        kept, _ = drawn_figures(takeoff, "aero")
        title = kept["fig6_dobibs_disturbance_estimate"]._suptitle.get_text()
        assert "$d_f$ = parasitic drag + rotor drag (frame N)" in title, title

    @check("check_trace.py: a take-off trace may start at -hover_duration, no earlier; others at 0")
    def _():
        import h5py  # noqa: PLC0415
        tk = os.path.join(takeoff, "traces", "takeoff", "g000", "dob_ibs", "s000.h5")
        r = script("check_trace.py", tk)
        expect_exit(r, 0, "check_trace.py on the take-off trace")
        for src, shift, name in ((tk, -0.5, "takeoff_early.h5"),
                                 (os.path.join(sweep, "traces", "paper", "g000", "bs", "s000.h5"), -0.5,
                                  "paper_negative.h5")):
            bad = os.path.join(WORK, name)
            shutil.copy(src, bad)
            with h5py.File(bad, "r+") as f:
                f["time"][0] = f["time"][0] + shift
            r = script("check_trace.py", bad)
            expect_exit(r, 1, f"check_trace.py on {name}")
            assert "/time starts at" in r[2], r[2]

    grid_out = os.path.join(WORK, "grid", "sigma")

    @check("grid_plot.py --key wind.sigma writes PNG and PDF (norm and --component 1)")
    def _():
        r = script("grid_plot.py", sweep, "--key", "wind.sigma", "-o", grid_out)
        expect_exit(r, 0, "grid_plot.py")
        check_png(grid_out + ".png")
        check_pdf(grid_out + ".pdf")
        r = script("grid_plot.py", sweep, "--key", "wind.sigma", "--component", "1",
                   "-o", grid_out + "_y")
        expect_exit(r, 0, "grid_plot.py --component 1")
        check_png(grid_out + "_y.png")
        check_pdf(grid_out + "_y.pdf")
        no_temp_files(os.path.dirname(grid_out))

    kdf, kdf_spec = sweep_spec("kdf", KDF_YAML)

    @check("grid_plot.py --log-x: a label on every decade, minor ticks, y fitted to the data")
    def _():
        r = run([BINARY, "sweep", kdf_spec, "-o", kdf, "-j", "2", "-q"])
        expect_exit(r, 0, "dobibs-sim sweep (k_df grid)")
        r = script("grid_plot.py", kdf, "--key", "controller.gains.k_df", "--log-x", "-o", grid_out + "_log")
        expect_exit(r, 0, "grid_plot.py --log-x")
        check_png(grid_out + "_log.png")
        gp = grid_plot_module()
        # Five values over two decades: labels 0.1, 1, 10 and nothing else; unlabelled minor ticks.
        fig, _ = gp.figure(gp.parse_args([kdf, "--key", "controller.gains.k_df", "--log-x"]))
        major, minor, (x0, x1), (y0, y1) = axis_ticks(fig)
        assert fig.axes[0].get_xscale() == "log"
        assert [t for t, _ in major] == ["0.1", "1", "10"], major
        assert len(minor) >= 16 and not any(t for t, _ in minor), minor
        assert 0.05 < x0 < 0.1 and 10 < x1 < 20, (x0, x1)
        lo, hi = band_range(os.path.join(kdf, "summary.h5"))
        assert y0 <= max(lo, 0) and hi <= y1 <= hi + 0.1 * (hi - max(lo, 0)), (y0, y1, lo, hi)
        assert y0 > 0 or lo <= 0, f"y axis starts at {y0} although every band is above {lo}"
        # Less than two decades in view (‖σ‖ = 5, 10): the 2 and 5 minor ticks are labelled too.
        fig, _ = gp.figure(gp.parse_args([sweep, "--key", "wind.sigma", "--log-x"]))
        major, minor, _, _ = axis_ticks(fig)
        assert sorted(t for t, _ in major + minor if t) == ["10", "5"], (major, minor)
        # Linear axis: the y range fits the data too (it does not start at 0 unless the data does).
        fig, _ = gp.figure(gp.parse_args([kdf, "--key", "controller.gains.k_df"]))
        _, _, _, (y0, _) = axis_ticks(fig)
        assert fig.axes[0].get_xscale() == "linear" and (y0 > 0 or lo <= 0), y0

    missing = os.path.join(WORK, "no-such-dir")
    empty = os.path.join(WORK, "empty")
    os.makedirs(empty, exist_ok=True)
    bad = [
        ("table1.py: missing directory", "table1.py", [missing]),
        ("figures.py: missing directory", "figures.py", [missing]),
        ("grid_plot.py: missing directory", "grid_plot.py", [missing, "--key", "wind.sigma"]),
        ("table1.py: directory without summary.h5", "table1.py", [empty]),
        ("figures.py: directory without summary.h5", "figures.py", [empty]),
        ("table1.py: unknown grid point", "table1.py", [sweep, "--grid", "7", "-o", out1 + "_x"]),
        ("table1.py: unknown scenario", "table1.py", [sweep, "--scenario", "nope"]),
        ("table1.py: malformed --paper", "table1.py", [sweep, "--paper", "BS"]),
        ("figures.py: seed without traces", "figures.py", [sweep, "--seed", "1", "-o", figs]),
        ("grid_plot.py: key not in the grid", "grid_plot.py", [sweep, "--key", "wind.mean"]),
        ("grid_plot.py: component out of range", "grid_plot.py",
         [sweep, "--key", "wind.sigma", "--component", "3"]),
        ("grid_plot.py: no --key", "grid_plot.py", [sweep]),
    ]
    for name, prog, args in bad:
        @check(f"bad input exits 2 with a message: {name}")
        def _(prog=prog, args=args):
            r = script(prog, *args)
            expect_exit(r, 2, f"{prog} {' '.join(args)}")
            assert "error" in r[2], f"stderr has no error message: {r[2]!r}"

    @check("a failed call leaves no partial output")
    def _():
        assert not os.path.exists(out1 + "_x.md"), "table1.py wrote output despite the error"


def main():
    global BINARY, REPO, WORK
    if len(sys.argv) != 3:
        print("usage: test_scripts.py DOBIBS_SIM_BINARY REPO_ROOT", file=sys.stderr)
        return 2
    BINARY, REPO = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    if not (os.path.isfile(BINARY) and os.access(BINARY, os.X_OK)):
        print(f"{BINARY}: not an executable", file=sys.stderr)
        return 2
    if not os.path.isfile(os.path.join(REPO, "scripts", "table1.py")):
        print(f"{REPO}: no scripts/table1.py", file=sys.stderr)
        return 2
    WORK = tempfile.mkdtemp(prefix="dobibs-scripts-")
    t0 = time.monotonic()
    try:
        try:
            run_all()
        except ImportError as e:
            RESULTS.append(("import numpy, h5py and matplotlib", False, f"{e} (run with /usr/bin/python3)"))
            print(f"FAIL import numpy, h5py and matplotlib\n     {e}")
    finally:
        shutil.rmtree(WORK, ignore_errors=True)
    failed = sum(1 for _, ok, _ in RESULTS if not ok)
    print(f"# {time.monotonic() - t0:.1f} s")
    print(f"{len(RESULTS) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
