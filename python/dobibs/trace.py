"""A run's HDF5 trace (`dobibs-trace`, docs/hdf5-layout.md) as named numpy arrays with units."""

import collections.abc

from ._common import InputError, MissingError, attr, attrs_dict, config_number, h5py_module, open_h5

TRACE_FORMAT = "dobibs-trace"
AXES = ("x", "y", "z")

# Metrics stored as root attributes of a trace, with their units (docs/hdf5-layout.md).
METRIC_UNITS = {"rmse": "m", "rmse_axis": "m", "max_error": "m", "thrust_rms": "N",
                "torque_rms": "N m", "saturation_fraction": "1", "metric_samples": "1"}


class Trace(collections.abc.Mapping):
    """One trace file: a mapping from dataset path (e.g. "state/position") to a numpy array.

    Attributes:
      path         the file
      attrs        the root attributes (status, seed, controller, metrics, solver statistics, ...)
      units        {dataset path: units string}, e.g. units["state/position"] == "m"
      description  {dataset path: one-line description naming the frame}
      controller_state_names  names of the controller's own state components, in order
    """

    def __init__(self, path, datasets=None):
        h5py = h5py_module()
        self.path = str(path)
        with open_h5(self.path, TRACE_FORMAT) as f:
            self.attrs = attrs_dict(f)
            names = []
            f.visititems(lambda name, obj: names.append(name) if isinstance(obj, h5py.Dataset) else None)
            wanted = names if datasets is None else [str(d).lstrip("/") for d in datasets]
            if "time" not in wanted:
                wanted = ["time"] + wanted  # every dataset is indexed by it
            missing = [d for d in wanted if d not in names]
            if missing:
                raise MissingError(f"{self.path}: no dataset(s) {', '.join('/' + d for d in missing)}")
            self._data = {}
            for d in wanted:
                try:
                    self._data[d] = f[d][()]
                except (OSError, TypeError, ValueError) as e:
                    raise InputError(f"{self.path}: dataset /{d} cannot be read ({e})") from e
            self.units = {d: attr(f[d], "units", "") for d in wanted}
            self.description = {d: attr(f[d], "description", "") for d in wanted}
            ctrl = f["controller"] if "controller" in f else None
            self.controller_state_names = list(attr(ctrl, "controller_state_names", [])) if ctrl else []
        self._check_layout()

    def _check_layout(self):
        """/time: a 1-D, finite, strictly increasing axis; every other dataset one row per sample."""
        import numpy as np  # noqa: PLC0415
        t = np.asarray(self._data["time"])
        if t.ndim != 1 or t.dtype.kind not in "fiu":
            raise InputError(f"{self.path}: dataset /time: expected a 1-D array of sample times, "
                             f"got shape {t.shape} of {t.dtype}")
        if len(t) == 0:
            raise InputError(f"{self.path}: the trace has no samples")
        if not np.all(np.isfinite(t)):
            raise InputError(f"{self.path}: dataset /time: sample {int(np.argmin(np.isfinite(t)))} "
                             "is not finite")
        bad = np.nonzero(np.diff(t) <= 0)[0]
        if len(bad):
            k = int(bad[0]) + 1
            raise InputError(f"{self.path}: dataset /time: not strictly increasing: sample {k} is at "
                             f"{t[k]!r} s, after {t[k - 1]!r} s")
        for d, v in self._data.items():
            shape = getattr(v, "shape", ())
            if d != "time" and (len(shape) == 0 or shape[0] != len(t)):
                raise InputError(f"{self.path}: dataset /{d}: expected one row per sample of /time "
                                 f"({len(t)}), got shape {tuple(shape)}")

    def _columns(self, name, columns):
        """Dataset `name` as an (N, columns) array, InputError naming it otherwise."""
        a = self[name]
        if a.ndim != 2 or a.shape[1] != columns:
            raise InputError(f"{self.path}: dataset /{name}: expected shape (N, {columns}), "
                             f"got {a.shape}")
        return a

    @classmethod
    def from_memory(cls, d, path="<memory>"):
        """A Trace from a run made in process (dobibs.run): the arrays and attributes the file
        would hold, without the file."""
        self = cls.__new__(cls)
        self.path = str(path)
        self.attrs = dict(d["attrs"])
        order = sorted(d["datasets"])  # the order h5py visits a file's datasets in
        self._data = {k: d["datasets"][k] for k in order}
        self.units = {k: d["units"][k] for k in order}
        self.description = {k: d["description"][k] for k in order}
        self.controller_state_names = list(d["controller_state_names"])
        return self

    # Mapping interface over the datasets.
    def __getitem__(self, name):
        try:
            return self._data[str(name).lstrip("/")]
        except KeyError:
            raise MissingError(f"{self.path}: no dataset /{str(name).lstrip('/')} "
                               f"(have: {', '.join(self._data)})") from None

    def __iter__(self):
        return iter(self._data)

    def __len__(self):
        return len(self._data)

    def __repr__(self):
        return (f"Trace({self.path!r}: {self.controller}, status {self.status}, "
                f"{len(self.time)} samples, {len(self)} datasets)")

    # Frequently used attributes.
    @property
    def time(self):
        return self["time"]

    @property
    def seed(self):
        return self.attrs.get("seed")

    @property
    def status(self):
        return self.attrs.get("status")

    @property
    def controller(self):
        return self.attrs.get("controller")

    @property
    def config_yaml(self):
        """The fully resolved scenario the run used (rerunning it reproduces the run)."""
        return self.attrs.get("config_yaml", "")

    @property
    def metrics(self):
        """{metric name: value} of the run (units in METRIC_UNITS)."""
        return {k: self.attrs[k] for k in METRIC_UNITS if k in self.attrs}

    def config(self):
        """The resolved scenario as nested dicts (needs PyYAML, Debian python3-yaml)."""
        try:
            import yaml  # noqa: PLC0415
        except ImportError as e:
            raise InputError(f"{e}; Trace.config() needs PyYAML (Debian: python3-yaml); "
                             "Trace.config_yaml has the text") from e
        try:
            return yaml.safe_load(self.config_yaml)
        except yaml.YAMLError as e:
            raise InputError(f"{self.path}: attribute 'config_yaml' is not valid YAML ({e})") from e

    def config_value(self, dotted_key, default=None):
        """One value of the resolved scenario, e.g. config_value("vehicle.mass") -> 1.6.

        Uses PyYAML when installed; without it only numbers one level deep are found.
        """
        try:
            node = self.config()
        except InputError:
            parts = dotted_key.split(".")
            v = config_number(self.config_yaml, parts[0], parts[1]) if len(parts) == 2 else None
            return default if v is None else v
        for part in dotted_key.split("."):
            if not isinstance(node, dict) or part not in node:
                return default
            node = node[part]
        return node

    def index_at(self, t):
        """Index of the last sample at or before time t (the first sample if t is earlier)."""
        import numpy as np  # noqa: PLC0415
        return max(int(np.searchsorted(self.time, _time(t, "index_at"), side="right")) - 1, 0)

    def _sample(self, t, what):
        """index_at(t) for a t within the samples, InputError naming the span otherwise."""
        t = _time(t, what)
        t0, t1 = float(self.time[0]), float(self.time[-1])
        if not t0 <= t <= t1:
            raise InputError(f"{self.path}: {what}: {t!r} s is outside the trace's samples "
                             f"[{t0!r}, {t1!r}] s")
        return self.index_at(t)

    def controller_state_at(self, i):
        """{state name: value} of the controller's own state at sample i, read from /controller.

        A name "delta1_x" is component x of /controller/delta1; a name without an axis suffix
        ("u") is the scalar dataset /controller/u.
        """
        if isinstance(i, bool) or not isinstance(i, (int,)) and not hasattr(i, "__index__"):
            raise InputError(f"{self.path}: controller_state_at: expected a sample index, got {i!r}")
        i = int(i.__index__() if hasattr(i, "__index__") else i)
        if not 0 <= i < len(self.time):
            raise InputError(f"{self.path}: controller_state_at: sample {i} is outside 0..{len(self.time) - 1}")
        out = {}
        for name in self.controller_state_names:
            base, _, axis = name.rpartition("_")
            if base and axis in AXES and f"controller/{base}" in self._data:
                out[name] = float(self._columns(f"controller/{base}", 3)[i, AXES.index(axis)])
            elif f"controller/{name}" in self._data:
                v = self[f"controller/{name}"]
                if v.ndim != 1:
                    raise InputError(f"{self.path}: dataset /controller/{name}: expected one value "
                                     f"per sample, got shape {v.shape}")
                out[name] = float(v[i])
            else:
                raise InputError(f"{self.path}: no /controller dataset for state component {name!r}")
        return out

    def state_rows(self, times):
        """Rows for `dobibs-sim eval-controller`: at each time, t, p, v, q, ω and the controller
        state of the last sample at or before it (as {column: value} dicts, in CSV column order).

        The row's t is the sample's time, so the reference evaluated by eval-controller is the
        reference the run flew at that sample.
        """
        rows = []
        p, v = self._columns("state/position", 3), self._columns("state/velocity", 3)
        q, w = self._columns("state/quaternion", 4), self._columns("state/body_rate", 3)
        for t in _times(times, "state_rows"):
            i = self._sample(t, "state_rows")
            row = {"t": float(self.time[i])}
            row.update({f"p_{a}": float(p[i, k]) for k, a in enumerate(AXES)})
            row.update({f"v_{a}": float(v[i, k]) for k, a in enumerate(AXES)})
            row.update({f"q_{a}": float(q[i, k]) for k, a in enumerate("wxyz")})
            row.update({f"omega_{a}": float(w[i, k]) for k, a in enumerate(AXES)})
            row.update(self.controller_state_at(i))
            rows.append(row)
        return rows

    def write_states_csv(self, path, times):
        """Write `state_rows(times)` as the CSV `dobibs-sim eval-controller` reads."""
        from .scripting import write_text_atomic  # noqa: PLC0415
        rows = self.state_rows(times)
        cols = list(rows[0]) if rows else []
        text = ",".join(cols) + "\n" + "".join(",".join(repr(r[c]) for c in cols) + "\n" for r in rows)
        write_text_atomic(path, text)
        return path


def _time(t, what):
    """A time argument as a float, InputError unless it is a finite real number."""
    import math  # noqa: PLC0415
    if isinstance(t, bool):
        raise InputError(f"{what}: expected a time in seconds, got {t!r}")
    try:
        v = float(t)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{what}: expected a time in seconds, got {t!r}") from None
    if not math.isfinite(v):
        raise InputError(f"{what}: expected a finite time in seconds, got {t!r}")
    return v


def _times(times, what):
    if isinstance(times, (str, bytes)) or not hasattr(times, "__iter__"):
        raise InputError(f"{what}: expected a list of times in seconds, got {times!r}")
    return list(times)


def load_trace(path, datasets=None):
    """Read a trace file (all datasets, or only the listed paths) into a `Trace`."""
    return Trace(path, datasets)
