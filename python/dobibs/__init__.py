"""dobibs-sim from Python: run scenarios in process, fly controllers written in Python, read
and animate traces (docs/python.md, docs/hdf5-layout.md, docs/guide.md).

    import dobibs
    tr = dobibs.run("configs/paper/dob_ibs.yaml", seed=1, set={"duration": 10})
    tr = dobibs.load_trace("out/run.h5")
    tr["state/position"], tr.units["state/position"]      # (N, 3) array, "m"
    sw = dobibs.load_sweep("results/table1")
    sw.aggregates.where(controller="DOB-IBS")["rmse_mean"]
"""

from ._common import InputError, MissingError, config_number, decode, is_number
from .sweep import (ColumnError, RowError, Sweep, Table, load_sweep, parse_grid_label,
                    parse_grid_value, read_csv, read_journals, read_summary_h5)
from .controller import Controller, ControllerError, Reference, State
from .simulate import dump_config, eval_controller, run, sweep, validate, verify
from .trace import Trace, load_trace


def __getattr__(name):
    # dobibs.ConfigError / OutputError come from the extension module (built by CMake).
    if name in ("ConfigError", "OutputError"):
        from .simulate import _core  # noqa: PLC0415
        return getattr(_core(), name)
    if name in ("animate", "render_frame", "frame_times"):
        from . import animation  # noqa: PLC0415 - needs matplotlib
        return getattr(animation, name)
    raise AttributeError(f"module 'dobibs' has no attribute {name!r}")

__version__ = "0.1.0"
__all__ = ["Controller", "ControllerError", "Reference", "State", "animate", "dump_config", "render_frame",
           "eval_controller", "run", "sweep", "validate", "verify", "ColumnError", "InputError", "MissingError",
           "RowError", "Sweep", "Table", "Trace", "config_number", "decode", "is_number",
           "load_sweep", "load_trace", "parse_grid_label", "parse_grid_value", "read_csv",
           "read_journals", "read_summary_h5"]
