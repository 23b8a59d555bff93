"""What the repository's figure and table scripts share besides reading: exit codes, controller
colours, matplotlib set-up and atomic output files (a temporary file next to the target, then a
rename). matplotlib (Debian python3-matplotlib) is needed only by `pyplot()`."""

import os
import sys
import tempfile

from ._common import InputError, require_replaceable_output

# One colour per controller, the same in every figure (matplotlib's tab10 colours).
CONTROLLER_COLORS = {
    "BS": "#d62728",       # red
    "DOB-BS": "#ff7f0e",   # orange
    "IBS": "#1f77b4",      # blue
    "DOB-IBS": "#2ca02c",  # green
}
_EXTRA_COLORS = ["#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"]


def run_main(main):
    """Call main() and exit with its status; InputError gives exit 2, Ctrl-C exit 130, and what
    was printed to stdout that did not all get there (a full disk, a closed pipe) exit 4, as
    dobibs-sim does."""
    prog = os.path.basename(sys.argv[0])
    try:
        status = main()
        sys.stdout.flush()
    except InputError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        status = 2
    except KeyboardInterrupt:
        status = 130
    except OSError as e:
        if e.errno is None or getattr(e, "filename", None) is not None:
            raise  # not a failed write of stdout: a bug to report
        print(f"{prog}: error: cannot write the output to stdout ({e.strerror or e})", file=sys.stderr)
        status = 4
        # Nothing more can reach stdout: let the interpreter's exit not try again.
        try:
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115
        except OSError:
            pass
    sys.exit(status or 0)


def controller_color(name, index=0):
    return CONTROLLER_COLORS.get(name, _EXTRA_COLORS[index % len(_EXTRA_COLORS)])


def _write_atomic(path, mode, write):
    """Call write(file) on a temporary file next to `path` (opened with `mode`), then rename it
    onto `path`; the temporary file is removed on any failure."""
    require_replaceable_output(path)
    try:
        d = os.path.dirname(os.path.abspath(path))
        os.makedirs(d, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=d, prefix=f".{os.path.basename(path)}.tmp.")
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
    supported = fig.canvas.get_supported_filetypes()
    if fmt not in supported:
        raise InputError(f"{path}: unknown figure format {fmt!r} (from the file name); expected "
                         f"one of: {', '.join(sorted(supported))}")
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


# The scripts use these through this module too (`from dobibs import scripting as dh`).
from ._common import config_number, is_number  # noqa: E402,F401
