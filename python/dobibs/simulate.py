"""The simulator in process: dobibs.run, validate, dump_config, verify, eval_controller.

These call the same C++ code as `dobibs-sim` (the extension module dobibs._core, built by the
project's CMake into this package). A config is a path to a YAML file, a YAML document (str),
a dict (the same keys as a file), or None (the bundled paper scenario); `set` holds the same
dotted overrides as `--set`, as a dict {"duration": 10} or a list ["duration=10"].
"""

import csv
import io
import json
import os
import shutil
import tempfile

from ._common import InputError
from .controller import ControllerError  # noqa: F401 - re-exported by the package


def _core():
    try:
        from . import _core as core  # noqa: PLC0415
    except ImportError as e:
        raise ImportError(
            f"{e}: the extension module dobibs._core is not built. Build it with the project's "
            "CMake (scripts/setup.sh, or cmake --build build --target dobibs_python: it is written "
            "into python/dobibs/), then use PYTHONPATH=python or pip install python/. Use "
            "/usr/bin/python3 (the interpreter the module is built for).") from e
    return core


def _yaml_value(v):
    """A Python value as the YAML text of an override (JSON is YAML)."""
    if isinstance(v, str):
        return v
    if isinstance(v, bool):
        return "true" if v else "false"
    if hasattr(v, "tolist"):
        v = v.tolist()
    return json.dumps(v)


def _overrides(set_):
    if set_ is None:
        return []
    if isinstance(set_, dict):
        return [f"{k}={_yaml_value(v)}" for k, v in set_.items()]
    if isinstance(set_, str):
        return [set_]
    out = list(set_)
    for o in out:
        if not isinstance(o, str) or "=" not in o:
            raise TypeError(f"set: expected 'key.path=value' strings or a dict, got {o!r}")
    return out


def _source(config):
    """(kind, value) of a config argument for the core."""
    if config is None:
        return "bundled", ""
    if isinstance(config, dict):
        return "text", json.dumps(config, allow_nan=True).replace("NaN", ".nan") \
            .replace("-Infinity", "-.inf").replace("Infinity", ".inf")
    if isinstance(config, os.PathLike):
        return "path", os.fspath(config)
    if isinstance(config, str):
        # A document has a newline or a key; a file name has neither.
        if "\n" in config or (":" in config and not os.path.exists(config)):
            return "text", config
        return "path", config
    raise TypeError(f"config: expected a path, a YAML string, a dict or None, got "
                    f"{type(config).__name__}")


def run(config=None, *, seed=None, set=None, controller=None, out=None):  # noqa: A002 - as --set
    """Run one scenario in process; returns the Trace (the object dobibs.load_trace returns).

    The trace is built in memory and equals, array for array and attribute for attribute, the
    file `dobibs-sim run CONFIG --seed SEED --set ...` writes (its config_yaml names out= if
    given). `controller` a dobibs.Controller instance flies in place of controller.type (which
    is then only a label). `out` also writes the HDF5 trace there (atomically).

    Raises dobibs.ConfigError for bad input (naming the key), dobibs.ControllerError when the
    Python controller fails (with its traceback). A run that diverges or crashes into the
    ground is not an error: its trace has status != "ok".
    """
    from .controller import Controller  # noqa: PLC0415
    from .trace import Trace  # noqa: PLC0415
    if controller is not None and not isinstance(controller, Controller):
        raise TypeError(f"controller: expected a dobibs.Controller instance, got "
                        f"{type(controller).__name__}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise TypeError(f"seed: expected a non-negative integer, got {seed!r}")
    kind, value = _source(config)
    d = _core().run(kind, value, _overrides(set), seed, controller, "" if out is None else
                    os.fspath(out))
    return Trace.from_memory(d, path=os.fspath(out) if out is not None else "<memory>")


def validate(config=None, *, set=None):  # noqa: A002
    """Check a scenario; returns {name, controller, controller_type, mode, sitl, duration, seed}
    or raises dobibs.ConfigError with the file, line, key and what was expected."""
    return _core().validate(*_source(config), _overrides(set))


def dump_config(config=None, *, set=None):  # noqa: A002
    """The fully resolved scenario as YAML (every key, defaults included), as `dump-config`."""
    return _core().dump_config(*_source(config), _overrides(set))


def verify(config=None, *, set=None, duration=None):  # noqa: A002
    """Theorem 1 checked numerically, as `dobibs-sim verify`: returns {passed, reports (one dict
    per variant), table (markdown)}."""
    return _core().verify(*_source(config), _overrides(set), duration)


_STATE_COLUMNS = (["t"] + [f"p_{a}" for a in "xyz"] + [f"v_{a}" for a in "xyz"]
                  + [f"q_{a}" for a in "wxyz"] + [f"omega_{a}" for a in "xyz"])


def _state_rows(states):
    """Rows (dicts) from: a list of dicts, a dict of columns, or a numpy record array."""
    if isinstance(states, dict):
        cols = list(states)
        n = {len(states[c]) for c in cols}
        if len(n) != 1:
            raise InputError("eval_controller: the columns of `states` have different lengths")
        return [{c: states[c][i] for c in cols} for i in range(n.pop())]
    if hasattr(states, "dtype") and states.dtype.names:
        return [{c: r[c] for c in states.dtype.names} for r in states]
    return [dict(r) for r in states]


def eval_controller(states, config=None, *, set=None):  # noqa: A002
    """Evaluate the configured law at given states, as `dobibs-sim eval-controller`.

    `states`: rows with the columns t, p_x..p_z, v_x..v_z, q_w..q_z, omega_x..omega_z and the
    law's state (e.g. Trace.state_rows(times)), as a list of dicts, a dict of columns or a
    numpy record array. Returns a numpy record array with the command-line tool's output
    columns (t, status, thrust, torque_x..z, the state update, the log channels, constants).
    """
    import numpy as np  # noqa: PLC0415
    rows = _state_rows(states)
    if not rows:
        raise InputError("eval_controller: no states given")
    cols = list(rows[0])
    work = tempfile.mkdtemp(prefix="dobibs-eval-")
    try:
        kind, value = _source(config)
        cfg = ""
        if kind != "bundled":
            cfg = os.path.join(work, "config.yaml")
            with open(cfg, "w", encoding="utf-8") as fh:
                fh.write(dump_config(config, set=set))
        inp, outp = os.path.join(work, "states.csv"), os.path.join(work, "out.csv")
        with open(inp, "w", encoding="utf-8") as fh:
            fh.write(",".join(cols) + "\n")
            for r in rows:
                fh.write(",".join(repr(float(r[c])) for c in cols) + "\n")
        _core().eval_controller(cfg, [] if cfg else _overrides(set), inp, outp)
        with open(outp, encoding="utf-8") as fh:
            table = list(csv.reader(io.StringIO(fh.read())))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    header, body = table[0], table[1:]
    dtype = [(c, "U32" if c == "status" else "f8") for c in header]
    return np.array([tuple(v if c == "status" else float(v) for c, v in zip(header, r))
                     for r in body], dtype=dtype)


def _kept_spec(text):
    """The file holding a sweep given as text: .dobibs-sweep-<sha256 prefix>.yaml in the current
    directory, written atomically when absent (the same text always names the same file)."""
    import hashlib  # noqa: PLC0415
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]
    path = os.path.join(os.getcwd(), f".dobibs-sweep-{digest}.yaml")
    try:
        with open(path, encoding="utf-8") as fh:
            if fh.read() == text:
                return path
    except FileNotFoundError:
        pass
    fd, tmp = tempfile.mkstemp(prefix=".dobibs-sweep-", suffix=".tmp", dir=os.getcwd())
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
    return path


def sweep(spec, *, jobs=0, out=None, set=None, laws=None):  # noqa: A002
    """Run a sweep in process on the command line's engine (`dobibs-sim sweep SPEC -o OUT -j
    JOBS`): threads in C++ with the GIL released, the same paired seeds, records, traces and
    summaries. Returns the dobibs.Sweep of the output directory: `.runs` (one row per run) and
    `.aggregates` (per scenario, grid point and controller, with the paired differences against
    the reference controller) as Tables (`to_records()` numpy record arrays, `to_pandas()`).

    spec: a sweep YAML file, or a YAML string / dict, kept as `.dobibs-sweep-<hash>.yaml` in the
    current directory (named by its content, so that its relative scenario paths resolve as they
    would from there, and the output directory, which names its spec file, can be resumed by the
    same spec and merged by `dobibs-sim merge`). out: the output directory (None: the spec's
    `output`); an existing one is resumed, as by the CLI.
    jobs: threads (0: all cores).

    laws: the sweep's Python laws, {name: law} for each `laws: {name: {type: python}}` entry of
    the spec, where law is a dobibs.Controller subclass (or any callable returning a fresh
    instance): every run of that law gets its own instance, so runs never share a law's state.
    A Python law's step() holds the GIL, so its runs take turns on one core while the built-in
    laws' runs go on in the other threads. A run whose law raises ends with status
    controller_error (its reason names the exception and the line); the first traceback is
    issued as a RuntimeWarning after the sweep.
    """
    laws = {} if laws is None else laws
    if not isinstance(laws, dict) or not all(isinstance(k, str) for k in laws):
        raise TypeError(f"laws: expected a dict {{name: Controller subclass}}, got {laws!r}")
    from .sweep import load_sweep  # noqa: PLC0415
    kind, value = _source(spec)
    if kind == "bundled":
        raise TypeError("sweep: give a sweep file, a YAML string or a dict")
    if kind == "text":
        value = _kept_spec(value)
    if out is None:
        import yaml  # noqa: PLC0415 - the spec's own output directory
        with open(value, encoding="utf-8") as fh:
            out = (yaml.safe_load(fh) or {}).get("output")
        if not out:
            raise InputError(f"sweep: {spec if kind == 'path' else 'the spec'} has no "
                             "`output`; give out=")
    _core().sweep(value, _overrides(set), int(jobs), os.fspath(out), laws)
    return load_sweep(out)
