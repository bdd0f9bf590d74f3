"""Design sweeps: the full product of grids over config keys, solved on any backend.

Notation
--------
A sweep over dotted config keys (``"arm.m2"``, ``"task.force"``, ...)
solves the main job (``gamma_21``, the efficiency optimum with and without
ECD, verified) at every point of the product of their grids; see
:mod:`ecd_opt.sweep.grid` (the points), :mod:`ecd_opt.sweep.table` (the
rows and files) and :mod:`ecd_opt.sweep.runner` (:func:`run_sweep`).
"""

from __future__ import annotations

from .grid import SweepPoint, expand_grid
from .runner import SweepProgress, SweepResult, run_sweep
from .table import RESULT_COLUMNS

__all__ = ["RESULT_COLUMNS", "SweepPoint", "SweepProgress", "SweepResult", "expand_grid",
           "run_sweep"]
