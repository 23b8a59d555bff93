"""A sweep's outputs: runs.csv, summary.csv and summary.h5 (`dobibs-sweep-summary`)."""

import csv
import math
import os
import re
import sys

from ._common import (InputError, attr, attrs_dict, decode, h5py_module, open_h5,
                      require_regular_file)
from .trace import load_trace

SUMMARY_FORMAT = "dobibs-sweep-summary"
# Columns holding text, and columns holding counts or indices (read as integers).
STRING_COLUMNS = {"id", "scenario", "grid_label", "controller", "status", "reason"}
INTEGER_COLUMNS = {"index", "grid", "seed_index", "seed", "n", "failed", "samples", "steps",
                   "rhs_evals", "error_test_failures", "nonlinear_convergence_failures",
                   "restarts", "ticks", "ref_pairs", "grid_pairs"}


def _np():
    import numpy as np  # noqa: PLC0415
    return np


_UINT64_MAX = (1 << 64) - 1


def _cell(where, name, i, lines):
    """Where cell i of a column is: "FILE:LINE: column 'x'" (a CSV, `lines` its rows' line
    numbers) or "WHERE: column 'x', row i"."""
    return f"{where}:{lines[i]}: column {name!r}" if lines else f"{where}: column {name!r}, row {i}"


def _integers(name, values, where, lines=None):
    """A column of counts, indices or seeds (str or float) as int64, or uint64 when a value needs
    it (seeds): each in [0, 2^64 - 1] (a negative one is refused, never wrapped)."""
    np = _np()
    out = []
    for i, v in enumerate(values):
        if isinstance(v, str):
            ok = re.fullmatch(r"\d+", v.strip()) is not None
            n = int(v) if ok else None
        else:
            ok = isinstance(v, (int, float)) and math.isfinite(v) and float(v).is_integer()
            n = int(v) if ok else None
        if not ok or n < 0 or n > _UINT64_MAX:
            raise InputError(f"{_cell(where, name, i, lines)}: expected an integer in "
                             f"[0, 2^64 - 1] (a count, index or seed), got {v!r}")
        out.append(n)
    dtype = np.uint64 if out and max(out) > np.iinfo(np.int64).max else np.int64
    return np.array(out, dtype=dtype)


def _number(v):
    """A float from a cell: "" is NaN (no value), "nan"/"inf" as written; None when not a number."""
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return float(v)
    if not isinstance(v, str):
        return None
    t = v.strip()
    if t == "":
        return math.nan
    try:
        return float(t)
    except ValueError:
        return None


def _column(name, values, where, lines=None):
    """One column as a numpy array: str (object), integer or float by the column's name. A cell
    that does not fit its column is an InputError naming the file, line (or row) and column."""
    np = _np()
    if name in STRING_COLUMNS:
        return np.array([decode(v) for v in values], dtype=object)
    if name in INTEGER_COLUMNS:
        return _integers(name, values, where, lines)
    out = []
    for i, v in enumerate(values):
        x = _number(v)
        if x is None:
            raise InputError(f"{_cell(where, name, i, lines)}: expected a number, got {v!r}")
        out.append(x)
    return np.array(out, dtype=float)


class Table:
    """Columns of equal length: table["rmse"] is a numpy array, table[i] a row dict.

    Iterating yields row dicts; `units` maps column names to units (SI, "" when dimensionless or
    unknown); `where(controller="IBS")` keeps the matching rows; `to_pandas()` gives a DataFrame.
    """

    def __init__(self, columns, units=None, source=""):
        self.columns = dict(columns)
        self.units = dict(units or {})
        self.source = source
        lengths = {len(v) for v in self.columns.values()}
        if len(lengths) > 1:
            raise InputError(f"{source}: columns of different lengths")
        self._n = lengths.pop() if lengths else 0

    def __len__(self):
        return self._n

    def __contains__(self, name):
        return name in self.columns

    def __getitem__(self, key):
        if isinstance(key, str):
            if key not in self.columns:
                raise KeyError(f"{self.source}: no column {key!r} (have: {', '.join(self.columns)})")
            return self.columns[key]
        return self.row(key)

    def __iter__(self):
        return (self.row(i) for i in range(self._n))

    def __repr__(self):
        return f"Table({self.source!r}: {self._n} rows, columns {', '.join(self.columns)})"

    def names(self):
        return list(self.columns)

    def row(self, i):
        """Row i as {column: str | int | float}."""
        return {k: (v[i] if v.dtype == object else v[i].item()) for k, v in self.columns.items()}

    def where(self, **equal):
        """The rows whose columns equal the given values, e.g. where(scenario="paper", grid=0)."""
        np = _np()
        keep = np.ones(self._n, dtype=bool)
        for k, want in equal.items():
            keep &= np.asarray(self[k] == want, dtype=bool)
        return Table({k: v[keep] for k, v in self.columns.items()}, self.units, self.source)

    def to_records(self):
        """The table as a numpy record array (strings as unicode columns)."""
        np = _np()
        cols = [(k, v.astype(str) if v.dtype == object else v) for k, v in self.columns.items()]
        return np.rec.fromarrays([v for _, v in cols], names=[k for k, _ in cols])

    def to_pandas(self):
        """The table as a pandas.DataFrame (needs pandas)."""
        try:
            import pandas as pd  # noqa: PLC0415
        except ImportError as e:
            raise InputError(f"{e}; Table.to_pandas() needs pandas (Debian: python3-pandas)") from e
        df = pd.DataFrame(self.columns)
        df.attrs["units"] = dict(self.units)
        return df


def read_csv(path, units=None):
    """A CSV table written by the sweep (runs.csv, summary.csv) as a `Table`."""
    require_regular_file(path, "a CSV table written by the sweep")
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except OSError as e:
        raise InputError(f"{path}: cannot be read ({e.strerror or e})") from e
    except UnicodeDecodeError as e:
        raise InputError(f"{path}: not valid UTF-8 text ({e.reason} at byte {e.start})") from e
    except csv.Error as e:
        raise InputError(f"{path}: not a CSV table ({e})") from e
    if not rows:
        raise InputError(f"{path}: empty file, expected a CSV header")
    header = rows[0]
    numbered = [(n, r) for n, r in enumerate(rows[1:], start=2) if r]
    for lineno, r in numbered:
        if len(r) != len(header):
            raise InputError(f"{path}:{lineno}: expected {len(header)} fields, got {len(r)}")
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise InputError(f"{path}:1: column {dup!r} appears more than once")
    lines = [n for n, _ in numbered]
    cols = {name: _column(name, [r[i] for _, r in numbered], path, lines) for i, name in enumerate(header)}
    return Table(cols, units, path)


def read_summary_h5(path):
    """summary.h5 as (root attributes, {group name: Table})."""
    h5py = h5py_module()
    with open_h5(path, SUMMARY_FORMAT) as f:
        attrs = attrs_dict(f)
        tables = {}
        for group, g in f.items():
            if not isinstance(g, h5py.Group):
                continue
            cols, units = {}, {}
            for name, ds in g.items():
                raw = ds[()]
                cols[name] = _column(name, [decode(v) for v in raw] if raw.dtype.kind in "OS" else raw.tolist(),
                                     f"{path}: /{group}")
                units[name] = attr(ds, "units", "")
            tables[group] = Table(cols, units, f"{path}: /{group}")
    return attrs, tables


class Sweep:
    """The output directory of `dobibs-sim sweep`.

    Attributes:
      dir         the directory
      attrs       summary.h5's root attributes (code_version, sweep, sweep_yaml), {} without it
      runs        one row per run (summary.h5 /runs, else runs.csv)
      aggregates  one row per (scenario, grid point, controller) (summary.h5 /aggregates, else
                  summary.csv): n, failed, rmse_mean, rmse_std, rmse_ci95, ...
    """

    def __init__(self, sweep_dir):
        self.dir = str(sweep_dir)
        if not os.path.isdir(self.dir):
            raise InputError(f"{self.dir}: no such directory")
        self.path = os.path.join(self.dir, "summary.h5")
        have_h5 = os.path.isfile(self.path)
        csvs = [os.path.join(self.dir, n) for n in ("runs.csv", "summary.csv")]
        if have_h5:
            self.attrs, tables = read_summary_h5(self.path)
            for group in ("runs", "aggregates"):
                if group not in tables:
                    raise InputError(f"{self.path}: no table /{group}")
            self.runs, self.aggregates = tables["runs"], tables["aggregates"]
        elif all(os.path.isfile(p) for p in csvs):
            self.attrs = {}
            self.runs, self.aggregates = read_csv(csvs[0]), read_csv(csvs[1])
        else:
            raise InputError(f"{self.path}: not found (is {self.dir} the output directory of "
                             "`dobibs-sim sweep`, and has the sweep finished?)")
        if len(self.aggregates) == 0:
            raise InputError(f"{self.path}: /aggregates is empty")

    def __repr__(self):
        return f"Sweep({self.dir!r}: {len(self.runs)} runs, {len(self.aggregates)} aggregates)"

    @property
    def name(self):
        return self.attrs.get("sweep", os.path.basename(os.path.normpath(self.dir)))

    def read_runs_csv(self):
        """DIR/runs.csv as a Table (units from summary.h5 when it exists)."""
        return read_csv(os.path.join(self.dir, "runs.csv"), self.runs.units)

    def read_summary_csv(self):
        """DIR/summary.csv as a Table (units from summary.h5 when it exists)."""
        return read_csv(os.path.join(self.dir, "summary.csv"), self.aggregates.units)

    def scenarios(self):
        """Scenario names in sweep order."""
        return list(dict.fromkeys(self.aggregates["scenario"]))

    def controllers(self):
        """Controller display names in sweep order."""
        return list(dict.fromkeys(self.aggregates["controller"]))

    def grid_points(self, scenario):
        """{grid index: grid label} of a scenario, in order."""
        out = {}
        for r in self.aggregates.where(scenario=scenario):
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
        """(grid index, label) to use: `grid`, or the first grid point when None."""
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
        return list(self.aggregates.where(scenario=scenario, grid=grid))

    def trace_path(self, run_id):
        """DIR/traces/<run id>.h5 (it exists only for the runs whose trace the sweep kept)."""
        return os.path.join(self.dir, "traces", *run_id.split("/")) + ".h5"

    def trace_paths(self, scenario, grid, seed_index):
        """{controller display name: trace path} for one seed, in controller order; runs whose
        trace the sweep did not keep are left out."""
        out = {}
        for r in self.runs.where(scenario=scenario, grid=grid, seed_index=seed_index):
            path = self.trace_path(r["id"])
            if os.path.isfile(path):
                out[r["controller"]] = path
        order = self.controllers()
        return dict(sorted(out.items(), key=lambda kv: order.index(kv[0]) if kv[0] in order else 99))

    def trace(self, controller, seed_index=0, scenario=None, grid=0):
        """The kept trace of one run (controller display name), as a `Trace`."""
        scenario = self.resolve_scenario(scenario)
        paths = self.trace_paths(scenario, grid, seed_index)
        if controller not in paths:
            raise InputError(f"{self.dir}: no trace of {controller} at scenario {scenario!r}, grid "
                             f"point {grid}, seed index {seed_index} (have: {', '.join(paths) or 'none'})")
        return load_trace(paths[controller])


def load_sweep(sweep_dir):
    """Read a sweep's output directory into a `Sweep`."""
    return Sweep(sweep_dir)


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
    (`- 3 - 4 - 0`, which is what the sweep's grid label holds for a sequence).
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
    starts = list(re.finditer(r"(?:^|(?<=\s))([A-Za-z_][\w.\-]*)=", label))
    out = {}
    for i, m in enumerate(starts):
        end = starts[i + 1].start() if i + 1 < len(starts) else len(label)
        out[m.group(1)] = parse_grid_value(label[m.end():end])
    return out
