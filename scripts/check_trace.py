#!/usr/bin/python3
"""Validate a dobibs-sim HDF5 trace against docs/hdf5-layout.md and print a short summary.

Usage: check_trace.py FILE.h5

Exit status 0 when the file has the documented layout (format "dobibs-trace", format_version 1)
with finite data and consistent shapes; 1 with one line per problem otherwise; 2 on bad usage.
Needs only numpy and h5py (Debian: python3-numpy, python3-h5py).
"""

import argparse
import math
import os
import re
import stat
import sys

import h5py
import numpy as np

FORMAT = "dobibs-trace"
FORMAT_VERSION = 1

RUN_STATUSES = {
    "ok", "solver_failure", "non_finite", "controller_guard", "tilt_limit", "ground",
    "diverged", "interrupted", "controller_error",
}

STRING_ATTRS = ["format", "code_version", "config_yaml", "controller", "status", "reason"]
INT_ATTRS = [
    "format_version", "seed", "solver_steps", "solver_rhs_evals", "solver_error_test_failures",
    "solver_nonlinear_convergence_failures", "solver_nonlinear_iterations",
    "solver_jacobian_evals", "solver_restarts", "controller_ticks", "metric_samples",
]
METRIC_ATTRS = ["rmse", "max_error", "thrust_rms", "torque_rms", "saturation_fraction"]

# path -> (columns, units); columns 0 means a 1-D dataset of N values.
DATASETS = {
    "/time": (0, "s"),
    "/state/position": (3, "m"),
    "/state/velocity": (3, "m/s"),
    "/state/quaternion": (4, "1"),
    "/state/euler": (3, "rad"),
    "/state/body_rate": (3, "rad/s"),
    "/reference/position": (3, "m"),
    "/command/thrust": (0, "N"),
    "/command/torque": (3, "N m"),
    "/actuators/rotor_command": (4, "N"),
    "/actuators/rotor_thrust": (4, "N"),
    "/actuators/thrust": (0, "N"),
    "/actuators/torque": (3, "N m"),
    "/environment/wind": (3, "m/s"),
    "/environment/disturbance": (3, "N"),
}
# /controller/* holds exactly the channels the running law declares (each with units and a
# description, N rows). The paper's four backstepping laws declare this fixed set.
BACKSTEPPING_CHANNELS = {
    "/controller/d_hat": (3, "N"),
    "/controller/z": (3, "N"),
    "/controller/delta1": (3, "m s"),
    "/controller/delta2": (3, "m"),
    "/controller/delta3": (3, "N s"),
    "/controller/delta4": (3, "N"),
    "/controller/delta5": (3, "N/s"),
    "/controller/alpha1": (3, "m"),
    "/controller/alpha2": (3, "m/s"),
    "/controller/alpha3": (3, "N"),
    "/controller/alpha4": (3, "N/s"),
    "/controller/beta": (3, "N/s"),
    "/controller/omega_dot": (3, "rad/s^2"),
    "/controller/u": (0, "N"),
    "/controller/u_dot": (0, "N/s"),
    "/controller/V5": (0, "mixed"),
}
BACKSTEPPING_CONTROLLERS = {"BS", "DOB-BS", "IBS", "DOB-IBS"}
# Written all together, or not at all (reference_derivatives).
REFERENCE_DERIVATIVES = {
    "/reference/velocity": (3, "m/s"),
    "/reference/acceleration": (3, "m/s^2"),
    "/reference/jerk": (3, "m/s^3"),
    "/reference/snap": (3, "m/s^4"),
}
GROUPS = ["/state", "/reference", "/command", "/actuators", "/environment", "/controller"]

QUATERNION_NORM_TOL = 1e-3


class Invalid(Exception):
    """A value does not have the documented type."""


def as_str(value, what):
    """Decode a scalar string attribute, whether stored variable-length (str) or fixed (bytes)."""
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if isinstance(value, (bytes, np.bytes_)):
        try:
            return bytes(value).decode("utf-8")
        except UnicodeDecodeError as e:
            raise Invalid(f"{what} is not valid UTF-8 ({e})") from None
    if isinstance(value, str):
        return value
    raise Invalid(f"{what} is not a string (got {type(value).__name__})")


def as_str_list(value, what):
    """Decode a 1-D string-array attribute (variable-length object array or fixed 'S' array)."""
    if isinstance(value, h5py.Empty):
        return []
    arr = np.asarray(value)
    if arr.ndim != 1:
        raise Invalid(f"{what} is not a 1-D array (shape {arr.shape})")
    if arr.size and arr.dtype.kind not in "OSU":
        raise Invalid(f"{what} is not a string array (dtype {arr.dtype})")
    return [as_str(v, f"{what}[{i}]") for i, v in enumerate(arr)]


def as_int(value, what):
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise Invalid(f"{what} is not an integer (got {type(value).__name__})")
    return int(value)


def as_float(value, what):
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if not isinstance(value, (float, np.floating)):
        raise Invalid(f"{what} is not a floating-point number (got {type(value).__name__})")
    return float(value)


class Checker:
    def __init__(self, f):
        self.f = f
        self.errors = []
        self.notes = []
        self.attrs = {}
        self.n = None
        self.state_names = None
        self.reference_derivatives = False

    def error(self, msg):
        self.errors.append(msg)

    def root_attr(self, name, conv):
        if name not in self.f.attrs:
            self.error(f"missing root attribute '{name}'")
            return None
        try:
            value = conv(self.f.attrs[name], f"root attribute '{name}'")
        except Invalid as e:
            self.error(str(e))
            return None
        self.attrs[name] = value
        return value

    def check_root(self):
        for name in STRING_ATTRS:
            self.root_attr(name, as_str)
        for name in INT_ATTRS:
            self.root_attr(name, as_int)
        for name in METRIC_ATTRS + ["t_end"]:
            self.root_attr(name, as_float)

        fmt = self.attrs.get("format")
        if fmt is not None and fmt != FORMAT:
            self.error(f"format is '{fmt}', expected '{FORMAT}'")
        version = self.attrs.get("format_version")
        if version is not None and version != FORMAT_VERSION:
            self.error(f"format_version is {version}, this checker reads {FORMAT_VERSION}")
        status = self.attrs.get("status")
        if status is not None and status not in RUN_STATUSES:
            self.error(f"status '{status}' is not a known run status")
        if self.attrs.get("config_yaml") == "":
            self.error("config_yaml is empty")
        if self.attrs.get("controller") == "":
            self.error("controller is empty")
        t_end = self.attrs.get("t_end")
        if t_end is not None and not math.isfinite(t_end):
            self.error(f"t_end is not finite ({t_end})")

        for name in INT_ATTRS:
            v = self.attrs.get(name)
            if v is not None and v < 0:
                self.error(f"root attribute '{name}' is negative ({v})")

        if "rmse_axis" not in self.f.attrs:
            self.error("missing root attribute 'rmse_axis'")
        else:
            axis = np.asarray(self.f.attrs["rmse_axis"])
            if axis.shape != (3,) or axis.dtype.kind != "f":
                self.error(f"rmse_axis must be 3 doubles (shape {axis.shape}, dtype {axis.dtype})")
            else:
                self.attrs["rmse_axis"] = axis

        # Metrics are NaN exactly when the metric window held no sample.
        n_metric = self.attrs.get("metric_samples")
        if n_metric is not None and n_metric > 0:
            values = [(k, self.attrs.get(k)) for k in METRIC_ATTRS]
            if "rmse_axis" in self.attrs:
                values += [(f"rmse_axis[{i}]", float(v)) for i, v in
                           enumerate(self.attrs["rmse_axis"])]
            for k, v in values:
                if v is None:
                    continue
                if not math.isfinite(v) or v < 0:
                    self.error(f"metric {k} = {v}, expected finite and >= 0 "
                               f"with {n_metric} metric samples")
            sat = self.attrs.get("saturation_fraction")
            if sat is not None and math.isfinite(sat) and sat > 1:
                self.error(f"saturation_fraction = {sat} > 1")

    def check_dataset(self, path, cols, units, n):
        obj = self.f.get(path)
        if obj is None:
            self.error(f"missing dataset {path}")
            return None
        if not isinstance(obj, h5py.Dataset):
            self.error(f"{path} is not a dataset")
            return None
        expected = None if n is None else ((n,) if cols == 0 else (n, cols))
        if obj.dtype != np.float64:
            self.error(f"{path} has dtype {obj.dtype}, expected float64")
        if (cols == 0 and obj.ndim != 1) or (cols > 0 and (obj.ndim != 2 or obj.shape[1] != cols)):
            want = "(N,)" if cols == 0 else f"(N, {cols})"
            self.error(f"{path} has shape {obj.shape}, expected {want}")
            return None
        if expected is not None and obj.shape != expected:
            self.error(f"{path} has shape {obj.shape}, expected {expected} (N from /time)")
            return None
        for attr in ("units", "description"):
            if attr not in obj.attrs:
                self.error(f"{path} has no '{attr}' attribute")
                continue
            try:
                text = as_str(obj.attrs[attr], f"{path} attribute '{attr}'")
            except Invalid as e:
                self.error(str(e))
                continue
            if attr == "units" and text != units:
                self.error(f"{path} has units '{text}', expected '{units}'")
            if attr == "description" and not text:
                self.error(f"{path} has an empty description")
        data = obj[()]
        self.check_finite(path, data)
        return data

    def check_finite(self, path, data):
        if data.size == 0:
            return
        bad = ~np.isfinite(data)
        if data.ndim == 2:
            bad = bad.any(axis=1)
        if not bad.any():
            return
        rows = np.flatnonzero(bad)
        # A failed run ends with one sample showing where it stopped, which may be non-finite.
        if self.attrs.get("status", "ok") != "ok" and rows.tolist() == [len(bad) - 1]:
            self.notes.append(f"{path}: last sample not finite (run status "
                              f"'{self.attrs['status']}')")
            return
        self.error(f"{path} has non-finite values in {len(rows)} sample(s), first at row {rows[0]}")

    def check_layout(self):
        for g in GROUPS:
            if not isinstance(self.f.get(g), h5py.Group):
                self.error(f"missing group {g}")

        time = self.check_dataset("/time", 0, "s", None)
        n = None if time is None else time.shape[0]
        self.n = n
        data = {"/time": time}
        for path, (cols, units) in DATASETS.items():
            if path != "/time":
                data[path] = self.check_dataset(path, cols, units, n)

        present = [p for p in REFERENCE_DERIVATIVES if p in self.f]
        if present and len(present) != len(REFERENCE_DERIVATIVES):
            missing = sorted(set(REFERENCE_DERIVATIVES) - set(present))
            self.error(f"reference derivatives partly present; missing {', '.join(missing)}")
        for path in present:
            cols, units = REFERENCE_DERIVATIVES[path]
            data[path] = self.check_dataset(path, cols, units, n)
        self.reference_derivatives = len(present) == len(REFERENCE_DERIVATIVES)

        controller = self.f.attrs.get("controller")
        try:
            controller = as_str(controller, "controller") if controller is not None else ""
        except Invalid:
            controller = ""
        channels = {}
        if controller in BACKSTEPPING_CONTROLLERS:
            channels = dict(BACKSTEPPING_CHANNELS)
        ctrl_group = self.f.get("/controller")
        if isinstance(ctrl_group, h5py.Group):
            for name, obj in ctrl_group.items():
                path = "/controller/" + name
                if path in channels or not isinstance(obj, h5py.Dataset):
                    continue
                units = obj.attrs.get("units")
                try:
                    units = as_str(units, f"{path} attribute 'units'") if units is not None else ""
                except Invalid:
                    units = ""
                channels[path] = (0 if obj.ndim == 1 else obj.shape[-1], units)
        for path, (cols, units) in channels.items():
            data[path] = self.check_dataset(path, cols, units, n)

        # /loop (optional: the SITL replica's loop): what the controller saw and the estimators'
        # internals, as the loop declares them; NaN marks "not yet" (before the first loop,
        # the first GPS fusion), so only the layout is checked.
        loop = {}
        loop_group = self.f.get("/loop")
        if isinstance(loop_group, h5py.Group):
            loop["/loop"] = None
            for name, obj in loop_group.items():
                path = "/loop/" + name
                if not isinstance(obj, h5py.Dataset):
                    continue
                if obj.ndim not in (1, 2) or obj.shape[0] != n:
                    self.error(f"{path} has shape {obj.shape}, expected N = {n} rows")
                for attr in ("units", "description"):
                    if attr not in obj.attrs:
                        self.error(f"{path} has no '{attr}' attribute")
                loop[path] = None
        known = (set(DATASETS) | set(REFERENCE_DERIVATIVES) | set(GROUPS) | set(channels) |
                 set(loop))
        extra = []
        self.f.visit(lambda name: extra.append("/" + name) if "/" + name not in known else None)
        for path in extra:
            self.error(f"unexpected object {path} (not in format_version {FORMAT_VERSION})")

        ctrl = self.f.get("/controller")
        if isinstance(ctrl, h5py.Group):
            if "controller_state_names" not in ctrl.attrs:
                self.error("/controller has no 'controller_state_names' attribute")
            else:
                try:
                    self.state_names = as_str_list(ctrl.attrs["controller_state_names"],
                                                   "/controller attribute 'controller_state_names'")
                except Invalid as e:
                    self.error(str(e))

        self.check_consistency(data)

    def expected_start(self):
        """The earliest allowed first sample: 0, or -sitl.procedure.hover_duration when the
        stored config flies the take-off and hover before switch-on (the run starts then)."""
        cfg = self.attrs.get("config_yaml") or ""
        block = re.search(r"^sitl:\n(?:  .*\n|\n)*?  procedure:\n((?:    .*\n?)*)", cfg, re.M)
        if not block or not re.search(r"^    enabled: true$", block.group(1), re.M):
            return 0.0
        hover = re.search(r"^    hover_duration: ([-+0-9.eE]+)$", block.group(1), re.M)
        return -float(hover.group(1)) if hover else 0.0

    def check_consistency(self, data):
        t = data.get("/time")
        if t is None or t.size == 0:
            return
        finite_t = t[np.isfinite(t)]
        start = self.expected_start()
        if finite_t.size and finite_t[0] < start - 1e-9 * max(1.0, abs(start)):
            self.error(f"/time starts at {finite_t[0]}, before {start:g}"
                       + (" (-sitl.procedure.hover_duration)" if start else ""))
        if finite_t.size > 1 and np.any(np.diff(finite_t) < 0):
            i = int(np.flatnonzero(np.diff(finite_t) < 0)[0])
            self.error(f"/time decreases at row {i + 1} ({finite_t[i]} -> {finite_t[i + 1]})")
        t_end = self.attrs.get("t_end")
        slack = 0.0 if t_end is None else 1e-9 * max(1.0, abs(t_end))
        if t_end is not None and finite_t.size and finite_t[-1] > t_end + slack:
            self.error(f"last sample time {finite_t[-1]} is after t_end = {t_end}")
        q = data.get("/state/quaternion")
        if q is not None and q.size:
            norm = np.linalg.norm(q, axis=1)
            ok = np.isfinite(norm)
            dev = np.abs(norm[ok] - 1.0)
            if dev.size and dev.max() > QUATERNION_NORM_TOL:
                i = int(np.flatnonzero(ok)[np.argmax(dev)])
                self.error(f"/state/quaternion row {i} has norm {norm[i]:.6g}, expected 1")

    def summary(self):
        a = self.attrs
        n = self.n
        lines = [
            f"format {a.get('format')} v{a.get('format_version')}, "
            f"code {a.get('code_version')}",
            f"controller {a.get('controller')}, seed {a.get('seed')}, status {a.get('status')}"
            + (f" ({a.get('reason')})" if a.get("reason") else ""),
        ]
        t = self.f["/time"][()] if isinstance(self.f.get("/time"), h5py.Dataset) else None
        if n and t is not None and t.ndim == 1:
            lines.append(f"samples {n}, t = {t[0]:g} .. {t[-1]:g} s, t_end {a.get('t_end')}")
        else:
            lines.append(f"samples {n}, t_end {a.get('t_end')}")
        lines.append(
            f"rmse {a.get('rmse')} m, max_error {a.get('max_error')} m, "
            f"metric samples {a.get('metric_samples')}")
        lines.append(
            f"solver steps {a.get('solver_steps')}, rhs evals {a.get('solver_rhs_evals')}, "
            f"restarts {a.get('solver_restarts')}, controller ticks {a.get('controller_ticks')}")
        derivs = "yes" if self.reference_derivatives else "no"
        lines.append(f"reference derivatives {derivs}, controller state {self.state_names}")
        return lines


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file", help="trace file (.h5)")
    args = parser.parse_args(argv)

    # Only a regular file: HDF5 would block on a FIFO and read a device without end.
    try:
        st = os.stat(args.file)
    except OSError as e:
        print(f"check_trace: {args.file}: {e.strerror or e}", file=sys.stderr)
        return 1
    if not stat.S_ISREG(st.st_mode):
        kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file (a named pipe, device or socket)"
        print(f"check_trace: {args.file}: {kind}, expected an HDF5 trace", file=sys.stderr)
        return 1
    try:
        f = h5py.File(args.file, "r")
    except (OSError, ValueError) as e:
        print(f"check_trace: {args.file}: cannot open as HDF5: {e}", file=sys.stderr)
        return 1
    with f:
        c = Checker(f)
        c.check_root()
        c.check_layout()
        if c.errors:
            print(f"check_trace: {args.file}: INVALID ({len(c.errors)} problem(s))",
                  file=sys.stderr)
            for e in c.errors:
                print(f"  - {e}", file=sys.stderr)
            return 1
        print(f"{args.file}: OK")
        for line in c.summary():
            print(f"  {line}")
        for note in c.notes:
            print(f"  note: {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
