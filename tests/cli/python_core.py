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


if __name__ == "__main__":
    sys.exit(main())
