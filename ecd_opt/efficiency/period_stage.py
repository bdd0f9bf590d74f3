"""The ``eta_T`` stage of the main job: ``eta*(T)`` along the optimum, and what it finds.

Notation
--------
``eta*(T) = max_z eta(z, T)`` [-] at fixed periods ``T`` [s] around the ECD
optimum (:func:`~ecd_opt.efficiency.fixed_period.eta_along_period`, following
the optimum). Near the optimum ``eta*(T)`` is a flat valley, so a fixed
period can reach a motion above the free-``T`` optimum the multi-start
returned (on the default task: ``T = 2.386 s`` against the optimum's
``3.374 s``, ``+3.2e-6`` in ``eta``).

:func:`along_period` makes the curve part of the answer: when a period's
motion is above the reported optimum, the free-``T`` problem is solved from
it (one solve, on the nodes where it was verified). If that ends below the
period's own ``eta`` (along a flat valley the nodes may prefer another
period than the fine grid: on the default the free-``T`` re-solve from
``2.386 s`` returns to ``3.374 s``), the period's motion itself, solved again
at its fixed ``T`` and verified on the fine grid, is the answer, reported with
the free ``T`` bounds. A better verified answer replaces the ECD optimum, the
curve is drawn again around it (at most :data:`PERIOD_ROUNDS` curves; a
period an earlier curve solved keeps its point), and the optimum without ECD
is cross-seeded from the new one (:func:`~ecd_opt.efficiency.pair.cross_seed`).
The final curve is the one of the reported optimum: it passes through it,
and a point above it remains only when the last allowed curve finds one.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._side import SideLost, SideProcess
from ..config.core import Config
from .fixed_period import (
    EtaAlongPeriod,
    PeriodPoint,
    default_periods,
    eta_along_period,
    period_point,
)
from .pair import _adopt, _level, cross_seed
from .problem import EfficiencyProblem, EfficiencyResult, shared_problem
from .result import ACTIVE_TOL

__all__ = ["PeriodStage", "along_period", "side_period_point", "ETA_T_POINTS",
           "PERIOD_ROUNDS"]

#: fixed periods of the ``eta_T`` curve
ETA_T_POINTS = 5
#: curves drawn at most (each after adopting a better motion found by the previous one)
PERIOD_ROUNDS = 3


@dataclass(frozen=True)
class PeriodStage:
    """The ``eta_T`` curve of the reported optimum and the pair it leaves.

    Attributes
    ----------
    curve : EtaAlongPeriod
        ``eta*(T)`` around the (final) ECD optimum.
    with_ecd, without_ecd : EfficiencyResult
        The pair after the stage (the ECD optimum replaced when a period's
        motion led to a better one).
    adopted : tuple of float
        The periods [s] whose motion led to an adopted optimum, in order.
    stats : dict
        ``eta_T_seconds``, ``eta_T_rounds``.
    """

    curve: EtaAlongPeriod
    with_ecd: EfficiencyResult
    without_ecd: EfficiencyResult
    adopted: tuple[float, ...] = ()
    stats: dict[str, Any] = field(default_factory=dict)


def along_period(problem: EfficiencyProblem, gamma: float, with_ecd: EfficiencyResult,
                 without_ecd: EfficiencyResult, *, config: Config | None = None,
                 count: int = ETA_T_POINTS, rounds: int = PERIOD_ROUNDS,
                 side: SideProcess | None = None) -> PeriodStage:
    """The ``eta_T`` curve of the ECD optimum, adopting a better motion it finds.

    Parameters
    ----------
    problem : EfficiencyProblem
        The problem both optima were solved on.
    gamma : float
        Second-law weight [-].
    with_ecd, without_ecd : EfficiencyResult
        The cross-seeded pair.
    config : Config, optional
        The config of both solves (default: the one ``problem`` was built with).
    count : int
        Fixed periods of the curve (>= 2).
    rounds : int
        Curves drawn at most (>= 1).
    side : SideProcess, optional
        A second process warmed with ``config``'s problem: every other period of
        each curve is solved there (each period depends only on the optimum it
        follows, so the curve is the same).

    Returns
    -------
    PeriodStage
    """
    t0 = time.perf_counter()
    cfg = problem.config if config is None else config
    ecd, free = with_ecd, without_ecd
    adopted: list[float] = []
    rounds = max(int(rounds), 1)
    made = 1
    curve = _curve(problem, gamma, ecd, cfg, count, side)
    known = [p for p in curve.points if p is not None]
    while True:
        best = curve.best()
        if (made == rounds or not ecd.success or best is None or best.eta <= ecd.eta
                or abs(best.T - ecd.T) <= 1e-12 * ecd.T):
            break
        found = _from_period(problem, gamma, best, cfg)
        if found is None or not found.eta > ecd.eta:
            break
        ecd = _adopt(ecd, found)
        adopted.append(float(best.T))
        made += 1
        curve = _curve(problem, gamma, ecd, cfg, count, side, known=known)
        known += [p for p in curve.points if p is not None]
    if adopted:
        ecd, free, _ = cross_seed(problem, gamma, ecd, free, config=cfg)
    return PeriodStage(curve=curve, with_ecd=ecd, without_ecd=free, adopted=tuple(adopted),
                       stats={"eta_T_seconds": time.perf_counter() - t0,
                              "eta_T_rounds": made})


def _from_period(problem: EfficiencyProblem, gamma: float, best: PeriodPoint, cfg: Config
                 ) -> EfficiencyResult | None:
    """The answer a period's motion leads to, re-verified on the fine grid.

    The free-``T`` problem solved from it; when that ends below the period's own
    ``eta`` (along a flat valley the nodes may prefer another period than the fine
    grid), the period's motion itself, solved again at its fixed ``T`` from its
    ``z`` (a verified result) and reported with the free ``T`` bounds.
    """
    st = cfg.solve
    level = min(best.level, st.max_refinements)
    start: dict[str, Any] = {"config": cfg, "ecd": True, "starts": 0, "screen": "none",
             "initial": [(best.z, best.T)], "level": level}
    free_T = problem.solve(gamma, **start)
    if free_T.success and free_T.eta >= best.eta:
        return dataclasses.replace(free_T, stats={**free_T.stats, "from_eta_T": best.T})
    fixed = problem.solve(gamma, fixed={"T": best.T}, **start)
    if fixed.success and (not free_T.success or fixed.eta > free_T.eta):
        return _released(fixed, cfg, best.T)
    return free_T if free_T.success else None


def _released(r: EfficiencyResult, cfg: Config, T: float) -> EfficiencyResult:
    """A fixed-``T`` optimum reported as an answer of the free-``T`` problem.

    Its motion and fine-grid check are unchanged (the check does not involve the
    ``T`` bounds); the distances to the ``T`` bounds, whether ``T`` binds and the
    ``T`` multiplier are those of ``[solve.T_min, solve.T_max]`` (not at a bound: 0).
    """
    st = cfg.solve
    slacks = {**r.constraint_slacks, "T_min": r.T - st.T_min, "T_max": st.T_max - r.T}
    at_bound = min(r.T - st.T_min, st.T_max - r.T) <= ACTIVE_TOL
    mult = {**r.multipliers, "T": r.multipliers.get("T", 0.0) if at_bound else 0.0}
    return dataclasses.replace(r, constraint_slacks=slacks, active={**r.active, "T": at_bound},
                               multipliers=mult,
                               stats={**r.stats, "from_eta_T": T, "fixed_period": T})


def side_period_point(config: Config, gamma: float, T: float, follow: EfficiencyResult
                      ) -> PeriodPoint | None:
    """:func:`~ecd_opt.efficiency.fixed_period.period_point` on this process's problem of
    ``config`` (a second process's task)."""
    return period_point(shared_problem(config), gamma, T, follow, ecd=True,
                        initial=[np.asarray(follow.z, dtype=float)])


def _curve(problem: EfficiencyProblem, gamma: float, a: EfficiencyResult, cfg: Config,
           count: int, side: SideProcess | None = None,
           known: list[PeriodPoint] | None = None) -> EtaAlongPeriod:
    """``eta*(T)`` at ``count`` periods around ``a``, following it (half of them in ``side``).

    A period of an earlier curve (``known``, within 1e-9 relative) keeps its verified
    point instead of a new solve: the curves of one stage share most periods.
    """
    st = cfg.solve
    periods = (default_periods(a, st.T_min, st.T_max, count) if a.success
               else np.geomspace(st.T_min, st.T_max, count))
    if known and a.success and a.warm_start is not None:
        return _curve_from(problem, gamma, a, cfg, np.sort(periods), side, known)
    if side is None or not a.success or a.warm_start is None:
        level = _level(a, cfg, problem) if a.success else 0
        return eta_along_period(problem, gamma, periods, ecd=True, level=level,
                                initial=[(a.z, a.T)] if a.success else (),
                                follow=a if a.success else None)
    return _curve_from(problem, gamma, a, cfg, np.sort(periods), side, [])


def _curve_from(problem: EfficiencyProblem, gamma: float, a: EfficiencyResult, cfg: Config,
                Ts: np.ndarray, side: SideProcess | None, known: list[PeriodPoint]
                ) -> EtaAlongPeriod:
    """The curve of ``a`` at ``Ts``, each period followed from ``a`` unless ``known``."""
    pts: list[PeriodPoint | None] = [None] * Ts.size
    for k in range(Ts.size):
        old = [p for p in known if abs(p.T - Ts[k]) <= 1e-9 * Ts[k]]
        if old and abs(Ts[k] - a.T) > 1e-12 * a.T:
            pts[k] = max(old, key=lambda p: p.eta)
    todo = [k for k in range(Ts.size) if pts[k] is None]
    away = [k for k in todo if abs(Ts[k] - a.T) > 1e-12 * a.T]
    there = {} if side is None else {
        k: side.submit(side_period_point, cfg, gamma, float(Ts[k]), a) for k in away[::2]}
    for k in todo:
        if k not in there:
            pts[k] = period_point(problem, gamma, float(Ts[k]), a, ecd=True,
                                  initial=[np.asarray(a.z, dtype=float)])
    for k, task in there.items():
        try:
            pts[k] = task.result()
        except SideLost:  # solved here instead: the same answer
            pts[k] = period_point(problem, gamma, float(Ts[k]), a, ecd=True,
                                  initial=[np.asarray(a.z, dtype=float)])
    eta = np.array([np.nan if p is None else p.eta for p in pts])
    return EtaAlongPeriod(T=Ts, eta=eta, success=np.isfinite(eta), ecd=True, points=tuple(pts))
