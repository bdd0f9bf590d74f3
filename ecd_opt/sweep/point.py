"""One sweep point as a worker task: its config in, its row out (plain data both ways).

Notation
--------
A :class:`PointTask` carries a point's grid index, its swept values and its
full config (:meth:`~ecd_opt.config.core.Config.to_dict`); :func:`solve_point`
runs the main job (:func:`ecd_opt.job.run_job`) on it in whatever process
the backend chose (:mod:`ecd_opt.parallel`) and returns the point's row
(:func:`ecd_opt.sweep.table.point_row`). No CasADi object crosses the wire:
the worker builds the arm model, the efficiency NLP and the gamma NLP once
per structural key (:mod:`ecd_opt._cache`) and re-solves them for every
point with the same key.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from dataclasses import dataclass
from typing import Any

from .._cache import worker_name
from ..config.core import Config
from ..efficiency.problem import shared_problem
from ..gamma import shared_gamma_problem
from ..job import run_job
from ..model import shared_model
from .table import error_row, point_row

__all__ = ["PointTask", "solve_point"]


@dataclass(frozen=True)
class PointTask:
    """One sweep point: its grid index, swept values and full config (plain data); ``chain``
    when some point of the sweep is a chain (its row gets the chain columns)."""

    index: int
    values: dict[str, Any]
    config: dict[str, Any]
    chain: bool = False  # the sweep has chains: the row gets their columns


def solve_point(task: PointTask) -> dict[str, Any]:
    """Solve one sweep point with the package's main job; never raises.

    The point's Ipopt starts run serially (``solve.workers = 1``): the
    backend already runs one point per core.

    Returns the point's row (:func:`ecd_opt.sweep.table.point_row`); an
    exception becomes a row with ``status = "error"`` and its message.
    """
    t0 = time.perf_counter()
    try:
        cfg = Config.from_dict(task.config)
        # the backend runs points in parallel: each point's starts run in its own worker
        cfg = dataclasses.replace(cfg, solve=dataclasses.replace(cfg.solve, workers=1))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            two = cfg.n_links == 2  # a chain's gamma_21 is run_job's own (its interface 12)
            gp = shared_gamma_problem(cfg) if cfg.solve.gamma is None and two else None
            job = run_job(cfg, model=shared_model(cfg.n_links), problem=shared_problem(cfg),
                          gamma_problem=gp, periods=0)  # no eta_T figure per point
        return point_row(task.index, task.values, job, seconds=time.perf_counter() - t0,
                         worker=worker_name(), chain=task.chain)
    except Exception as exc:  # noqa: BLE001 - a failed point is a row, never a crash
        return error_row(task.index, task.values, exc, seconds=time.perf_counter() - t0,
                         worker=worker_name())
