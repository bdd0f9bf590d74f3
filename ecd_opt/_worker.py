"""Worker-side task functions and the per-process cache of built problems (private).

Notation
--------
A *structural key* is the part of a config that decides what CasADi
builds: the harmonics ``m``, the quadrature nodes ``N`` and ``t_b / T``
(``tb_fraction``) for the NLPs (plus the build-time ``[solve]`` settings of
the efficiency NLP: ``fine_factor``, ``max_refinements``, ``tol``,
``max_iter``), and for the batch evaluator also the arm, the task and
the force, which it bakes in as constants. Everything else (arm, force,
drive, bounds, ``gamma``, seeds) enters a solve as NLP parameters or bounds.

The functions here run in worker processes (local processes or Dask
workers, :mod:`ecd_opt.parallel`) and in this process for the serial
backend. They receive plain, picklable tasks (configs as
:meth:`Config.to_dict`) and return plain results; no CasADi object crosses
the wire.

The per-process cache
---------------------
``_BUILT`` maps a structural key to what was built for it (the arm model,
an :class:`~ecd_opt.efficiency.problem.EfficiencyProblem`, a
:class:`~ecd_opt.gamma.GammaProblem`, a
:class:`~ecd_opt.batch.BatchEvaluator`), so a worker builds each once and
re-solves it for every task with the same key. It is deliberately the one
module-level cache of the package, kept here, on the worker side: in a
worker process it lives as long as the worker; in the parent (serial
backend) it holds at most :data:`MAX_ENTRIES` entries (least recently used
dropped first) and :func:`clear_cache` empties it. Library code outside this
module never reads it.
"""

from __future__ import annotations

import dataclasses
import os
import socket
import time
import warnings
from collections import OrderedDict
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from .config.core import Config

if TYPE_CHECKING:
    from ._helper import AfterNext
    from .batch import BatchEvaluator
    from .efficiency.problem import EfficiencyProblem, EfficiencyResult
    from .gamma import GammaProblem
    from .model import ArmModel

__all__ = ["BlockResult", "BlockTask", "PointTask", "build_count", "cached", "clear_cache",
           "dataset_block", "efficiency_problem", "gamma_problem", "helper_solve",
           "helper_warm", "solve_point", "worker_name"]

#: at most this many built objects are kept per process
MAX_ENTRIES = 16

_BUILT: OrderedDict[Hashable, Any] = OrderedDict()
_BUILDS: dict[str, int] = {}

_B = TypeVar("_B")


def cached(key: Hashable, build: Callable[[], _B]) -> _B:
    """The object built for ``key`` in this process, building it on first use."""
    if key in _BUILT:
        _BUILT.move_to_end(key)
        out: _B = _BUILT[key]
        return out
    obj = build()
    _BUILT[key] = obj
    kind = str(key[0]) if isinstance(key, tuple) and key else str(key)
    _BUILDS[kind] = _BUILDS.get(kind, 0) + 1
    while len(_BUILT) > MAX_ENTRIES:
        _BUILT.popitem(last=False)
    return obj


def clear_cache() -> None:
    """Forget everything built in this process (and the build counts)."""
    _BUILT.clear()
    _BUILDS.clear()


def build_count(kind: str) -> int:
    """How often objects of ``kind`` (``"efficiency"``, ``"gamma"``, ...) were built here."""
    return _BUILDS.get(kind, 0)


def worker_name() -> str:
    """``host:pid`` of this process."""
    return f"{socket.gethostname()}:{os.getpid()}"


def arm_model() -> ArmModel:
    """The arm's CasADi Functions (no parameters: one per process)."""
    from .model import build_arm_model

    return cached(("model",), build_arm_model)


def efficiency_key(config: Config) -> tuple[Any, ...]:
    """Structural key of the efficiency NLP of ``config``."""
    st = config.solve
    return ("efficiency", config.fourier.harmonics, config.quadrature.points,
            config.task.tb_fraction, st.fine_factor, st.max_refinements, st.tol, st.max_iter,
            config.springs.mode == "codesign")


def efficiency_problem(config: Config) -> EfficiencyProblem:
    """The efficiency NLP for ``config``'s structural key, built once per process.

    Solve it with ``solve(gamma, config=config)``: arm, task, force, drive
    and bounds are parameters of the built NLP.
    """
    from .efficiency.problem import EfficiencyProblem

    return cached(efficiency_key(config),
                  lambda: EfficiencyProblem.build(config, model=arm_model()))


def gamma_problem(config: Config) -> GammaProblem:
    """The (free) gamma NLP for ``config``'s harmonics, nodes and ``tb_fraction``."""
    from .gamma import GammaProblem

    key = ("gamma", config.fourier.harmonics, config.quadrature.points, config.task.tb_fraction)
    return cached(key, lambda: GammaProblem.build(
        harmonics=config.fourier.harmonics, points=config.quadrature.points,
        tb_fraction=config.task.tb_fraction, model=arm_model()))


def helper_warm(config: Config, plots: bool) -> AfterNext | None:
    """The job helper's first task (:mod:`ecd_opt._helper`): build ``config``'s problem.

    With ``plots`` the plotting modules (0.4 s to import, drawing with Agg)
    are imported after the next task, the solve without ECD, has been
    answered: while the caller re-solves from its ECD optimum, not while it
    waits for that answer.
    """
    from ._helper import AfterNext

    efficiency_problem(config)
    return AfterNext(None, _import_plotting) if plots else None


def _import_plotting() -> None:
    import matplotlib

    matplotlib.use("Agg")
    from . import plotting  # noqa: F401 - imported now, used by a later task


def helper_solve(config: Config, gamma: float, kwargs: dict[str, Any]
                 ) -> tuple[EfficiencyResult, float]:
    """``efficiency_problem(config).solve(gamma, config=config, **kwargs)`` and its seconds.

    Runs in the job helper; convergence warnings are the caller's to judge
    from the result (as :func:`ecd_opt.job.run_job` does).
    """
    from .errors import ConvergenceWarning

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        res = efficiency_problem(config).solve(gamma, config=config, **kwargs)
    return res, time.perf_counter() - t0


def batch_evaluator(config: Config, threads: int | None) -> BatchEvaluator:
    """The batch evaluator of ``config`` (arm, task, nodes, chunk, compile) with ``threads``."""
    from .batch import BatchEvaluator

    d = config.to_dict()
    key = ("batch", repr([d[t] for t in ("arm", "task", "fourier", "quadrature")]),
           config.classify.chunk, config.classify.compile, threads)
    return cached(key, lambda: BatchEvaluator.from_config(
        config, model=arm_model(), chunk=config.classify.chunk,
        compile=config.classify.compile, threads=threads))


# -- tasks -------------------------------------------------------------------------------


@dataclass(frozen=True)
class PointTask:
    """One sweep point: its grid index, swept values and full config (plain data)."""

    index: int
    values: dict[str, Any]
    config: dict[str, Any]


def solve_point(task: PointTask) -> dict[str, Any]:
    """Solve one sweep point with the package's main job; never raises.

    The point's Ipopt starts run serially (``solve.workers = 1``): the
    backend already runs one point per core.

    Returns the point's row (:func:`ecd_opt.sweep.table.point_row`); an
    exception becomes a row with ``status = "error"`` and its message.
    """
    from .job import run_job
    from .sweep.table import error_row, point_row

    t0 = time.perf_counter()
    try:
        cfg = Config.from_dict(task.config)
        # the backend runs points in parallel: each point's starts run in its own worker
        cfg = dataclasses.replace(cfg, solve=dataclasses.replace(cfg.solve, workers=1))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            gp = gamma_problem(cfg) if cfg.solve.gamma is None else None
            job = run_job(cfg, model=arm_model(), problem=efficiency_problem(cfg),
                          gamma_problem=gp)
        return point_row(task.index, task.values, job, seconds=time.perf_counter() - t0,
                         worker=worker_name())
    except Exception as exc:  # noqa: BLE001 - a failed point is a row, never a crash
        return error_row(task.index, task.values, exc, seconds=time.perf_counter() - t0,
                         worker=worker_name())


@dataclass(frozen=True)
class BlockTask:
    """Rows ``[start, stop)`` of a classification dataset (plain data).

    The features of those rows are regenerated on the worker from the
    dataset's seed (:func:`ecd_opt.classify.dataset.sample_block`), so only
    the seed and the row range cross the wire.
    """

    config: dict[str, Any]
    start: int
    stop: int
    threads: int | None = 1


@dataclass(frozen=True)
class BlockResult:
    """The averages of one block and whether the worker's evaluator ran compiled C."""

    averages: np.ndarray  # (stop - start, 3): phi12_avg, E1_avg, E2_avg
    compiled: bool


def dataset_block(task: BlockTask) -> BlockResult:
    """``phi12_avg, E1_avg, E2_avg`` of the task's rows, ``(stop - start, 3)``."""
    from .classify.dataset import sample_block

    cfg = Config.from_dict(task.config)
    ev = batch_evaluator(cfg, task.threads)
    X = sample_block(cfg.classify, ev.n_features - 1, task.start, task.stop)
    return BlockResult(averages=ev.evaluate_array(X), compiled=bool(ev.compiled))
