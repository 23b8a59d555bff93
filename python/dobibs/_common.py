"""Shared pieces of the readers: the error type, HDF5 string decoding, a small YAML value reader."""

import math
import os
import re
import stat


class InputError(Exception):
    """A file that is missing or is not what the reader expects (the message names the file)."""


class MissingError(InputError, KeyError):
    """A dataset, column or key that is not there: an InputError (the message names the file
    and the field), and a KeyError, so that `name in obj`, `obj.get(name)` keep working."""

    def __str__(self):
        return str(self.args[0]) if self.args else ""


def h5py_module():
    """The h5py module, or InputError saying how to get it."""
    try:
        import h5py  # noqa: PLC0415
    except ImportError as e:  # pragma: no cover - depends on the installation
        raise InputError(f"{e}; install h5py (Debian: python3-h5py) or use /usr/bin/python3") from e
    return h5py


_INPUTS = set()  # (device, inode) of every file read through require_regular_file


def require_regular_file(path, expected):
    """InputError unless `path` is a regular file (HDF5 would block on a FIFO, read a device).
    The file is noted as an input: the package's writers refuse to replace it."""
    try:
        st = os.stat(path)
    except OSError as e:
        raise InputError(f"{path}: {e.strerror or e} (expected {expected})") from e
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"{path}: is a directory, expected {expected}")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"{path}: not a regular file (a named pipe, device or socket cannot be "
                         f"read; expected {expected})")
    _INPUTS.add((st.st_dev, st.st_ino))


# What `dobibs-sim sweep` writes in its output directory (the one holding sweep.origin): a
# script's output never takes one of these names there, nor goes under these directories.
SWEEP_FILES = ("sweep.origin", "sweep.sbatch", "sweep.lock", "runs.csv", "summary.csv",
               "summary.md", "summary.h5")
SWEEP_DIRS = ("journal", "runs", "traces", "shards", "slurm")


def _sweep_owned(path):
    """The sweep output directory that owns `path`, or None."""
    p = os.path.abspath(path)
    d, name = os.path.split(p)
    if name in SWEEP_FILES and os.path.isfile(os.path.join(d, "sweep.origin")):
        return d
    head = d
    while True:
        parent, part = os.path.split(head)
        if part in SWEEP_DIRS and os.path.isfile(os.path.join(parent, "sweep.origin")):
            return parent
        if parent == head:
            return None
        head = parent


def require_replaceable_output(path):
    """InputError unless `path` is new or a regular file this process did not read: an output
    never replaces a symlink, FIFO, device, directory or an input (the rule of dobibs-sim), nor
    a file of a sweep's output directory (SWEEP_FILES, SWEEP_DIRS)."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        _require_not_sweep_owned(path)
        return
    except OSError as e:
        raise InputError(f"cannot write {path}: {e.strerror or e}") from e
    if stat.S_ISLNK(st.st_mode):
        raise InputError(f"cannot write {path}: the path is a symbolic link; refusing to replace it")
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"cannot write {path}: the path is a directory")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"cannot write {path}: not a regular file (a named pipe, device or "
                         "socket); refusing to replace it")
    if (st.st_dev, st.st_ino) in _INPUTS:
        raise InputError(f"cannot write {path}: this is a file the command read as input; "
                         "refusing to overwrite it")
    _require_not_sweep_owned(path)


def _require_not_sweep_owned(path):
    owner = _sweep_owned(path)
    if owner is not None:
        raise InputError(f"cannot write {path}: {owner} is a sweep output directory and this name "
                         "belongs to the sweep's own files (choose another name)")


def open_h5(path, expected_format):
    """Open `path` read-only and check its root `format` attribute; returns the h5py.File."""
    h5py = h5py_module()
    require_regular_file(path, f"an HDF5 file ({expected_format})")
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise InputError(f"{path}: cannot read as HDF5 ({e})") from e
    try:
        fmt = attr(f, "format")
    except BaseException:
        f.close()
        raise
    if fmt != expected_format:
        f.close()
        raise InputError(f"{path}: format is {fmt!r}, expected {expected_format!r}")
    return f


def decode(value):
    """An HDF5 string as str: accepts str, bytes (fixed-length or h5py < 3 vlen), numpy scalars."""
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if hasattr(value, "item") and not isinstance(value, str):
        value = value.item()
        if isinstance(value, bytes):
            return value.decode("utf-8")
    return str(value)


def _where(obj, name):
    """"FILE: attribute NAME of /GROUP" for messages."""
    try:
        return f"{obj.file.filename}: attribute {name!r} of {obj.name}"
    except Exception:  # noqa: BLE001 -- a closed or odd object: name the attribute only
        return f"attribute {name!r}"


def attr(obj, name, default=None):
    """Attribute `name` of an h5py object (strings decoded, scalars as Python numbers).

    InputError (naming the file and the attribute) when it cannot be read or decoded."""
    try:
        if name not in obj.attrs:
            return default
        v = obj.attrs[name]
        if isinstance(v, (bytes, str)) or (hasattr(v, "dtype") and v.dtype.kind in "OSU" and v.ndim == 0):
            return decode(v)
        if hasattr(v, "ndim") and v.ndim == 0:
            return v.item()
        if hasattr(v, "dtype") and v.dtype.kind in "OS":
            return [decode(x) for x in v]
        return v
    except UnicodeDecodeError as e:
        raise InputError(f"{_where(obj, name)}: not valid UTF-8 text ({e.reason} at byte {e.start})") from e
    except (OSError, TypeError, ValueError) as e:
        raise InputError(f"{_where(obj, name)}: cannot be read ({e})") from e


def attrs_dict(obj):
    """All attributes of an h5py object, decoded as by `attr`."""
    return {k: attr(obj, k) for k in obj.attrs}


def is_number(x):
    """A finite int or float (not a bool)."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def config_number(config_yaml, section, key):
    """A number `key` directly under the top-level `section:` of a dumped scenario, or None.

    A deliberately small reader for the block-style YAML that `dump-config` writes (two-space
    indentation), for when PyYAML is not installed; `Trace.config_value` uses PyYAML if it can.
    """
    m = re.search(rf"^{re.escape(section)}:\s*\n((?:[ \t]+.*\n?)*)", config_yaml or "", re.M)
    if not m:
        return None
    k = re.search(rf"^  {re.escape(key)}:\s*([-+0-9.eE]+|\.?inf|nan)\s*$", m.group(1), re.M)
    try:
        return float(k.group(1)) if k else None
    except ValueError:
        return None
