#!/usr/bin/python3
"""Tests of the simulator in process (dobibs.run and friends, the extension module dobibs._core).

usage: python_core.py DOBIBS_SIM_BINARY REPO_ROOT

- dobibs.run returns the Trace that dobibs.load_trace reads from the file `dobibs-sim run`
  writes for the same config and seed: every dataset bit for bit, every attribute equal (same
  value and type), for the six laws in sampled and continuous mode and the SITL replica;
- configs as a path, a YAML string and a dict; --set as a dict or a list; out= writes the file;
- validate / dump_config / verify / eval_controller agree with the command line;
- a Python controller flies the sampled loop and the SITL replica: step() sees the state and
  reference of its tick, its command and log channels are what the trace holds; failures
  (exceptions, wrong shapes, unwritten channels, continuous mode, sitl.code) are errors with
  the traceback and leave no file behind.
"""

import os
import shutil
import subprocess
import sys
import tempfile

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


def run(cmd, ok=(0,)):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert p.returncode in ok, f"{' '.join(cmd)}: exit {p.returncode}\n{p.stderr}"
    return p


def same_trace(a, b):
    """Every dataset bit for bit, units, descriptions and attributes equal (with their types)."""
    assert sorted(a) == sorted(b), f"datasets differ: {sorted(set(a) ^ set(b))}"
    for k in a:
        x, y = a[k], b[k]
        assert x.dtype == y.dtype and x.shape == y.shape, f"/{k}: {x.dtype}{x.shape} vs {y.dtype}{y.shape}"
        assert x.tobytes() == y.tobytes(), f"/{k}: values differ (max |diff| {np.nanmax(np.abs(x - y))})"
        assert a.units[k] == b.units[k] and a.description[k] == b.description[k], f"/{k}: attributes"
    assert sorted(a.attrs) == sorted(b.attrs), f"attributes differ: {sorted(set(a.attrs) ^ set(b.attrs))}"
    for k in a.attrs:
        x, y = a.attrs[k], b.attrs[k]
        if isinstance(x, np.ndarray):
            assert isinstance(y, np.ndarray) and x.tobytes() == y.tobytes(), f"@{k}: {x} vs {y}"
        else:
            assert type(x) is type(y), f"@{k}: {type(x).__name__} vs {type(y).__name__}"
            assert x == y or (x != x and y != y), f"@{k}: {x!r} vs {y!r}"
    assert a.controller_state_names == b.controller_state_names


def pd_law(dobibs):
    class PD(dobibs.Controller):
        """Position PD with a geometric attitude PD (test law)."""
        name = "PD (Python)"
        log_channels = [("e_p", 3, "m", "position error p - p_d in N"),
                        ("u_cmd", 1, "N", "collective")]

        def __init__(self, m=1.6, g=9.81, kp=6.5, kd=4.0, kr=4.0, kw=0.6):
            super().__init__()
            self.m, self.g, self.kp, self.kd, self.kr, self.kw = m, g, kp, kd, kr, kw
            self.calls = []

        def reset(self):
            self.calls = []

        def step(self, t, state, ref, dt):
            self.calls.append((t, dt, state.position.copy(), ref.position.copy()))
            e = state.position - ref.position
            ev = state.velocity - ref.velocity
            f = self.m * (ref.acceleration - self.kp * e - self.kd * ev - np.array([0, 0, self.g]))
            R = state.R  # noqa: N806
            u = -f @ R[:, 2]
            b3 = -f / np.linalg.norm(f)
            b2 = np.cross(b3, [1.0, 0.0, 0.0])
            b2 /= np.linalg.norm(b2)
            Rd = np.column_stack([np.cross(b2, b3), b2, b3])  # noqa: N806
            E = 0.5 * (Rd.T @ R - R.T @ Rd)  # noqa: N806
            e_r = np.array([E[2, 1], E[0, 2], E[1, 0]])
            self.log["e_p"] = e
            self.log["u_cmd"] = u
            return u, -self.kr * e_r - self.kw * state.omega
    return PD


def main():
    if len(sys.argv) != 3:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    binary, repo = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    sys.path.insert(0, os.path.join(repo, "python"))
    import dobibs  # noqa: PLC0415
    work = tempfile.mkdtemp(prefix="dobibs-core-")
    try:
        checks(dobibs, binary, repo, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    failed = sum(1 for _, ok in RESULTS if not ok)
    print(f"{len(RESULTS) - failed}/{len(RESULTS)} checks passed")
    return 1 if failed else 0


def checks(dobibs, binary, repo, work):
    paper = os.path.join(repo, "configs", "paper")

    def cli_trace(config, name, seed, sets):
        path = os.path.join(work, name + ".h5")
        cmd = [binary, "run", "-o", path, "--seed", str(seed), "-q"]
        cmd += [config] if config else []
        for s in sets:
            cmd += ["--set", s]
        run(cmd, ok=(0, 3))
        return path, dobibs.load_trace(path)

    cases = [(os.path.join(paper, f"{law}.yaml"), law, ["duration=6", "metrics.window_start=1"]) for law in
             ("bs", "dob_bs", "ibs", "dob_ibs")]
    cases += [(os.path.join(paper, f"{law}_continuous.yaml"), law + "_cont", ["duration=4", "metrics.window_start=1"])
              for law in ("dob_ibs", "bs")]
    cases += [(os.path.join(repo, "configs", "baselines", "se3_rotorpy.yaml"), "se3", ["duration=6", "metrics.window_start=1"]),
              (os.path.join(repo, "configs", "baselines", "px4_v1_5_gains.yaml"), "px4", ["duration=6", "metrics.window_start=1"]),
              (os.path.join(repo, "configs", "sitl", "2019.yaml"), "sitl2019", ["duration=6", "metrics.window_start=1"]),
              (None, "bundled", ["duration=3", "metrics.window_start=1", "wind.mean=[1, 2, 0]"])]
    for config, name, sets in cases:
        @check(f"dobibs.run == dobibs-sim run bit for bit: {name}")
        def _(config=config, name=name, sets=sets):
            path, file_tr = cli_trace(config, name, 7, sets)
            mem = dobibs.run(config, seed=7, set=sets + [f"output.path={path}"])
            assert mem.path == "<memory>" and len(mem.time) > 100
            same_trace(mem, file_tr)

    @check("dobibs.run == dobibs-sim run bit for bit: the 60-s paper scenario, DOB-IBS")
    def _():
        path, file_tr = cli_trace(os.path.join(paper, "dob_ibs.yaml"), "paper60", 3, [])
        mem = dobibs.run(os.path.join(paper, "dob_ibs.yaml"), seed=3, set={"output.path": path})
        assert mem.time[-1] == 60.0 and mem.status == "ok"
        same_trace(mem, file_tr)

    @check("config as YAML string and dict, set as dict; out= writes the same file")
    def _():
        path, file_tr = cli_trace(os.path.join(paper, "ibs.yaml"), "ibs_dict", 2, ["duration=3", "metrics.window_start=1"])
        text = dobibs.dump_config(os.path.join(paper, "ibs.yaml"),
                                  set=["duration=3", "metrics.window_start=1", f"output.path={path}"])
        from_text = dobibs.run(text, seed=2)
        same_trace(from_text, file_tr)
        tree = file_tr.config()  # the resolved scenario as a dict
        same_trace(dobibs.run(tree, seed=2), file_tr)
        out = os.path.join(work, "out.h5")
        mem = dobibs.run(tree, seed=2, out=out)
        assert mem.path == out
        same_trace(dobibs.load_trace(out), mem)

    @check("validate, dump_config agree with the command line; bad input is ConfigError")
    def _():
        cfg = os.path.join(paper, "dob_ibs.yaml")
        p = run([binary, "dump-config", cfg, "--set", "duration=5", "--set", "metrics.window_start=1"])
        assert dobibs.dump_config(cfg, set={"duration": 5, "metrics.window_start": 1}) == p.stdout
        v = dobibs.validate(cfg)
        assert v["controller"] == "DOB-IBS" and v["duration"] == 60.0 and v["mode"] == "sampled"
        for bad, words in (({"duration": -1}, ["duration"]), ({"controler.type": "bs"}, ["controler"])):
            try:
                dobibs.validate(cfg, set=bad)
            except dobibs.ConfigError as e:
                assert all(w in str(e) for w in words), str(e)
            else:
                raise AssertionError(f"{bad}: no error")
        try:
            dobibs.run("base: " + os.path.join(paper, "scenario.yaml") + "\nvehicle: {mass: -1}\n")
        except dobibs.ConfigError as e:
            assert "<string>" in str(e) and "mass" in str(e), str(e)
        else:
            raise AssertionError("negative mass accepted")
        assert isinstance(dobibs.ConfigError("x"), ValueError)

    @check("verify: the theorem check, as dobibs-sim verify")
    def _():
        r = dobibs.verify(duration=2)
        p = run([binary, "verify", "--duration", "2"], ok=(0, 3))
        assert r["passed"] == (p.returncode == 0) and r["passed"]
        assert len(r["reports"]) == 4 and r["table"] in p.stdout
        assert all(x["max_rel_residual"] < 1e-6 for x in r["reports"])

    @check("eval_controller: the law at a trace's states reproduces its thrust command")
    def _():
        cfg = os.path.join(paper, "dob_ibs.yaml")
        tr = dobibs.run(cfg, seed=1, set={"duration": 3, "metrics.window_start": 0.5})
        times = [0.5, 1.0, 2.5]
        out = dobibs.eval_controller(tr.state_rows(times), cfg, set={"duration": 3, "metrics.window_start": 0.5})
        assert list(out["status"]) == ["ok"] * 3
        idx = [tr.index_at(t) for t in times]
        assert np.allclose(out["thrust"], tr["command/thrust"][idx], rtol=1e-12, atol=1e-12), \
            (out["thrust"], tr["command/thrust"][idx])
        assert "d_hat_x" in out.dtype.names

    @check("dobibs.sweep: the CLI's engine in process, the same runs.csv and summary.csv")
    def _():
        spec = os.path.join(work, "sw.yaml")
        with open(spec, "w", encoding="utf-8") as fh:
            fh.write(f"""name: pysweep
controllers: [bs, dob_ibs]
scenarios:
  - {{name: paper, file: {os.path.join(paper, "scenario.yaml")}, set: {{duration: 3, metrics.window_start: 1}}}}
seeds: 3
grid:
  controller.gains.k_df: [0.5, 2]
""")
        cli_dir, py_dir = os.path.join(work, "sw_cli"), os.path.join(work, "sw_py")
        run([binary, "sweep", spec, "-o", cli_dir, "-j", "2", "-q"])
        sw = dobibs.sweep(spec, jobs=2, out=py_dir)
        for f in ("runs.csv", "summary.csv"):
            with open(os.path.join(cli_dir, f), encoding="utf-8") as a, \
                    open(os.path.join(py_dir, f), encoding="utf-8") as b:
                assert a.read() == b.read(), f
        runs = sw.runs.to_records()
        assert len(runs) == 12 and set(runs["controller"]) == {"BS", "DOB-IBS"}, runs.dtype.names
        agg = sw.aggregates.to_records()
        assert len(agg) == 4 and "ref_diff_mean" in agg.dtype.names, agg.dtype.names

    PD = pd_law(dobibs)

    @check("a Python PD flies the figure-8 (sampled loop): inputs, command and log are the trace's")
    def _():
        law = PD()
        sets = {"duration": 10, "metrics.window_start": 0.5, "output.rate": 100, "controller.rate": 100}
        cfg = os.path.join(paper, "dob_ibs.yaml")
        tr = dobibs.run(cfg, seed=4, set=sets, controller=law)
        assert tr.status == "ok", tr.attrs["reason"]
        assert tr.controller == "PD (Python)" and tr.attrs["controller_ticks"] == len(law.calls)
        assert 0.0 < tr.metrics["rmse"] < 0.5, tr.metrics
        assert tr.units["controller/e_p"] == "m" and tr["controller/e_p"].shape == (len(tr.time), 3)
        # The tick at sample i saw the reference at t_i; its command and log are held there.
        ts = np.array([c[0] for c in law.calls])
        assert np.all(np.array([c[1] for c in law.calls]) == 0.01)
        for i in (10, 500, 999):
            k = int(np.flatnonzero(np.abs(ts - tr.time[i]) < 1e-9)[0])
            assert np.array_equal(law.calls[k][3], tr["reference/position"][i])
            assert np.array_equal(tr["controller/e_p"][i], law.calls[k][2] - law.calls[k][3])
            assert tr["controller/u_cmd"][i] == tr["command/thrust"][i]

    @check("a Python PD flies the SITL replica (sitl.code.enabled: false)")
    def _():
        law = PD(g=9.81)
        cfg = os.path.join(repo, "configs", "sitl", "2019.yaml")
        try:
            dobibs.run(cfg, set={"duration": 4, "metrics.window_start": 0.5}, controller=law)
        except dobibs.ConfigError as e:
            assert "sitl.code.enabled" in str(e), str(e)
        else:
            raise AssertionError("sitl.code on accepted a Python law")
        tr = dobibs.run(cfg, set={"duration": 8, "metrics.window_start": 0.5, "sitl.code.enabled": False}, controller=law)
        assert tr.status == "ok", tr.attrs["reason"]
        assert len(law.calls) > 100 and tr.metrics["rmse"] < 1.0, tr.metrics
        dts = np.array([c[1] for c in law.calls[1:]])
        assert np.all(dts > 0), dts.min()

    @check("a failing Python law: the traceback in ControllerError, nothing written")
    def _():
        class Boom(PD):
            def step(self, t, state, ref, dt):
                if t > 1.0:
                    raise ZeroDivisionError("boom at the tick")
                return super().step(t, state, ref, dt)
        out = os.path.join(work, "boom.h5")
        try:
            dobibs.run(os.path.join(paper, "dob_ibs.yaml"), set={"duration": 3, "metrics.window_start": 0.5}, controller=Boom(),
                       out=out)
        except dobibs.ControllerError as e:
            msg = str(e)
            assert "Traceback" in msg and "ZeroDivisionError: boom at the tick" in msg, msg
            assert "in step" in msg and "python_core.py" in msg, msg
        else:
            raise AssertionError("no ControllerError")
        assert not os.path.exists(out) and not [f for f in os.listdir(work) if "boom" in f]

    @check("bad Python laws: wrong return, unwritten or mis-sized channel, bad declaration, mode")
    def _():
        cfg = os.path.join(paper, "dob_ibs.yaml")

        class NoTuple(PD):
            def step(self, t, state, ref, dt):
                return 3.0

        class Short(PD):
            def step(self, t, state, ref, dt):
                return 15.0, [0.0, 0.0]

        class NoLog(PD):
            def step(self, t, state, ref, dt):
                out = super().step(t, state, ref, dt)
                del self.log["u_cmd"]
                return out

        class WrongSize(PD):
            def step(self, t, state, ref, dt):
                out = super().step(t, state, ref, dt)
                self.log["e_p"] = [1.0, 2.0]
                return out

        for cls, words in ((NoTuple, ["(collective, torques)"]), (Short, ["torques", "3"]),
                           (NoLog, ["u_cmd"]), (WrongSize, ["e_p", "3"])):
            try:
                dobibs.run(cfg, set={"duration": 1, "metrics.window_start": 0.5}, controller=cls())
            except dobibs.ControllerError as e:
                assert all(w in str(e) for w in words), str(e)
            else:
                raise AssertionError(f"{cls.__name__}: no ControllerError")

        class Dup(PD):
            log_channels = [("a", 1), ("a", 3)]
        for law, key in ((Dup(), "a"), (PD(), "controller.mode")):
            try:
                s = {"duration": 1, "metrics.window_start": 0.5} if key == "a" else {"duration": 1, "metrics.window_start": 0.5, "controller.mode": "continuous"}
                dobibs.run(cfg, set=s, controller=law)
            except dobibs.ConfigError as e:
                assert key in str(e), str(e)
            else:
                raise AssertionError(f"{key}: accepted")
        try:
            dobibs.run(cfg, controller=object())
        except TypeError:
            pass
        else:
            raise AssertionError("a non-Controller accepted")

    @check("a law's failure status is the built-in one: a PD that commands no thrust hits the ground")
    def _():
        class Off(PD):
            def step(self, t, state, ref, dt):
                super().step(t, state, ref, dt)
                return 0.0, (0.0, 0.0, 0.0)
        tr = dobibs.run(os.path.join(paper, "dob_ibs.yaml"), set={"duration": 10, "metrics.window_start": 0.5}, controller=Off())
        assert tr.status in ("ground", "diverged", "tilt_limit"), tr.status

    @check("a Python PD flies the figure-8 in a sweep beside DOB-IBS: each run is dobibs.run's "
           "with a fresh instance, paired differences, resume, merge; a failing law is a record")
    def _():
        import warnings  # noqa: PLC0415

        class Broken(PD):
            name = "Broken PD"

            def step(self, t, state, ref, dt):
                if t > 1.0:
                    raise ZeroDivisionError("broken on purpose")
                return super().step(t, state, ref, dt)

        made = []

        def counted():
            made.append(1)
            return PD()

        scen = os.path.join(paper, "scenario.yaml")
        sets = {"duration": 6, "metrics.window_start": 2}
        spec = {"name": "pylaws", "controllers": ["dob_ibs", "py_pd", "broken"],
                "laws": {"py_pd": {"type": "python", "label": "PD (Python)"},
                         "broken": {"type": "python"}},
                "scenarios": [{"name": "paper", "file": scen, "set": sets}],
                "seeds": 3, "traces": {"first": 1}}
        out = os.path.join(work, "pylaws")
        cwd = os.getcwd()
        os.chdir(work)  # the dict spec is kept in the current directory
        try:
            with warnings.catch_warnings(record=True) as w:
                warnings.simplefilter("always")
                sw = dobibs.sweep(spec, jobs=2, out=out, laws={"py_pd": counted, "broken": Broken})
            assert len(made) == 1 + 3, f"one probe and one instance per run, got {len(made)}"
            msgs = [str(x.message) for x in w if issubclass(x.category, RuntimeWarning)]
            assert len(msgs) == 1 and "ZeroDivisionError: broken on purpose" in msgs[0] and \
                "Traceback" in msgs[0], msgs
            runs = sw.runs.to_records()
            assert list(runs["controller"][:3]) == ["DOB-IBS", "PD (Python)", "broken"], runs["controller"]
            for r in runs:
                if r["controller"] == "broken":
                    assert r["status"] == "controller_error", r
                    assert "step() raised ZeroDivisionError: broken on purpose (" in r["reason"] and \
                        "python_core.py:" in r["reason"], r["reason"]
                    continue
                assert r["status"] == "ok", r
                law = PD() if r["controller"] == "PD (Python)" else None
                one = dobibs.run(scen, seed=int(r["seed"]), set=sets, controller=law)
                assert one.metrics["rmse"] == r["rmse"], (r["id"], one.metrics["rmse"], r["rmse"])
            agg = sw.aggregates.to_records()
            pd_row = agg[agg["controller"] == "PD (Python)"][0]
            diffs = runs["rmse"][runs["controller"] == "PD (Python)"] - runs["rmse"][runs["controller"] == "DOB-IBS"]
            assert pd_row["ref_pairs"] == 3 and abs(pd_row["ref_diff_mean"] - diffs.mean()) < 1e-12, pd_row
            tr = dobibs.load_trace(os.path.join(out, "traces", "paper", "g000", "py_pd", "s000.h5"))
            assert tr.attrs["controller"] == "PD (Python)" and tr["controller/e_p"].shape[1] == 3
            # Resumed by the same spec: nothing runs again.
            made.clear()
            dobibs.sweep(spec, jobs=2, out=out, laws={"py_pd": counted, "broken": Broken})
            assert len(made) == 1, f"a resume made {len(made) - 1} laws"
            # The command line merges it, and refuses to fly it.
            merged = os.path.join(work, "pylaws_merged")
            run([binary, "merge", out, "-o", merged])
            with open(os.path.join(out, "runs.csv"), encoding="utf-8") as a, \
                    open(os.path.join(merged, "runs.csv"), encoding="utf-8") as b:
                assert a.read() == b.read()
            kept = [f for f in os.listdir(work) if f.startswith(".dobibs-sweep-") and f.endswith(".yaml")]
            assert len(kept) == 1, kept
            p = run([binary, "sweep", os.path.join(work, kept[0]), "-o", os.path.join(work, "cli_py")],
                    ok=(2,))
            assert "laws.py_pd: a Python law (type: python) is flown from Python" in p.stderr, p.stderr
            assert not os.path.exists(os.path.join(work, "cli_py"))
            # Bad laws= arguments.
            for bad, words in (({"py_pd": PD()}, "expected a dobibs.Controller subclass"),
                               ({"py_pd": dict}, "not a dobibs.Controller instance")):
                try:
                    dobibs.sweep(spec, out=os.path.join(work, "bad_laws"), laws=bad)
                except TypeError as e:
                    assert words in str(e), str(e)
                else:
                    raise AssertionError(f"{bad}: accepted")
            try:
                dobibs.sweep(spec, out=os.path.join(work, "no_laws"))
            except dobibs.ConfigError as e:
                assert "laws.broken: a Python law" in str(e) or "laws.py_pd: a Python law" in str(e), str(e)
            else:
                raise AssertionError("a sweep without its Python laws ran")
        finally:
            os.chdir(cwd)

    @check("a Python law in a sweep of the SITL replica (sitl.code.enabled: false) equals its "
           "dobibs.run; with the authors' code enabled the sweep is refused before any run")
    def _():
        cfg = os.path.join(repo, "configs", "sitl", "2019.yaml")
        sets = {"duration": 4, "metrics.window_start": 1, "sitl.code.enabled": False}
        spec = {"name": "pysitl", "controllers": ["py_pd"], "laws": {"py_pd": {"type": "python"}},
                "scenarios": [{"name": "sitl", "file": cfg, "set": sets}], "seeds": 2}
        cwd = os.getcwd()
        os.chdir(work)
        try:
            runs = dobibs.sweep(spec, jobs=2, out=os.path.join(work, "pysitl"),
                                laws={"py_pd": PD}).runs.to_records()
            for r in runs:
                one = dobibs.run(cfg, seed=int(r["seed"]), set=sets, controller=PD())
                assert r["status"] == "ok" and one.metrics["rmse"] == r["rmse"], (r, one.metrics)
            spec["scenarios"][0]["set"] = dict(sets, **{"sitl.code.enabled": True})
            try:
                dobibs.sweep(spec, out=os.path.join(work, "pysitl_code"), laws={"py_pd": PD})
            except dobibs.ConfigError as e:
                assert "laws.py_pd: the authors' code wraps only their own law" in str(e), str(e)
            else:
                raise AssertionError("a Python law flew with sitl.code.enabled")
            assert not os.path.exists(os.path.join(work, "pysitl_code"))
        finally:
            os.chdir(cwd)

    @check("Ctrl-C (SIGINT) stops a long dobibs.run, a Python law's run and dobibs.sweep within "
           "1.5 s: KeyboardInterrupt, then Python's own handler is back and the next call runs")
    def _():
        spec = os.path.join(work, "long_sweep.yaml")
        with open(spec, "w", encoding="utf-8") as fh:
            fh.write(f"""name: long
controllers: [dob_ibs]
scenarios:
  - {{name: paper, file: {os.path.join(paper, "scenario.yaml")}}}
seeds: 2000
traces: none
""")
        child = os.path.join(work, "interrupt_child.py")
        with open(child, "w", encoding="utf-8") as fh:
            fh.write(f"""import sys, time
sys.dont_write_bytecode = True
sys.path[:0] = [{os.path.join(repo, "python")!r}, {os.path.dirname(os.path.abspath(__file__))!r}]
import dobibs
from python_core import pd_law
long = {{"duration": 3000, "limits.max_work": 1e12}}
calls = [("run", lambda: dobibs.run(None, set=long)),
         ("python_law", lambda: dobibs.run(None, set=long, controller=pd_law(dobibs)())),
         ("sweep", lambda: dobibs.sweep({spec!r}, jobs=1, out={os.path.join(work, "long_out")!r}))]
for name, call in calls:
    print("go", name, flush=True)
    t0 = time.monotonic()
    try:
        call()
        print("finished", name, flush=True)
    except KeyboardInterrupt:
        print("stopped", name, round(time.monotonic() - t0, 3), flush=True)
print("after", dobibs.run(None, set={{"duration": 1, "metrics.window_start": 0.5}}).status, flush=True)
print("go sleep", flush=True)
try:
    time.sleep(30)
    print("finished sleep", flush=True)
except KeyboardInterrupt:
    print("stopped sleep", flush=True)
""")
        p = subprocess.Popen([sys.executable, child], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
        lines, sent = [], {}
        import time as _time  # noqa: PLC0415
        for line in p.stdout:
            lines.append(line.split())
            if lines[-1][0] == "go":
                _time.sleep(1.0)
                sent[lines[-1][1]] = _time.monotonic()
                p.send_signal(subprocess.signal.SIGINT)
            elif lines[-1][0] == "stopped":
                lines[-1].append(_time.monotonic() - sent[lines[-1][1]])
        err = p.stderr.read()
        assert p.wait(60) == 0, err
        stopped = {w[1]: w for w in lines if w[0] == "stopped"}
        for name in ("run", "python_law", "sweep", "sleep"):
            assert name in stopped, (name, lines, err)
        for name in ("run", "python_law", "sweep"):
            assert stopped[name][3] < 1.5, (name, "stopped", stopped[name][3], "s after the signal")
        assert ["after", "ok"] in lines, lines
        journal = os.path.join(work, "long_out", "journal")
        assert os.path.isdir(journal) and os.listdir(journal), "the interrupted sweep kept no records"


if __name__ == "__main__":
    sys.exit(main())
