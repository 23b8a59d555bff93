"""Readers for dobibs-sim outputs (docs/hdf5-layout.md, docs/guide.md).

    import dobibs
    tr = dobibs.load_trace("out/run.h5")
    tr["state/position"], tr.units["state/position"]      # (N, 3) array, "m"
    sw = dobibs.load_sweep("results/table1")
    sw.aggregates.where(controller="DOB-IBS")["rmse_mean"]
"""

from ._common import InputError, config_number, decode, is_number
from .sweep import (ColumnError, RowError, Sweep, Table, load_sweep, parse_grid_label,
                    parse_grid_value, read_csv, read_journals, read_summary_h5)
from .trace import Trace, load_trace

__version__ = "0.1.0"
__all__ = ["ColumnError", "InputError", "RowError", "Sweep", "Table", "Trace", "config_number",
           "decode", "is_number", "load_sweep", "load_trace", "parse_grid_label", "parse_grid_value",
           "read_csv", "read_journals", "read_summary_h5"]
