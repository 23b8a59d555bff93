"""A sweep's outputs: runs.csv, summary.csv and summary.h5 (`dobibs-sweep-summary`, format
versions 1 and 2), and the run records of its journals (docs/sweep-directory.md)."""

import csv
import math
import os
import re
import sys

from ._common import (InputError, attr, attrs_dict, decode, h5py_module, open_h5,
                      require_regular_file)
from .trace import load_trace

SUMMARY_FORMAT = "dobibs-sweep-summary"
SUMMARY_VERSIONS = (1, 2)
JOURNAL_MAGIC = b"dobibs-sweep-journal 1"
# Columns holding text, and columns holding counts or indices (read as integers).
STRING_COLUMNS = {"id", "scenario", "grid_label", "controller", "status", "reason"}
INTEGER_COLUMNS = {"index", "grid", "seed_index", "seed", "n", "failed", "samples", "steps",
                   "rhs_evals", "error_test_failures", "nonlinear_convergence_failures",
                   "restarts", "ticks", "ref_pairs", "grid_pairs"}
# Columns that are numbers (NaN allowed, written "nan"): a cell that is not one is an error.
FLOAT_COLUMNS = {"t_end", "rmse", "rmse_x", "rmse_y", "rmse_z", "max_error", "thrust_rms",
                 "torque_rms", "saturation_fraction", "rmse_mean", "rmse_std", "rmse_ci95",
                 "max_error_mean", "saturation_mean", "thrust_rms_mean", "torque_rms_mean",
                 "ref_diff_mean", "ref_diff_ci95", "ref_diff_p", "ref_diff_p_holm",
                 "grid_diff_mean", "grid_diff_ci95", "grid_diff_p", "grid_diff_p_holm"}
# Integer columns that cannot be negative (a seed is an unsigned 64-bit integer).
UNSIGNED_COLUMNS = {"seed"}
INT64_MAX = 2 ** 63 - 1
UINT64_MAX = 2 ** 64 - 1


class ColumnError(InputError, KeyError):
    """A column the table does not have (also a KeyError, as for a dict)."""

    def __str__(self):  # KeyError would quote the message
        return InputError.__str__(self)


class RowError(InputError, IndexError):
    """A row number out of range (also an IndexError, as for a list)."""


def _np():
    import numpy as np  # noqa: PLC0415
    return np


def _cell(where, name, i, lines):
    """Where cell i of a column is: "FILE:LINE: column 'x'" (a CSV, `lines` its rows' line
    numbers) or "WHERE: column 'x', row i"."""
    return f"{where}:{lines[i]}: column {name!r}" if lines else f"{where}: column {name!r}, row {i}"


def _integers(name, values, where, lines=None):
    """A column of counts, indices or seeds (str or number) as int64, or uint64 when a value needs
    it (seeds): each in [0, 2^64 - 1] (a negative one is refused, never wrapped); InputError
    naming the file, row and column for anything else (a fraction, text, a value beyond 64 bits)."""
    np = _np()
    out = []
    for i, v in enumerate(values):
        if isinstance(v, str):
            t = v.strip()
            ok = re.fullmatch(r"-?\d+", t) is not None
            n = int(t) if ok else None
        elif isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and float(v).is_integer():
            ok, n = True, int(v)
        else:
            ok, n = False, None
        if not ok:
            raise InputError(f"{_cell(where, name, i, lines)}: expected an integer in [0, 2^64 - 1] "
                             f"(a count, index or seed), got {v!r}")
        if n < 0:
            raise InputError(f"{_cell(where, name, i, lines)}: expected a non-negative integer in "
                             f"[0, 2^64 - 1] (a count, index or seed), got {v!r}")
        if n > UINT64_MAX:
            raise InputError(f"{_cell(where, name, i, lines)}: {v!r} does not fit in 64 bits "
                             "(expected an integer in [0, 2^64 - 1])")
        out.append(n)
    dtype = np.uint64 if out and max(out) > INT64_MAX else np.int64
    return np.array(out, dtype=dtype)


def _number(v):
    """A float from a cell: "" is NaN (no value), "nan"/"inf" as written; None when not a number."""
    if isinstance(v, bool):
        return None
    if isinstance(v, str):
        t = v.strip()
        if t == "":
            return math.nan
        v = t
    try:
        return float(v)
    except (TypeError, ValueError, OverflowError):
        return None


def _floats(name, values, where, lines=None):
    """A column of numbers ("" and "nan" are NaN); InputError at the first cell that is not one."""
    np = _np()
    out = np.empty(len(values), dtype=float)
    for i, v in enumerate(values):
        x = _number(v)
        if x is None:
            raise InputError(f"{_cell(where, name, i, lines)}: expected a number, got {v!r}")
        out[i] = x
    return out


def _column(name, values, where, lines=None):
    """One column as a numpy array: str (object), integer or float by the column's name. A cell
    that does not fit its column is an InputError naming the file, line (or row) and column. A
    column the reader does not know (a grid value) is float when every cell is a number, text
    otherwise (a grid axis of strings or mappings)."""
    np = _np()
    if name in STRING_COLUMNS:
        return np.array([decode(v) for v in values], dtype=object)
    if name in INTEGER_COLUMNS:
        return _integers(name, values, where, lines)
    if name in FLOAT_COLUMNS:
        return _floats(name, values, where, lines)
    try:
        return _floats(name, values, where, lines)
    except InputError:
        return np.array([decode(v) for v in values], dtype=object)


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
                raise ColumnError(f"{self.source}: no column {key!r} (have: {', '.join(self.columns)})")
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
        if isinstance(i, bool) or not isinstance(i, int) and not hasattr(i, "__index__"):
            raise RowError(f"{self.source}: a row number is an integer, got {i!r}")
        if not -self._n <= int(i) < self._n:
            raise RowError(f"{self.source}: no row {i} (the table has {self._n})")
        return {k: (v[i] if v.dtype == object else v[i].item()) for k, v in self.columns.items()}

    def grid_keys(self):
        """The grid-value columns (between grid_label and controller): one per grid key, or
        key[i] per component of a list-valued key. [] for summaries of format version 1."""
        names = list(self.columns)
        if "grid_label" not in names or "controller" not in names:
            return []
        return names[names.index("grid_label") + 1:names.index("controller")]

    def where(self, **equal):
        """The rows whose columns equal the given values, e.g. where(scenario="paper", grid=0)."""
        np = _np()
        keep = np.ones(self._n, dtype=bool)
        for k, want in equal.items():
            col = self[k]
            keep &= np.array([x == want for x in col], dtype=bool) if col.dtype == object \
                else np.asarray(col == want, dtype=bool)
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
            reader = csv.reader(fh)
            rows, lines = [], []
            for r in reader:
                if r:
                    rows.append(r)
                    lines.append(reader.line_num)
    except OSError as e:
        raise InputError(f"{path}: cannot be read ({e.strerror or e})") from e
    except UnicodeDecodeError as e:
        raise InputError(f"{path}: not valid UTF-8 text ({e.reason} at byte {e.start})") from e
    except csv.Error as e:
        raise InputError(f"{path}: not a CSV table ({e})") from e
    if not rows:
        raise InputError(f"{path}: empty file, expected a CSV header")
    header, body, lines = rows[0], rows[1:], lines[1:]
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise InputError(f"{path}:1: duplicate column {dup!r} (it appears more than once)")
    if any("\x00" in name for name in header):
        raise InputError(f"{path}:1: a NUL byte in the header")
    for lineno, r in zip(lines, body):
        if len(r) != len(header):
            raise InputError(f"{path}:{lineno}: expected {len(header)} fields, got {len(r)}")
        for name, cell in zip(header, r):
            if "\x00" in cell:  # the sweep never writes one; text after it would be lost
                raise InputError(f"{path}:{lineno}: column {name!r}: a NUL byte in {cell!r}")
    cols = {name: _column(name, [r[i] for r in body], path, lines) for i, name in enumerate(header)}
    return Table(cols, units, path)


def read_summary_h5(path):
    """summary.h5 as (root attributes, {group name: Table})."""
    h5py = h5py_module()
    with open_h5(path, SUMMARY_FORMAT) as f:
        attrs = attrs_dict(f)
        version = attrs.get("format_version")
        if version not in SUMMARY_VERSIONS:
            raise InputError(f"{path}: format_version {version!r}; this reader knows "
                             f"{', '.join(map(str, SUMMARY_VERSIONS))}")
        tables = {}
        for group, g in f.items():
            if not isinstance(g, h5py.Group):
                continue
            cols, units = {}, {}
            # The table's column order (format 2 keeps it in the group's `columns` attribute;
            # HDF5 itself lists the datasets by name).
            order = attr(g, "columns")
            order = list(order) if isinstance(order, list) and set(order) == set(g.keys()) else list(g.keys())
            for name in order:
                ds = g[name]
                where = f"{path}: /{group}/{name}"
                if not isinstance(ds, h5py.Dataset) or ds.ndim != 1:
                    raise InputError(f"{where}: expected a 1-D dataset (a table column)")
                try:
                    raw = ds[()]
                except (OSError, TypeError, ValueError) as e:
                    raise InputError(f"{where}: cannot be read ({e})") from e
                values = [decode(v) for v in raw] if raw.dtype.kind in "OSU" else raw.tolist()
                cols[name] = _column(name, values, f"{path}: /{group}")
                units[name] = attr(ds, "units", "")
            try:
                tables[group] = Table(cols, units, f"{path}: /{group}")
            except InputError as e:
                lengths = {n: len(c) for n, c in cols.items()}
                raise InputError(f"{e} ({lengths})") from None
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


# --- the journals ---------------------------------------------------------------------------

def _fnv1a(data):
    h = 0xcbf29ce484222325
    for byte in data:
        h = ((h ^ byte) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def _unescape(field):
    out, i = [], 0
    while i < len(field):
        c = field[i]
        if c == "\\" and i + 1 < len(field):
            n = field[i + 1]
            out.append({"t": "\t", "n": "\n", "r": "\r"}.get(n, n))
            i += 2
        else:
            out.append(c)
            i += 1
    return "".join(out)


def _read_entries(fh, path, records, problems, fields_box):
    """The entries of an open journal after its first line (see read_journals)."""
    session = None
    for no, raw in enumerate(fh, start=2):
        if not raw.endswith(b"\n"):
            break  # the torn last line of a killed process
        line = raw[:-1]
        body, _, sum_hex = line.rpartition(b"\t")
        if sum_hex != b"%016x" % _fnv1a(body):
            if problems is not None:
                problems.append(f"{path}:{no}: checksum mismatch (damaged or edited)")
            continue
        try:
            parts = [_unescape(p) for p in body.decode("utf-8").split("\t")]
        except UnicodeDecodeError:
            if problems is not None:
                problems.append(f"{path}:{no}: not UTF-8")
            continue
        kind, f = parts[0], parts[1:]
        if kind == "S":
            session = dict(p.split("=", 1) for p in f if "=" in p)
            if session.get("format") != "1":
                raise InputError(f"{path}:{no}: a session of journal format "
                                 f"{session.get('format')!r}; this reader knows 1")
            continue
        if kind != "R":
            continue
        if session is None or "fields" not in session:
            if problems is not None:
                problems.append(f"{path}:{no}: a record before any session header")
            continue
        names_ = session["fields"].split(",")
        if len(f) != len(names_):
            if problems is not None:
                problems.append(f"{path}:{no}: {len(f)} fields, the session lists {len(names_)}")
            continue
        if fields_box[0] is None:
            fields_box[0] = names_
        elif names_ != fields_box[0]:
            raise InputError(f"{path}:{no}: a session with other record fields than the "
                             "journals before it (two code versions); merge them with dobibs-sim")
        row = dict(zip(names_, f))
        try:
            index = int(row["index"])
        except (KeyError, ValueError):
            if problems is not None:
                problems.append(f"{path}:{no}: no run index")
            continue
        row["code_version"] = session.get("code_version", "")
        row["shard"] = session.get("shard", "")
        records.setdefault(index, (row, f"{path}:{no}"))


def read_journals(sweep_dir, problems=None):
    """The run records of a sweep directory's journals (DIR/journal/*.journal,
    docs/sweep-directory.md) as a `Table`, one row per run in index order: the first record of
    each run whose line is whole and whose checksum holds. Torn last lines (a process killed while
    appending) are skipped; other bad lines are skipped too and, when `problems` is a list,
    described in it ("FILE:LINE: why"). The columns are an R entry's fields plus `code_version`
    and `shard` of its session. This reader cannot check configuration hashes (they need the
    resolved scenarios): `dobibs-sim merge` does, and its runs.csv is the checked table."""
    jdir = os.path.join(str(sweep_dir), "journal")
    if not os.path.isdir(jdir):
        raise InputError(f"{jdir}: no such directory (is {sweep_dir} a sweep output directory "
                         "of dobibs-sim with journals?)")
    names = sorted(n for n in os.listdir(jdir) if n.endswith(".journal") and not n.startswith("."))
    records, fields = {}, None
    for name in names:
        path = os.path.join(jdir, name)
        try:
            fh = open(path, "rb")
        except OSError as e:
            raise InputError(f"{path}: cannot be read ({e.strerror or e})") from e
        with fh:
            first = fh.readline()
            if not first:
                continue  # created, nothing written yet
            if first.rstrip(b"\n") != JOURNAL_MAGIC or not first.endswith(b"\n"):
                raise InputError(f"{path}:1: not a sweep journal (expected {JOURNAL_MAGIC.decode()!r})")
            box = [fields]
            _read_entries(fh, path, records, problems, box)
            fields = box[0]
    order = sorted(records)
    cols = {}
    for name in (fields or []) + ["code_version", "shard"]:
        values = [records[i][0][name] for i in order]
        if name in ("config_hash", "code_version", "shard"):
            np = _np()
            cols[name] = np.array(values, dtype=object)
        else:
            cols[name] = _column(name, values, jdir)
    return Table(cols, {}, jdir)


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
