"""Shared helpers of the figure and table scripts (table1.py, figures.py, grid_plot.py).

Reads the sweep summary (`dobibs-sweep-summary`) and the run traces (`dobibs-trace`) described
in docs/hdf5-layout.md, and writes output files atomically (a temporary file in the target
directory, then a rename). Needs only numpy and h5py (Debian: python3-numpy, python3-h5py);
matplotlib (python3-matplotlib) only for `pyplot()`.

Errors in the input (missing directory, wrong file format, unknown scenario, ...) raise
`InputError`; `run_main` turns it into a one-line message and exit status 2.
"""

import math
import os
import re
import sys
import tempfile

SUMMARY_FORMAT = "dobibs-sweep-summary"
TRACE_FORMAT = "dobibs-trace"

# One colour per controller, the same in every figure (matplotlib's tab10 colours).
CONTROLLER_COLORS = {
    "BS": "#d62728",       # red
    "DOB-BS": "#ff7f0e",   # orange
    "IBS": "#1f77b4",      # blue
    "DOB-IBS": "#2ca02c",  # green
}
_EXTRA_COLORS = ["#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"]


class InputError(Exception):
    """Bad input: reported as `prog: error: message` with exit status 2."""


def run_main(main):
    """Call main() and exit with its status; InputError gives exit 2, Ctrl-C exit 130."""
    prog = os.path.basename(sys.argv[0])
    try:
        status = main()
    except InputError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        status = 2
    except KeyboardInterrupt:
        status = 130
    sys.exit(status or 0)


# --- strings -------------------------------------------------------------------------------

def decode(value):
    """An HDF5 string as str: accepts str, bytes (fixed-length or h5py < 3 vlen), numpy scalars."""
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if hasattr(value, "item") and not isinstance(value, str):
        value = value.item()
        if isinstance(value, bytes):
            return value.decode("utf-8")
    return str(value)


def attr(obj, name, default=None):
    """Attribute `name` of an h5py object, strings decoded; `default` if absent."""
    if name not in obj.attrs:
        return default
    v = obj.attrs[name]
    if isinstance(v, (bytes, str)) or (hasattr(v, "dtype") and v.dtype.kind in "OSU" and v.ndim == 0):
        return decode(v)
    if hasattr(v, "ndim") and v.ndim == 0:
        return v.item()
    return v


# --- sweep summary -------------------------------------------------------------------------

def _h5py():
    try:
        import h5py  # noqa: PLC0415
    except ImportError as e:  # pragma: no cover - depends on the installation
        raise InputError(f"{e}; run with /usr/bin/python3 (Debian python3-h5py)") from e
    return h5py


def summary_path(sweep_dir):
    """SWEEP_DIR/summary.h5, after checking that the directory and file exist."""
    if not os.path.isdir(sweep_dir):
        raise InputError(f"{sweep_dir}: no such directory")
    path = os.path.join(sweep_dir, "summary.h5")
    if not os.path.isfile(path):
        raise InputError(f"{path}: not found (is {sweep_dir} the output directory of "
                         "`dobibs-sim sweep`, and has the sweep finished?)")
    return path


def read_table(h5file, group):
    """Table `group` of an open summary file as {column: list of str | numpy float array}."""
    h5py = _h5py()
    if group not in h5file or not isinstance(h5file[group], h5py.Group):
        raise InputError(f"{h5file.filename}: no table /{group}")
    cols = {}
    for name, ds in h5file[group].items():
        if h5py.check_string_dtype(ds.dtype) is not None or ds.dtype.kind in "OS":
            cols[name] = [decode(v) for v in ds[()]]
        else:
            cols[name] = ds[()].astype(float)
    lengths = {len(v) for v in cols.values()}
    if len(lengths) > 1:
        raise InputError(f"{h5file.filename}: /{group}: columns of different lengths")
    return cols


def table_rows(cols):
    """{column: values} as a list of row dicts (numbers as Python floats)."""
    n = len(next(iter(cols.values()))) if cols else 0
    return [{k: (v[i] if isinstance(v, list) else float(v[i])) for k, v in cols.items()}
            for i in range(n)]


class Summary:
    """The contents of SWEEP_DIR/summary.h5: root attributes and the /runs and /aggregates rows."""

    AGG_COLUMNS = ("scenario", "grid", "grid_label", "controller", "n", "failed", "rmse_mean",
                   "rmse_std", "rmse_ci95")
    RUN_COLUMNS = ("id", "scenario", "grid", "controller", "seed_index", "status")

    def __init__(self, sweep_dir):
        h5py = _h5py()
        self.dir = sweep_dir
        self.path = summary_path(sweep_dir)
        try:
            f = h5py.File(self.path, "r")
        except OSError as e:
            raise InputError(f"{self.path}: cannot read as HDF5 ({e})") from e
        with f:
            fmt = attr(f, "format")
            if fmt != SUMMARY_FORMAT:
                raise InputError(f"{self.path}: format is {fmt!r}, expected {SUMMARY_FORMAT!r}")
            self.attrs = {k: attr(f, k) for k in f.attrs}
            self.aggregates = table_rows(read_table(f, "aggregates"))
            self.runs = table_rows(read_table(f, "runs"))
        for what, rows, need in (("aggregates", self.aggregates, self.AGG_COLUMNS),
                                 ("runs", self.runs, self.RUN_COLUMNS)):
            if rows:
                missing = [c for c in need if c not in rows[0]]
                if missing:
                    raise InputError(f"{self.path}: /{what} lacks column(s) {', '.join(missing)}")
        if not self.aggregates:
            raise InputError(f"{self.path}: /aggregates is empty")

    @property
    def name(self):
        return self.attrs.get("sweep", os.path.basename(os.path.normpath(self.dir)))

    def scenarios(self):
        """Scenario names in sweep order."""
        return list(dict.fromkeys(r["scenario"] for r in self.aggregates))

    def controllers(self):
        """Controller display names in sweep order."""
        return list(dict.fromkeys(r["controller"] for r in self.aggregates))

    def grid_points(self, scenario):
        """{grid index: grid label} of a scenario, in order."""
        out = {}
        for r in self.aggregates:
            if r["scenario"] == scenario:
                out.setdefault(int(r["grid"]), r["grid_label"])
        return out

    def resolve_scenario(self, scenario):
        """The scenario name to use: `scenario`, or the first of the sweep when None."""
        names = self.scenarios()
        if scenario is None:
            if len(names) > 1:
                print(f"note: the sweep has {len(names)} scenarios ({', '.join(names)}); using "
                      f"{names[0]!r} (choose with --scenario)", file=sys.stderr)
            return names[0]
        if scenario not in names:
            raise InputError(f"{self.path}: no scenario {scenario!r} (have: {', '.join(names)})")
        return scenario

    def resolve_grid(self, scenario, grid):
        """(grid index, label) to use: `grid`, or 0 when None."""
        points = self.grid_points(scenario)
        if grid is None:
            if len(points) > 1:
                print(f"note: scenario {scenario!r} has {len(points)} grid points; using 0 "
                      f"({points[min(points)]}) (choose with --grid)", file=sys.stderr)
            grid = min(points)
        if grid not in points:
            have = ", ".join(f"{g} ({lbl})" for g, lbl in points.items())
            raise InputError(f"{self.path}: scenario {scenario!r} has no grid point {grid} "
                             f"(have: {have})")
        return grid, points[grid]

    def cell(self, scenario, grid):
        """Aggregate rows of one (scenario, grid point), in controller order."""
        return [r for r in self.aggregates if r["scenario"] == scenario and int(r["grid"]) == grid]

    def trace_paths(self, scenario, grid, seed_index):
        """{controller display name: trace path} for one seed, in controller order.

        Runs whose trace file does not exist (the sweep kept no trace for them) are left out.
        """
        out = {}
        for r in self.runs:
            if (r["scenario"] == scenario and int(r["grid"]) == grid
                    and int(r["seed_index"]) == seed_index):
                path = os.path.join(self.dir, "traces", *r["id"].split("/")) + ".h5"
                if os.path.isfile(path):
                    out[r["controller"]] = path
        order = self.controllers()
        return dict(sorted(out.items(), key=lambda kv: order.index(kv[0]) if kv[0] in order else 99))


# --- traces --------------------------------------------------------------------------------

TRACE_DATASETS = ("time", "state/position", "state/euler", "reference/position",
                  "command/thrust", "command/torque", "actuators/rotor_thrust",
                  "environment/disturbance", "controller/d_hat")


def read_trace(path, datasets=TRACE_DATASETS):
    """A trace file as {"attrs": {...}, "<dataset path>": array, ...} (strings decoded)."""
    h5py = _h5py()
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise InputError(f"{path}: cannot read as HDF5 ({e})") from e
    with f:
        fmt = attr(f, "format")
        if fmt != TRACE_FORMAT:
            raise InputError(f"{path}: format is {fmt!r}, expected {TRACE_FORMAT!r}")
        out = {"attrs": {k: attr(f, k) for k in f.attrs}, "path": path}
        for d in datasets:
            if d not in f:
                # /controller/* holds whatever the running law declares (a PX4 or SE(3) trace
                # has no backstepping channels): optional; everything else is required.
                if d.startswith("controller/"):
                    continue
                raise InputError(f"{path}: no dataset /{d}")
            out[d] = f[d][()]
    if len(out["time"]) == 0:
        raise InputError(f"{path}: the trace has no samples")
    return out


def config_number(config_yaml, section, key):
    """A number `key` directly under the top-level `section:` of a dumped scenario, or None.

    A deliberately small reader for the block-style YAML that `dump_scenario` writes (two-space
    indentation); enough for metrics.window_start and actuator.max_rotor_thrust.
    """
    m = re.search(rf"^{re.escape(section)}:\s*\n((?:[ \t]+.*\n?)*)", config_yaml or "", re.M)
    if not m:
        return None
    k = re.search(rf"^  {re.escape(key)}:\s*([-+0-9.eE]+|\.?inf|nan)\s*$", m.group(1), re.M)
    try:
        return float(k.group(1)) if k else None
    except ValueError:
        return None


# --- grid labels ---------------------------------------------------------------------------

def _scalar(text):
    text = text.strip().strip('"').strip("'")
    try:
        return float(text)
    except ValueError:
        return text


def parse_grid_value(text):
    """One grid value as written by the sweep: a number, a string, or a list of them.

    Lists come either in flow style (`[3, 4, 0]`) or as block-style YAML flattened onto one line
    (`- 3 - 4 - 0`, which is what `grid_label` writes for a sequence).
    """
    text = text.strip()
    if text.startswith("[") and text.endswith("]"):
        inner = text[1:-1].strip()
        return [_scalar(t) for t in inner.split(",")] if inner else []
    if text == "-" or text.startswith("- "):
        return [_scalar(t) for t in re.split(r"(?:^|\s)-(?:\s+|$)", text) if t.strip()]
    return _scalar(text)


def parse_grid_label(label):
    """'a.b=1 wind.sigma=- 3 - 4 - 0' -> {'a.b': 1.0, 'wind.sigma': [3.0, 4.0, 0.0]}; '-' -> {}."""
    label = label.strip()
    if label in ("", "-"):
        return {}
    # A key starts the label or follows a space, and is a dotted name followed by '='.
    starts = [m for m in re.finditer(r"(?:^|(?<=\s))([A-Za-z_][\w.\-]*)=", label)]
    out = {}
    for i, m in enumerate(starts):
        end = starts[i + 1].start() if i + 1 < len(starts) else len(label)
        out[m.group(1)] = parse_grid_value(label[m.end():end])
    return out


# --- formatting and output -----------------------------------------------------------------

def is_number(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def controller_color(name, index=0):
    return CONTROLLER_COLORS.get(name, _EXTRA_COLORS[index % len(_EXTRA_COLORS)])


def _temp_in(path):
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=d, prefix=f".{os.path.basename(path)}.tmp.")
    return fd, tmp


def _write_atomic(path, mode, write):
    """Call write(file) on a temporary file next to `path` (opened with `mode`), then rename it
    onto `path`; the temporary file is removed on any failure."""
    try:
        fd, tmp = _temp_in(path)
    except OSError as e:
        raise InputError(f"cannot write {path}: {e.strerror or e}") from e
    try:
        with os.fdopen(fd, mode, **({"encoding": "utf-8"} if "b" not in mode else {})) as fh:
            write(fh)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException as e:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(e, OSError):
            raise InputError(f"cannot write {path}: {e.strerror or e}") from e
        raise


def write_text_atomic(path, text):
    """Write `text` (UTF-8) to a temporary file next to `path`, then rename it onto `path`."""
    _write_atomic(path, "w", lambda fh: fh.write(text))


def savefig_atomic(fig, path, **kwargs):
    """fig.savefig to a temporary file next to `path` (format from its extension), then rename."""
    fmt = os.path.splitext(path)[1].lstrip(".").lower()
    _write_atomic(path, "wb", lambda fh: fig.savefig(fh, format=fmt, **kwargs))


def pyplot():
    """matplotlib.pyplot with the non-interactive Agg backend and the figures' common style."""
    try:
        import matplotlib  # noqa: PLC0415
    except ImportError as e:  # pragma: no cover
        raise InputError(f"{e}; run with /usr/bin/python3 (Debian python3-matplotlib)") from e
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415
    plt.rcParams.update({
        "figure.dpi": 120, "savefig.dpi": 120, "font.size": 9, "axes.titlesize": 10,
        "axes.labelsize": 9, "legend.fontsize": 8, "xtick.labelsize": 8, "ytick.labelsize": 8,
        "axes.grid": True, "grid.alpha": 0.3, "lines.linewidth": 1.1,
        "legend.framealpha": 0.85, "pdf.fonttype": 42, "savefig.bbox": "tight",
    })
    return plt


def save_png_pdf(fig, prefix, dpi=120):
    """Save PREFIX.png and PREFIX.pdf atomically; returns the two paths."""
    paths = [prefix + ".png", prefix + ".pdf"]
    savefig_atomic(fig, paths[0], dpi=dpi)
    savefig_atomic(fig, paths[1])
    return paths
