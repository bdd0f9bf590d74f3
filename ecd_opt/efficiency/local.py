"""The local stage of the efficiency solve: Ipopt from every start, serially or in processes.

Notation
--------
A *task* is one Ipopt start ``(x0, lbx, ubx, lbg, ubg)`` (and, for a
continuation's padded start, the multipliers of the optimum it pads) of one
solver with one parameter vector ``p``. :func:`solve_local` returns the outcomes in
start order, so the result does not depend on how many workers ran them,
with one :class:`~ecd_opt.result.StartRecord` per start.

MUMPS inside Ipopt is not thread-safe, so the starts run in processes,
started like every local worker of the package
(:data:`ecd_opt.parallel.START_METHOD`, ``spawn``). Each worker receives the
solver once at start-up (a CasADi Function pickles through its
serialisation, about a millisecond to restore, against seconds to rebuild
the NLP with its exact Hessian) and keeps it for all its tasks; the
process-local holder below is that worker's copy, never used in the parent.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._nlp import NlpOutcome, NlpSolver
from ..parallel import START_METHOD
from ..result import StartRecord
from ._epigraph import EpigraphNlp
from .instance import SolveInstance
from .starts import StartSet

__all__ = ["LocalSolves", "Task", "solve_local", "solve_starts"]



@dataclass(frozen=True)
class Task:
    """One Ipopt start: the start vector, the bounds and (optionally) warm multipliers.

    Attributes
    ----------
    x0, lbx, ubx, lbg, ubg : ndarray
        Start vector and bounds of ``x`` and ``g``.
    lam_x0, lam_g0 : ndarray or None
        Multipliers to start from (used by NLPs with ``warm_start_init_point``).
    """

    x0: NDArray[np.float64]
    lbx: NDArray[np.float64]
    ubx: NDArray[np.float64]
    lbg: NDArray[np.float64]
    ubg: NDArray[np.float64]
    lam_x0: NDArray[np.float64] | None = None
    lam_g0: NDArray[np.float64] | None = None


_WORKER: dict[str, Any] = {}  # the worker process's own solver (set by _init)


@dataclass(frozen=True)
class LocalSolves:
    """Ipopt's outcome from every start, on the NLP of one level.

    Attributes
    ----------
    nlp : EpigraphNlp
        The NLP solved.
    level : int
        Its refinement level.
    outcomes : tuple of NlpOutcome
        In start order.
    records : tuple of StartRecord
        One per start (its origin, period, status, node ``eta``, time).
    """

    nlp: EpigraphNlp
    level: int
    outcomes: tuple[NlpOutcome, ...]
    records: tuple[StartRecord, ...]


def solve_local(inst: SolveInstance, starts: StartSet, level: int, workers: int = 1
                ) -> LocalSolves:
    """Ipopt from every start of ``starts`` on the NLP at ``level`` (in ``workers`` processes)."""
    nlp = inst.nlp(level)
    lbx, ubx, lbg, ubg = inst.bounds(nlp)
    warm = starts.multipliers or (None,) * len(starts.points)
    tasks = [Task(inst.x0(nlp, z0, T0), lbx, ubx, lbg, ubg,
                  *((None, None) if lam is None else lam))
             for (z0, T0), lam in zip(starts.points, warm)]
    outcomes = solve_starts(nlp.solver, inst.par, tasks, workers)
    records = tuple(StartRecord(
        index=k, T0=float(T0), success=bool(o.success), status=o.status, message=o.message,
        eta_nodes=float(1.0 / o.f) if o.f > 0 else float("nan"),
        T=float(o.x[nlp.n_free]), iterations=o.iterations, seconds=o.seconds,
        origin=starts.origins[k]) for k, (o, (_, T0)) in enumerate(zip(outcomes, starts.points)))
    return LocalSolves(nlp=nlp, level=level, outcomes=tuple(outcomes), records=records)


def _init(solver: NlpSolver, p: NDArray[np.float64]) -> None:
    _WORKER["solver"], _WORKER["p"] = solver, p


def _run(task: Task) -> NlpOutcome:
    return _solve(_WORKER["solver"], _WORKER["p"], task)


def _solve(solver: NlpSolver, p: NDArray[np.float64], task: Task) -> NlpOutcome:
    return solver.solve(task.x0, p=p, lbx=task.lbx, ubx=task.ubx, lbg=task.lbg, ubg=task.ubg,
                        lam_x0=task.lam_x0, lam_g0=task.lam_g0)


def solve_starts(solver: NlpSolver, p: NDArray[np.float64], tasks: Sequence[Task],
                 workers: int = 1) -> list[NlpOutcome]:
    """Solve every task; ``workers > 1`` runs them in that many processes (in task order)."""
    n = min(workers, len(tasks))
    if n <= 1:
        return [_solve(solver, p, t) for t in tasks]
    ctx = multiprocessing.get_context(START_METHOD)
    with ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_init,
                             initargs=(solver, p)) as pool:
        return list(pool.map(_run, tasks))
