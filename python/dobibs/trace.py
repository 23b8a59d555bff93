"""A run's HDF5 trace (`dobibs-trace`, docs/hdf5-layout.md) as named numpy arrays with units."""

import collections.abc

from ._common import InputError, attr, attrs_dict, config_number, h5py_module, open_h5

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
            wanted = names if datasets is None else list(datasets)
            missing = [d for d in wanted if d not in names]
            if missing:
                raise InputError(f"{self.path}: no dataset(s) {', '.join('/' + d for d in missing)}")
            self._data = {d: f[d][()] for d in wanted}
            self.units = {d: attr(f[d], "units", "") for d in wanted}
            self.description = {d: attr(f[d], "description", "") for d in wanted}
            ctrl = f["controller"] if "controller" in f else None
            self.controller_state_names = list(attr(ctrl, "controller_state_names", [])) if ctrl else []
        if "time" in self._data and len(self._data["time"]) == 0:
            raise InputError(f"{self.path}: the trace has no samples")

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
            return self._data[name.lstrip("/")]
        except KeyError:
            raise KeyError(f"{self.path}: no dataset /{name} (have: {', '.join(self._data)})") from None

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
        return yaml.safe_load(self.config_yaml)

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
        return max(int(np.searchsorted(self.time, t, side="right")) - 1, 0)

    def controller_state_at(self, i):
        """{state name: value} of the controller's own state at sample i, read from /controller.

        A name "delta1_x" is component x of /controller/delta1; a name without an axis suffix
        ("u") is the scalar dataset /controller/u.
        """
        out = {}
        for name in self.controller_state_names:
            base, _, axis = name.rpartition("_")
            if base and axis in AXES and f"controller/{base}" in self._data:
                out[name] = float(self[f"controller/{base}"][i, AXES.index(axis)])
            elif f"controller/{name}" in self._data:
                out[name] = float(self[f"controller/{name}"][i])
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
        for t in times:
            i = self.index_at(t)
            row = {"t": float(self.time[i])}
            for prefix, ds in (("p", "state/position"), ("v", "state/velocity")):
                row.update({f"{prefix}_{a}": float(self[ds][i, k]) for k, a in enumerate(AXES)})
            row.update({f"q_{a}": float(self["state/quaternion"][i, k]) for k, a in enumerate("wxyz")})
            row.update({f"omega_{a}": float(self["state/body_rate"][i, k]) for k, a in enumerate(AXES)})
            row.update(self.controller_state_at(i))
            rows.append(row)
        return rows

    def write_states_csv(self, path, times):
        """Write `state_rows(times)` as the CSV `dobibs-sim eval-controller` reads."""
        rows = self.state_rows(times)
        cols = list(rows[0]) if rows else []
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(",".join(cols) + "\n")
            for r in rows:
                fh.write(",".join(repr(r[c]) for c in cols) + "\n")
        return path


def load_trace(path, datasets=None):
    """Read a trace file (all datasets, or only the listed paths) into a `Trace`."""
    return Trace(path, datasets)
