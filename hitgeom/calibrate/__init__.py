"""Calibration: bilayer steady-state simulations over (s0, sigma), measured with
:mod:`hitgeom.measure`, stored as tidy tables with full provenance (docs/calibration.md).

::

    from hitgeom.calibrate import Campaign, calibrate
    table = calibrate(Campaign.from_toml("sim/calibration.toml"), "calibration/")
    table.aggregate        # one row per (s0, sigma)
"""

from .campaign import Campaign, RunSpec, run_id
from .runner import SIGNATURES, measure_state, run_calibration
from .sweep import calibrate, pending_runs, write_table
from .table import TABLE_FORMAT, CalibrationTable, aggregate, default_table_path

__all__ = ["SIGNATURES", "TABLE_FORMAT", "CalibrationTable", "Campaign", "RunSpec", "aggregate", "calibrate",
           "default_table_path", "measure_state", "pending_runs", "run_calibration", "run_id", "write_table"]
