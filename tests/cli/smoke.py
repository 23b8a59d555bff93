#!/usr/bin/python3
"""Smoke tests of the dobibs-sim command line, run as a user would run it.

usage: smoke.py DOBIBS_SIM_BINARY REPO_ROOT

Needs numpy and h5py (Debian's python3-numpy, python3-h5py) and h5dump (hdf5-tools).
Every command runs in a fresh temporary directory (so relative output paths cannot touch the
repository); prints one line per check and a final line "N passed, M failed"; exits 1 if any
check failed.
"""

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

TIMEOUT_S = 300
BINARY = REPO = WORK = None
RESULTS = []  # (name, ok, detail)


def sim(*args, cwd=None, timeout=TIMEOUT_S):
    """Run dobibs-sim; returns (exit code, stdout, stderr); exit code None on timeout."""
    try:
        p = subprocess.run([BINARY, *args], cwd=cwd or WORK, capture_output=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, "", f"timed out after {timeout} s"
    return p.returncode, p.stdout.decode("utf-8", "replace"), p.stderr.decode("utf-8", "replace")


def check(name):
    """Decorator: a check passes unless it raises; AssertionError text is the failure detail."""

    def wrap(fn):
        t0 = time.monotonic()
        try:
            fn()
            ok, detail = True, ""
        except AssertionError as e:
            ok, detail = False, str(e)
        except Exception as e:  # noqa: BLE001 - any crash of a check is a failure, not an abort
            ok, detail = False, f"{type(e).__name__}: {e}"
        ms = (time.monotonic() - t0) * 1e3
        RESULTS.append((name, ok, detail))
        print(f"{'ok  ' if ok else 'FAIL'} {name} ({ms:.0f} ms)" + ("" if ok else f"\n     {detail}"))
        return fn

    return wrap


def expect_exit(code, out, err, want, what):
    assert code == want, f"{what}: exit code {code}, expected {want}; stderr: {err.strip()[:500]!r}"


def no_crash_text(out, err):
    for s in ("terminate called", "Aborted", "internal error", "Segmentation fault"):
        assert s not in out and s not in err, f"output contains {s!r}: {err.strip()[:300]!r}"


def paper_yaml():
    files = sorted(os.path.join(REPO, "configs", "paper", f)
                   for f in os.listdir(os.path.join(REPO, "configs", "paper")) if f.endswith(".yaml"))
    scenarios, sweeps = [], []
    for f in files:
        with open(f, encoding="utf-8") as fh:
            text = fh.read()
        # A sweep file (e.g. table1.yaml) has a top-level `controllers:` key; it is not a scenario.
        (sweeps if re.search(r"^controllers\s*:", text, re.M) else scenarios).append(f)
    return scenarios, sweeps


def attr_str(v):
    if isinstance(v, bytes):
        return v.decode("utf-8")
    if hasattr(v, "item"):
        v = v.item()
        if isinstance(v, bytes):
            return v.decode("utf-8")
    return str(v)


def run_all():
    import numpy as np  # noqa: PLC0415 - imported here so a missing module is one failed check
    import h5py  # noqa: PLC0415

    bs_yaml = os.path.join(REPO, "configs", "paper", "bs.yaml")
    bs_h5 = os.path.join(WORK, "bs.h5")
    seeded_h5 = os.path.join(WORK, "bs_seed5.h5")

    @check("--version prints the name and exits 0")
    def _():
        code, out, err = sim("--version")
        expect_exit(code, out, err, 0, "--version")
        assert "dobibs-sim" in out, f"stdout {out!r} lacks 'dobibs-sim'"
        assert re.search(r"\d+\.\d+\.\d+", out), f"no version number in {out!r}"

    @check("--help lists the subcommands")
    def _():
        code, out, err = sim("--help")
        expect_exit(code, out, err, 0, "--help")
        for s in ("run", "validate", "dump-config", "Exit codes"):
            assert s in out, f"--help lacks {s!r}"

    @check("run --help lists its options")
    def _():
        code, out, err = sim("run", "--help")
        expect_exit(code, out, err, 0, "run --help")
        for s in ("--output", "--seed", "--set", "--no-trace"):
            assert s in out, f"run --help lacks {s!r}"

    def controller_table(text):
        """[(name, column of its description)] under the "Controllers (...):" heading, or []."""
        m = re.search(r"^Controllers \(.*\):\n((?:  \S.*\n?)+)", text, re.M)
        rows = m.group(1).splitlines() if m else []
        return [(r.split()[0], len(r) - len(r[2 + len(r.split()[0]):].lstrip())) for r in rows]

    @check("--help lists the controllers, aligned, where one is chosen (run, sweep, eval-controller)")
    def _():
        tables = {}
        for cmd in ([], ["run"], ["sweep"], ["eval-controller"]):
            code, out, err = sim(*cmd, "--help")
            expect_exit(code, out, err, 0, " ".join(cmd + ["--help"]))
            tables[" ".join(cmd) or "dobibs-sim"] = rows = controller_table(out)
            names = [n for n, _ in rows]
            assert {"bs", "dob_bs", "ibs", "dob_ibs", "se3", "px4"} <= set(names), (cmd, names)
            assert len({col for _, col in rows}) == 1, f"{cmd}: descriptions not aligned: {rows}"
        first = list(tables.values())[0]
        assert all(t == first for t in tables.values()), tables

    @check("--help of validate, dump-config, merge, verify: exit codes, no controller table")
    def _():
        for cmd in ("validate", "dump-config", "merge", "verify"):
            code, out, err = sim(cmd, "--help")
            expect_exit(code, out, err, 0, f"{cmd} --help")
            assert "Exit codes: 0 ok" in out and "Controllers (" not in out, f"{cmd} --help: {out!r}"
        assert "error system: bs, dob_bs, ibs, dob_ibs." in out, f"verify --help: {out!r}"

    scenarios, sweeps = paper_yaml()

    @check(f"configs/paper holds scenarios ({len(scenarios)}) and sweep files ({len(sweeps)})")
    def _():
        assert len(scenarios) >= 9, f"only {len(scenarios)} scenario files in configs/paper"

    for f in scenarios:
        rel = os.path.relpath(f, REPO)

        @check(f"validate {rel}")
        def _(f=f):
            code, out, err = sim("validate", f)
            expect_exit(code, out, err, 0, "validate")
            assert ": ok (" in out, f"stdout {out!r} lacks ': ok ('"
            assert err == "", f"stderr not empty: {err!r}"

    dumped = os.path.join(WORK, "bs_dump.yaml")

    @check("dump-config configs/paper/bs.yaml loads back, and dumps the same again")
    def _():
        code, out, err = sim("dump-config", bs_yaml)
        expect_exit(code, out, err, 0, "dump-config")
        assert re.search(r'^name: "?paper-bs"?$', out, re.M), "dump lacks the name paper-bs"
        for s in ("type: bs", "k_df:", "window_end:", "initial_thrust:"):
            assert s in out, f"dump lacks {s!r}"
        with open(dumped, "w", encoding="utf-8") as fh:
            fh.write(out)
        code2, out2, err2 = sim("validate", dumped)
        expect_exit(code2, out2, err2, 0, "validate of the dump")
        code3, out3, err3 = sim("dump-config", dumped)
        expect_exit(code3, out3, err3, 0, "dump-config of the dump")
        assert out3 == out, "dump-config of the dump differs from the dump"

    @check("dump-config without a file (the bundled scenario) loads back")
    def _():
        code, out, err = sim("dump-config")
        expect_exit(code, out, err, 0, "dump-config")
        p = os.path.join(WORK, "bundled.yaml")
        with open(p, "w", encoding="utf-8") as fh:
            fh.write(out)
        code2, out2, err2 = sim("validate", p)
        expect_exit(code2, out2, err2, 0, "validate of the bundled dump")

    @check("run bs.yaml --set duration=3 --set metrics.window_start=1 -o bs.h5 exits 0")
    def _():
        code, out, err = sim("run", bs_yaml, "--set", "duration=3", "--set", "metrics.window_start=1",
                             "-o", bs_h5)
        expect_exit(code, out, err, 0, "run")
        no_crash_text(out, err)
        assert os.path.isfile(bs_h5), f"{bs_h5} was not written"
        assert "status       ok" in out, f"no 'status ok' line in {out!r}"
        leftovers = [f for f in os.listdir(WORK) if ".tmp." in f]
        assert not leftovers, f"temporary files left behind: {leftovers}"

    @check("the trace: /time 0..3 s at 100 Hz, /state/position (301, 3), seed, config_yaml, status")
    def _():
        assert os.path.isfile(bs_h5), "no trace (the run failed)"
        with h5py.File(bs_h5, "r") as f:
            t = np.asarray(f["time"])
            assert t.shape == (301,), f"/time shape {t.shape}, expected (301,)"
            assert t[0] == 0.0, f"/time starts at {t[0]}"
            assert abs(t[-1] - 3.0) < 1e-9, f"/time ends at {t[-1]!r}"
            assert np.allclose(np.diff(t), 0.01, rtol=0, atol=1e-9), "/time is not sampled at 100 Hz"
            pos = np.asarray(f["state/position"])
            assert pos.shape == (301, 3), f"/state/position shape {pos.shape}"
            assert np.all(np.isfinite(pos)), "non-finite positions"
            assert np.allclose(pos[0], [0.5, 0.5, -1.0]), f"first position {pos[0]}"
            a = f.attrs
            for k in ("seed", "config_yaml", "status"):
                assert k in a, f"root attribute {k!r} missing"
            assert int(a["seed"]) == 1, f"seed {a['seed']!r}, expected 1 (bs.yaml's)"
            assert attr_str(a["status"]) == "ok", f"status {a['status']!r}"
            cfg = attr_str(a["config_yaml"])
            assert re.search(r'^name: "?paper-bs"?$', cfg, re.M), "config_yaml lacks the name"
            for s in ("duration: 3\n", "window_start: 1\n", "type: bs\n"):
                assert s in cfg, f"config_yaml lacks {s!r}"
            assert attr_str(a["controller"]) == "BS", f"controller {a['controller']!r}"
        # The recorded config reproduces the run: it must validate.
        p = os.path.join(WORK, "recorded.yaml")
        with open(p, "w", encoding="utf-8") as fh:
            fh.write(cfg)
        code, out, err = sim("validate", p)
        expect_exit(code, out, err, 0, "validate of config_yaml")

    @check("h5dump -H reads the trace")
    def _():
        assert os.path.isfile(bs_h5), "no trace (the run failed)"
        h5dump = shutil.which("h5dump")
        assert h5dump, "h5dump not found (install hdf5-tools)"
        p = subprocess.run([h5dump, "-H", bs_h5], capture_output=True, timeout=60)
        assert p.returncode == 0, f"h5dump -H exit {p.returncode}: {p.stderr.decode()[:300]!r}"
        head = p.stdout.decode("utf-8", "replace")
        for s in ('DATASET "time"', 'GROUP "state"', 'DATASET "position"', 'ATTRIBUTE "seed"'):
            assert s in head, f"h5dump -H output lacks {s!r}"

    @check("run --seed 5 records seed 5 (and the noise changes)")
    def _():
        code, out, err = sim("run", bs_yaml, "--set", "duration=3", "--set", "metrics.window_start=1",
                             "--seed", "5", "-o", seeded_h5, "-q")
        expect_exit(code, out, err, 0, "run --seed 5")
        assert out == "", f"-q printed {out!r}"
        with h5py.File(seeded_h5, "r") as f:
            assert int(f.attrs["seed"]) == 5, f"seed {f.attrs['seed']!r}, expected 5"
            assert "seed: 5" in attr_str(f.attrs["config_yaml"]), "config_yaml does not record seed 5"
            p5 = np.asarray(f["state/position"])
        if os.path.isfile(bs_h5):
            with h5py.File(bs_h5, "r") as f:
                p1 = np.asarray(f["state/position"])
            assert p1.shape == p5.shape, "seed changed the sample count"
            assert not np.array_equal(p1, p5), "seeds 1 and 5 gave identical trajectories"

    @check("run with a bad --set (unknown key) exits 2 and writes nothing")
    def _():
        target = os.path.join(WORK, "never", "x.h5")
        code, out, err = sim("run", bs_yaml, "--set", "vehicle.colour=red", "-o", target)
        expect_exit(code, out, err, 2, "run --set vehicle.colour=red")
        assert "unknown key 'vehicle.colour'" in err, f"stderr {err!r}"
        no_crash_text(out, err)
        assert not os.path.exists(os.path.dirname(target)), "the output directory was created"

    @check("validate with a bad --set value exits 2 naming the key")
    def _():
        code, out, err = sim("validate", bs_yaml, "--set", "controller.gains.k1=0")
        expect_exit(code, out, err, 2, "validate --set controller.gains.k1=0")
        assert "controller.gains.k1: expected a positive number, got '0'" in err, f"stderr {err!r}"
        assert out == "", f"stdout not empty: {out!r}"

    @check("a malformed --set (no '=') exits 2")
    def _():
        code, out, err = sim("validate", bs_yaml, "--set", "duration")
        expect_exit(code, out, err, 2, "validate --set duration")
        assert "expected key.path=value" in err, f"stderr {err!r}"

    @check("an unknown subcommand exits 2")
    def _():
        code, out, err = sim("fly", bs_yaml)
        expect_exit(code, out, err, 2, "fly")
        no_crash_text(out, err)

    @check("no subcommand exits 2")
    def _():
        code, out, err = sim()
        expect_exit(code, out, err, 2, "(none)")

    @check("validate without a file exits 2")
    def _():
        code, out, err = sim("validate")
        expect_exit(code, out, err, 2, "validate")
        no_crash_text(out, err)

    @check("validate of a missing file exits 2 naming it")
    def _():
        code, out, err = sim("validate", os.path.join(WORK, "absent.yaml"))
        expect_exit(code, out, err, 2, "validate absent.yaml")
        assert "absent.yaml" in err and "no such file" in err, f"stderr {err!r}"

    for f in sweeps:
        rel = os.path.relpath(f, REPO)

        @check(f"validate and dump-config accept the sweep file {rel}")
        def _(f=f):
            code, out, err = sim("validate", f)
            expect_exit(code, out, err, 0, "validate of a sweep file")
            assert "sweep" in out and "runs" in out, f"stdout {out!r}"
            code, out, err = sim("dump-config", f)
            expect_exit(code, out, err, 0, "dump-config of a sweep file")
            assert out.count("--- # scenario") >= 4, "one resolved document per configuration"
            no_crash_text(out, err)


def main():
    global BINARY, REPO, WORK
    if len(sys.argv) != 3:
        print("usage: smoke.py DOBIBS_SIM_BINARY REPO_ROOT", file=sys.stderr)
        return 2
    BINARY, REPO = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    if not (os.path.isfile(BINARY) and os.access(BINARY, os.X_OK)):
        print(f"{BINARY}: not an executable", file=sys.stderr)
        return 2
    if not os.path.isdir(os.path.join(REPO, "configs", "paper")):
        print(f"{REPO}: no configs/paper", file=sys.stderr)
        return 2
    WORK = tempfile.mkdtemp(prefix="dobibs-smoke-")
    t0 = time.monotonic()
    try:
        try:
            run_all()
        except ImportError as e:
            RESULTS.append(("import numpy and h5py", False, str(e)))
            print(f"FAIL import numpy and h5py\n     {e}")
    finally:
        shutil.rmtree(WORK, ignore_errors=True)
    failed = sum(1 for _, ok, _ in RESULTS if not ok)
    print(f"# {time.monotonic() - t0:.1f} s")
    print(f"{len(RESULTS) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
