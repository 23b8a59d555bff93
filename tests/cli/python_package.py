#!/usr/bin/python3
"""Tests of the dobibs Python package (python/dobibs) on real outputs of dobibs-sim.

usage: python_package.py DOBIBS_SIM_BINARY REPO_ROOT

Runs one short `run` and one small sweep with the given binary, then checks that
dobibs.load_trace and dobibs.load_sweep return the names, units, shapes and values that h5py and
the csv module read directly from the same files (docs/hdf5-layout.md), that runs.csv,
summary.csv and summary.h5 agree, that bad input raises InputError naming the file, that the
states written for eval-controller reproduce the run's thrust command, and that the package
installs with pip from the checkout without network access (--no-build-isolation --no-deps).
"""

import csv
import os
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np

sys.dont_write_bytecode = True
RESULTS = []


def check(name):
    def wrap(fn):
        try:
            fn()
            RESULTS.append((name, True))
            print(f"ok   {name}")
        except Exception as e:  # noqa: BLE001 - every failure is one failed check
            RESULTS.append((name, False))
            print(f"FAIL {name}\n     {type(e).__name__}: {e}")
        return fn
    return wrap


def run(cmd, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300, **kw)
    assert p.returncode == 0, f"{' '.join(cmd)}: exit {p.returncode}\n{p.stderr}"
    return p


SWEEP = """\
name: pkg
controllers: [bs, dob_ibs]
scenarios:
  - {{name: paper, file: {scenario}, set: {{duration: 4, metrics.window_start: 2}}}}
seeds: 3
grid:
  controller.gains.k_df: [0.5, 2]
traces: {{first: 1}}
"""


def main():
    if len(sys.argv) != 3:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    binary, repo = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    sys.path.insert(0, os.path.join(repo, "python"))
    import dobibs  # noqa: PLC0415

    work = tempfile.mkdtemp(prefix="dobibs-pkg-")
    try:
        trace_path = os.path.join(work, "run.h5")
        run([binary, "run", os.path.join(repo, "configs", "paper", "dob_ibs.yaml"), "-o", trace_path,
             "--seed", "5", "--set", "duration=3", "--set", "metrics.window_start=1", "-q"])
        sweep_dir = os.path.join(work, "sweep")
        spec = os.path.join(work, "sweep.yaml")
        with open(spec, "w", encoding="utf-8") as fh:
            fh.write(SWEEP.format(scenario=os.path.join(repo, "configs", "paper", "scenario.yaml")))
        run([binary, "sweep", spec, "-o", sweep_dir, "-j", "2", "-q"])
        checks(dobibs, binary, repo, work, trace_path, sweep_dir)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    failed = sum(1 for _, ok in RESULTS if not ok)
    print(f"{len(RESULTS) - failed} passed, {failed} failed")
    return 1 if failed else 0


def checks(dobibs, binary, repo, work, trace_path, sweep_dir):
    tr = dobibs.load_trace(trace_path)

    @check("load_trace: every dataset of the file, with its units and description")
    def _():
        with h5py.File(trace_path, "r") as f:
            names = []
            f.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
            assert sorted(tr) == sorted(names), (sorted(tr), sorted(names))
            for n in names:
                assert tr.units[n] == f[n].attrs["units"], n
                assert tr.description[n] and tr.description[n] == f[n].attrs["description"], n
                assert np.array_equal(tr[n], f[n][()], equal_nan=True), n
        assert tr.units["state/position"] == "m" and tr.units["command/torque"] == "N m"
        assert tr.units["controller/delta1"] == "m s" and tr.units["time"] == "s"

    @check("load_trace: shapes (N), (N, 3), (N, 4) and values of a 3 s run at 100 Hz output")
    def _():
        n = len(tr.time)
        assert n > 100, n
        assert tr.time[0] == 0.0 and abs(tr.time[-1] - 3.0) < 1e-9, (tr.time[0], tr.time[-1])
        assert np.all(np.diff(tr.time) >= 0)
        assert tr["state/position"].shape == (n, 3) and tr["state/quaternion"].shape == (n, 4)
        assert tr["actuators/rotor_thrust"].shape == (n, 4) and tr["command/thrust"].shape == (n,)
        norms = np.linalg.norm(tr["state/quaternion"], axis=1)
        assert np.max(np.abs(norms - 1)) < 1e-3, np.max(np.abs(norms - 1))

    @check("load_trace: seed, controller, status, metrics and the resolved config")
    def _():
        assert tr.seed == 5 and tr.controller == "DOB-IBS" and tr.status == "ok", (tr.seed, tr.controller)
        assert tr.config_value("duration") == 3 and tr.config_value("vehicle.mass") == 1.6
        assert tr.config_value("controller.model.mass") is not None
        assert tr.config_value("no.such.key", "absent") == "absent"
        assert dobibs.config_number(tr.config_yaml, "vehicle", "mass") == 1.6
        with h5py.File(trace_path, "r") as f:
            assert tr.metrics["rmse"] == f.attrs["rmse"] and tr.metrics["rmse"] > 0
            assert list(tr.controller_state_names) == list(f["controller"].attrs["controller_state_names"])
        assert tr.controller_state_names == ["delta1_x", "delta1_y", "delta1_z", "z_x", "z_y", "z_z", "u"]
        assert "config_yaml" in tr.attrs and "DOB-IBS" in repr(tr)

    @check("load_trace(datasets=...) reads only those; a missing one is an InputError naming it")
    def _():
        small = dobibs.load_trace(trace_path, ["time", "state/position"])
        assert sorted(small) == ["state/position", "time"]
        try:
            dobibs.load_trace(trace_path, ["time", "state/nope"])
        except dobibs.InputError as e:
            assert "/state/nope" in str(e) and trace_path in str(e), e
        else:
            raise AssertionError("no InputError")

    @check("bad files: not HDF5, wrong format, missing directory -> InputError naming the path")
    def _():
        junk = os.path.join(work, "junk.h5")
        with open(junk, "w") as fh:
            fh.write("not hdf5")
        for bad, fn in ((junk, dobibs.load_trace), (os.path.join(sweep_dir, "summary.h5"), dobibs.load_trace),
                        (os.path.join(work, "nope"), dobibs.load_sweep), (work, dobibs.load_sweep)):
            try:
                fn(bad)
            except dobibs.InputError as e:
                assert os.path.basename(bad) in str(e) or bad in str(e), e
            else:
                raise AssertionError(f"{fn.__name__}({bad}) raised nothing")

    @check("state_rows -> eval-controller reproduces the run's thrust state u at those samples")
    def _():
        states = os.path.join(work, "states.csv")
        times = [0.5, 1.0, 2.5]
        tr.write_states_csv(states, times)
        with open(states, newline="") as fh:
            rows = list(csv.DictReader(fh))
        assert len(rows) == 3 and list(rows[0])[:4] == ["t", "p_x", "p_y", "p_z"]
        out = os.path.join(work, "eval.csv")
        run([binary, "eval-controller", states, "-c", os.path.join(repo, "configs", "paper", "dob_ibs.yaml"),
             "-o", out])
        with open(out, newline="") as fh:
            ev = list(csv.DictReader(fh))
        for t, r, e in zip(times, rows, ev):
            i = tr.index_at(t)
            assert tr.time[i] <= t and float(r["t"]) == tr.time[i]
            # eval-controller's u is the controller state u it was given (logged, eq. (7)).
            assert abs(float(e["u"]) - tr["controller/u"][i]) < 1e-9, (e["u"], tr["controller/u"][i])
            assert e["status"] == "ok", e["status"]

    sw = dobibs.load_sweep(sweep_dir)

    @check("load_sweep: 12 runs, 4 aggregates, names and units from summary.h5")
    def _():
        assert len(sw.runs) == 2 * 2 * 3 and len(sw.aggregates) == 2 * 2, (len(sw.runs), len(sw.aggregates))
        assert sw.controllers() == ["BS", "DOB-IBS"] and sw.scenarios() == ["paper"]
        assert sw.grid_points("paper") == {0: "controller.gains.k_df=0.5", 1: "controller.gains.k_df=2"}
        assert sw.runs.units["rmse"] == "m" and sw.aggregates.units["rmse_ci95"] == "m"
        assert sw.runs["seed"].dtype in (np.uint64, np.int64) and sw.runs["grid"].dtype == np.int64
        assert sw.name == "pkg" and "code_version" in sw.attrs

    @check("runs.csv and summary.csv agree with summary.h5 column by column")
    def _():
        for csv_t, h5_t in ((sw.read_runs_csv(), sw.runs), (sw.read_summary_csv(), sw.aggregates)):
            assert sorted(csv_t.names()) == sorted(h5_t.names())
            for c in h5_t.names():
                a, b = csv_t[c], h5_t[c]
                if a.dtype == object:
                    assert list(a) == list(b), c
                else:
                    assert a.dtype == b.dtype and np.allclose(a, b, rtol=1e-15, atol=0, equal_nan=True), c
            assert csv_t.units == h5_t.units

    @check("aggregates are the mean, std and 95% CI of the runs' RMSE over seeds")
    def _():
        p = 0.975  # Student t quantile for 2 degrees of freedom, in closed form: 4.30265...
        t975 = (2 * p - 1) * np.sqrt(2 / (4 * p * (1 - p)))
        for a in sw.aggregates:
            rm = sw.runs.where(scenario=a["scenario"], grid=a["grid"], controller=a["controller"])["rmse"]
            assert len(rm) == a["n"] == 3
            assert abs(rm.mean() - a["rmse_mean"]) < 1e-12
            assert abs(rm.std(ddof=1) - a["rmse_std"]) < 1e-12
            ci = t975 * rm.std(ddof=1) / np.sqrt(len(rm))
            # The sweep's Student t quantile is exact (to ~1e-15 relative), as is the closed form.
            assert abs(ci - a["rmse_ci95"]) <= 1e-12 * ci, (ci, a["rmse_ci95"])

    @check("paired differences agree with scipy.stats.ttest_rel (against DOB-IBS and grid point 0)")
    def _():
        from scipy import stats  # noqa: PLC0415
        runs = sw.runs

        def rmse(controller, grid):
            r = runs.where(controller=controller, grid=grid)
            return r["rmse"][np.argsort(r["seed_index"])]

        def agree(a, x, y, prefix):
            d = x - y
            res = stats.ttest_rel(x, y)
            ci = stats.t.ppf(0.975, len(d) - 1) * d.std(ddof=1) / np.sqrt(len(d))
            assert a[prefix + "_pairs"] == len(d) == 3, a[prefix + "_pairs"]
            assert abs(a[prefix + "_diff_mean"] - d.mean()) < 1e-15, (a[prefix + "_diff_mean"], d.mean())
            # scipy's t.ppf is good to ~1e-10 relative; its p-value to ~1e-12.
            assert abs(a[prefix + "_diff_ci95"] - ci) <= 1e-8 * ci + 1e-300, (a[prefix + "_diff_ci95"], ci)
            if not d.any():  # identical pairs (BS has no k_df): scipy gives nan, the sweep p = 1
                assert a[prefix + "_diff_p"] == 1.0 and a[prefix + "_diff_ci95"] == 0.0
                return
            assert abs(a[prefix + "_diff_p"] - res.pvalue) <= 1e-9 * res.pvalue, (a[prefix + "_diff_p"], res.pvalue)

        assert sw.attrs["paired_reference"] == "DOB-IBS" and sw.attrs["grid_reference"] == "controller.gains.k_df=0.5"
        for a in sw.aggregates:
            if a["controller"] == "BS":
                agree(a, rmse("BS", a["grid"]), rmse("DOB-IBS", a["grid"]), "ref")
            else:
                assert a["ref_pairs"] == 0 and np.isnan(a["ref_diff_mean"])
            if a["grid"] == 1:
                agree(a, rmse(a["controller"], 1), rmse(a["controller"], 0), "grid")
            else:
                assert a["grid_pairs"] == 0 and np.isnan(a["grid_diff_p"])
        with open(os.path.join(sweep_dir, "summary.md"), encoding="utf-8") as fh:
            md = fh.read()
        assert "## Paired differences against DOB-IBS" in md and "| BS − DOB-IBS |" in md, md

    @check("Sweep.trace: the kept trace of a run matches its runs row (seed, rmse)")
    def _():
        t = sw.trace("DOB-IBS", seed_index=0, grid=1)
        r = sw.runs.where(controller="DOB-IBS", grid=1, seed_index=0)[0]
        assert t.seed == r["seed"] and t.metrics["rmse"] == r["rmse"], (t.seed, r["seed"])
        assert t.config_value("controller.gains.k_df") == 2
        try:
            sw.trace("DOB-IBS", seed_index=2)
        except dobibs.InputError as e:
            assert "seed index 2" in str(e)
        else:
            raise AssertionError("no InputError for a trace the sweep did not keep")

    @check("Table: where, rows, to_pandas (skipped check when pandas is missing)")
    def _():
        t = sw.aggregates.where(controller="BS")
        assert len(t) == 2 and all(r["controller"] == "BS" for r in t)
        assert t[0]["grid"] == 0 and t[1]["grid"] == 1
        try:
            import pandas  # noqa: F401,PLC0415
        except ImportError:
            try:
                t.to_pandas()
            except dobibs.InputError as e:
                assert "pandas" in str(e)
            else:
                raise AssertionError("to_pandas without pandas raised nothing")
        else:
            df = t.to_pandas()
            assert list(df["rmse_mean"]) == list(t["rmse_mean"]) and df.attrs["units"]["rmse_mean"] == "m"

    @check("the CSV fallback: a sweep directory without summary.h5 reads runs.csv and summary.csv")
    def _():
        copy = os.path.join(work, "csv-only")
        os.makedirs(copy)
        for n in ("runs.csv", "summary.csv"):
            shutil.copy(os.path.join(sweep_dir, n), copy)
        s2 = dobibs.load_sweep(copy)
        assert list(s2.runs["rmse"]) == list(sw.runs["rmse"]) and s2.controllers() == sw.controllers()

    @check("pip installs the package from the checkout offline (--no-build-isolation --no-deps)")
    def _():
        target = os.path.join(work, "site")
        src = os.path.join(work, "src")
        shutil.copytree(os.path.join(repo, "python"), src)  # pip builds in place; keep the checkout clean
        p = subprocess.run([sys.executable, "-m", "pip", "install", "--no-build-isolation", "--no-deps",
                            "--no-index", "--quiet", "--target", target, src],
                           capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stderr[-2000:]
        assert os.path.isfile(os.path.join(target, "dobibs", "trace.py"))
        code = ("import dobibs, sys; t = dobibs.load_trace(sys.argv[1]); "
                "assert dobibs.__file__.startswith(sys.argv[2]); print(t.units['state/velocity'])")
        q = subprocess.run([sys.executable, "-c", code, trace_path, target], capture_output=True, text=True,
                           cwd=work, env={**os.environ, "PYTHONPATH": target}, timeout=60)
        assert q.returncode == 0 and q.stdout.strip() == "m/s", q.stderr


if __name__ == "__main__":
    sys.exit(main())
