"""Ipopt starts in worker processes (private).

Notation
--------
A *task* is one Ipopt start ``(x0, lbx, ubx, lbg, ubg)`` of one solver with
one parameter vector ``p``. :func:`solve_starts` returns the outcomes in
task order, so the result does not depend on how many workers ran them.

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
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._nlp import NlpOutcome, NlpSolver
from ..parallel import START_METHOD

__all__ = ["Task", "solve_starts"]

Task = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
             NDArray[np.float64], NDArray[np.float64]]

_WORKER: dict[str, Any] = {}  # the worker process's own solver (set by _init)


def _init(solver: NlpSolver, p: NDArray[np.float64]) -> None:
    _WORKER["solver"], _WORKER["p"] = solver, p


def _run(task: Task) -> NlpOutcome:
    return _solve(_WORKER["solver"], _WORKER["p"], task)


def _solve(solver: NlpSolver, p: NDArray[np.float64], task: Task) -> NlpOutcome:
    x0, lbx, ubx, lbg, ubg = task
    return solver.solve(x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)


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
