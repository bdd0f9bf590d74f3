"""Efficiency against the period: the optimum re-solved over ``z`` at fixed ``T``.

Notation
--------
``z`` the free Fourier coefficients [rad], ``T`` the period [s], ``eta =
W_out / E_in`` [-]. ``eta*(T) = max_z eta(z, T)`` subject to the same
constraints as the full problem; its maximum over ``T`` is the optimum of
:meth:`EfficiencyProblem.solve`. Near that optimum ``eta*(T)`` is a flat
valley (a ridge of ``eta``): periods well apart reach almost the same
efficiency.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..config.core import Config
from ..errors import ConvergenceWarning
from .problem import EfficiencyProblem, EfficiencyResult, WarmStart
from .refine import refine

__all__ = ["EtaAlongPeriod", "PeriodPoint", "eta_along_period", "default_periods",
           "follow_period", "period_point", "period_seed"]


@dataclass(frozen=True)
class PeriodPoint:
    """The verified optimum over ``z`` at one fixed period.

    Attributes
    ----------
    T : float
        The period [s].
    eta : float
        Its fine-grid efficiency [-].
    z : ndarray
        Its free coefficients [rad].
    level : int
        The refinement level it was verified on (where a re-solve from it starts).
    """

    T: float
    eta: float
    z: NDArray[np.float64]
    level: int


@dataclass(frozen=True)
class EtaAlongPeriod:
    """``eta*(T)`` at a few fixed periods.

    Attributes
    ----------
    T : ndarray (K,)
        The fixed periods [s], increasing.
    eta : ndarray (K,)
        Best verified efficiency at each [-] (NaN where not verified).
    success : ndarray of bool (K,)
        Whether each fixed-``T`` optimum was verified.
    ecd : bool
        Solved with the ECD constraints.
    points : tuple of PeriodPoint or None
        The motion of each period (``None`` where not verified; not in :meth:`to_dict`).
    """

    T: NDArray[np.float64]
    eta: NDArray[np.float64]
    success: NDArray[np.bool_]
    ecd: bool
    points: tuple[PeriodPoint | None, ...] = ()

    def best(self) -> PeriodPoint | None:
        """The verified period of the highest ``eta`` (``None`` when none is verified)."""
        got = [p for p in self.points if p is not None]
        return max(got, key=lambda p: p.eta) if got else None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict ``{T, eta, success, ecd}``.

        Returns
        -------
        dict
            Lists of floats and bools.
        """
        return {"T": self.T.tolist(), "eta": [None if not np.isfinite(x) else float(x)
                                              for x in self.eta],
                "success": self.success.tolist(), "ecd": self.ecd}

    def plot(self, ax: Any = None, optimum: EfficiencyResult | None = None) -> Any:
        """``eta`` against ``T``; see :func:`ecd_opt.plotting.plot_eta_vs_T`.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw into.
        optimum : EfficiencyResult, optional
            The free-``T`` optimum, marked.

        Returns
        -------
        matplotlib.axes.Axes
            The axes.
        """
        from ..plotting import plot_eta_vs_T

        if optimum is not None and optimum.success:
            return plot_eta_vs_T(self.T, self.eta, T_opt=optimum.T, eta_opt=optimum.eta, ax=ax)
        return plot_eta_vs_T(self.T, self.eta, ax=ax)


def default_periods(optimum: EfficiencyResult, T_min: float, T_max: float,
                    count: int = 5) -> NDArray[np.float64]:
    """``count`` periods spread geometrically over ``[T/2, 2 T]`` of an optimum, clipped.

    Parameters
    ----------
    optimum : EfficiencyResult
        The free-``T`` optimum.
    T_min, T_max : float
        Period bounds [s].
    count : int
        Number of periods (>= 2).

    Returns
    -------
    ndarray (count,)
        Increasing periods inside ``[T_min, T_max]`` [s].
    """
    lo = max(T_min, optimum.T / 2.0)
    hi = min(T_max, optimum.T * 2.0)
    return np.geomspace(lo, hi, max(int(count), 2))


def eta_along_period(
    problem: EfficiencyProblem,
    gamma: float,
    periods: ArrayLike,
    *,
    ecd: bool = True,
    initial: Sequence[tuple[ArrayLike, float]] = (),
    starts: int = 0,
    screen: str = "none",
    level: int = 0,
    follow: EfficiencyResult | None = None,
) -> EtaAlongPeriod:
    """Re-optimise over ``z`` at each fixed period (``T`` bounds equal).

    By default this follows the optimum: the periods are visited outward
    from the first ``initial`` period, and each solve starts from the given
    ``initial`` points and from the optimum of its neighbour already solved
    (a continuation in ``T``), without a global screen. Ask for ``starts`` and
    ``screen = "de"`` for the global ``eta*(T)`` at each period (much
    slower: one global solve per period).

    Parameters
    ----------
    problem : EfficiencyProblem
        A built problem.
    gamma : float
        Second-law weight [-] (as in the full solve).
    periods : array_like
        The fixed periods [s], each inside ``[solve.T_min, solve.T_max]``.
    ecd : bool
        Impose the ECD constraints.
    initial : sequence of (z, T)
        Extra starts (e.g. the full optimum: its ``z`` warm-starts every
        period).
    starts : int
        Own multi-starts per period (>= 0; 0 needs ``initial``).
    screen : {"none", "random", "de"}
        Global phase of each period's solve.
    level : int
        Refinement level the solves start on (see
        :meth:`EfficiencyProblem.solve`): the level where the ``initial``
        optimum was verified, so that following it costs one solve per
        period instead of one per level.
    follow : EfficiencyResult, optional
        An optimum of ``problem`` with its :attr:`~EfficiencyResult.warm_start`
        (the default continuation only: ``starts = 0``, ``screen = "none"``):
        each period is then solved once, on the optimum's nodes, from the
        known optimum nearest to it in ``log T`` (:func:`period_seed`): the
        optimum itself, with its multipliers, or one of the verified
        distinct local optima of its landscape (along a flat valley of
        ``eta*(T)`` the best ``z`` moves far with ``T``: on the default task
        the period ``T*/sqrt(2)`` took 148 Ipopt iterations from the optimum
        and 24 from the local optimum at ``0.56 T*``). It is refined if its
        fine-grid check asks for it; a period where that fails is solved as
        without ``follow``, from the same seeds. Each period depends only on
        ``follow``, so the periods may be solved in any order or apart
        (:func:`follow_period`). At the optimum's own period its verified
        answer is taken as it is.

    Returns
    -------
    EtaAlongPeriod
        Never raises on non-convergence: failed periods have ``eta = NaN``.
    """
    Ts = np.sort(np.atleast_1d(np.asarray(periods, dtype=float)))
    eta = np.full(Ts.size, np.nan)
    ok = np.zeros(Ts.size, dtype=bool)
    pts: list[PeriodPoint | None] = [None] * Ts.size
    given = [np.asarray(z, dtype=float) for z, _ in initial]
    if not given and starts == 0:
        starts = 1
    T_ref = float(initial[0][1]) if len(initial) else float(Ts[Ts.size // 2])
    if follow is not None and follow.warm_start is not None and starts == 0 \
            and screen == "none":
        for k, T in enumerate(Ts):
            pts[k] = period_point(problem, gamma, float(T), follow, ecd=ecd, initial=given)
            ok[k] = pts[k] is not None
            eta[k] = pts[k].eta if pts[k] is not None else np.nan  # type: ignore[union-attr]
        return EtaAlongPeriod(T=Ts, eta=eta, success=ok, ecd=ecd, points=tuple(pts))
    z_at: dict[int, NDArray[np.float64]] = {}
    for k in _outward(Ts, T_ref):
        seeds = list(given)
        for j in (k - 1, k + 1):  # the neighbours already solved
            if j in z_at:
                seeds.append(z_at[j])
        res = _fixed_solve(problem, gamma, float(Ts[k]), seeds, ecd=ecd, starts=starts,
                           screen=screen, level=level)
        ok[k] = res.success
        if res.success:
            eta[k] = res.eta
            z_at[k] = np.asarray(res.z, dtype=float)
            pts[k] = PeriodPoint(T=float(Ts[k]), eta=float(res.eta), z=z_at[k],
                                 level=int(res.stats.get("refinements", 0)))
    return EtaAlongPeriod(T=Ts, eta=eta, success=ok, ecd=ecd, points=tuple(pts))


def period_seed(follow: EfficiencyResult, T: float
                ) -> tuple[NDArray[np.float64], WarmStart | None]:
    """The start of the fixed period ``T`` when following ``follow``: ``(z, warm)``.

    The known optimum nearest to ``T`` in ``|log T|``: ``follow`` itself
    (``warm`` its :attr:`~EfficiencyResult.warm_start`) or one of the verified
    distinct local optima of its landscape (``warm = None``: a cold start
    from its ``z``). A tie goes to ``follow``.

    Parameters
    ----------
    follow : EfficiencyResult
        The optimum followed.
    T : float
        The fixed period [s], > 0.

    Returns
    -------
    tuple
        ``(z, warm)``.
    """
    best_z, best_warm = np.asarray(follow.z, dtype=float), follow.warm_start
    best_d = abs(np.log(T / follow.T))
    for opt in follow.local_optima:
        d = abs(np.log(T / opt.T))
        if opt.verified and d < best_d - 1e-12:
            best_z, best_warm, best_d = np.asarray(opt.z, dtype=float), None, d
    return best_z, best_warm


def follow_period(problem: EfficiencyProblem, gamma: float, T: float,
                  follow: EfficiencyResult, *, ecd: bool = True,
                  initial: Sequence[ArrayLike] = ()) -> tuple[float, bool]:
    """``(eta, verified)`` of :func:`period_point` (``eta`` NaN when not verified)."""
    got = period_point(problem, gamma, T, follow, ecd=ecd, initial=initial)
    return (float("nan"), False) if got is None else (got.eta, True)


def period_point(problem: EfficiencyProblem, gamma: float, T: float,
                 follow: EfficiencyResult, *, ecd: bool = True,
                 initial: Sequence[ArrayLike] = ()) -> PeriodPoint | None:
    """The verified optimum over ``z`` at the fixed period ``T``, following ``follow``.

    One solve on the optimum's nodes from :func:`period_seed`, refined if its
    fine-grid check asks for it; failing that, the fixed-``T`` problem solved
    on the same nodes with the seed, ``follow``'s ``z`` and ``initial`` as
    starts. At ``follow``'s own period its verified answer is returned.
    The answer depends only on the arguments (not on other periods).

    Parameters
    ----------
    problem : EfficiencyProblem
        A built problem (``follow`` is one of its optima).
    gamma : float
        Second-law weight [-].
    T : float
        The fixed period [s].
    follow : EfficiencyResult
        The optimum, with its :attr:`~EfficiencyResult.warm_start`.
    ecd : bool
        Impose the ECD constraints.
    initial : sequence of array_like
        Extra ``z`` starts of the fallback.

    Returns
    -------
    PeriodPoint or None
        ``None`` when no solve was verified.
    """
    if follow.success and abs(T - follow.T) <= 1e-12 * follow.T:
        lv = follow.warm_start.level if follow.warm_start is not None else 0
        return PeriodPoint(T=float(follow.T), eta=float(follow.eta),
                           z=np.asarray(follow.z, dtype=float), level=lv)
    z0, warm = period_seed(follow, T)
    src = follow.warm_start
    if src is not None:
        got = _continue(problem, follow.config or problem.config, gamma, T, src, ecd,
                        z0=z0, warm=warm)
        if got is not None:
            return got
    seeds = [z0, np.asarray(follow.z, dtype=float), *(np.asarray(z, float) for z in initial)]
    level = 0 if src is None else src.level
    res = _fixed_solve(problem, gamma, T, seeds, ecd=ecd, starts=0, screen="none",
                       level=level)
    if not res.success:
        return None
    return PeriodPoint(T=float(T), eta=float(res.eta), z=np.asarray(res.z, dtype=float),
                       level=int(res.stats.get("refinements", level)))


def _fixed_solve(problem: EfficiencyProblem, gamma: float, T: float,
                 seeds: Sequence[NDArray[np.float64]], *, ecd: bool, starts: int, screen: str,
                 level: int) -> EfficiencyResult:
    """The problem at the fixed period ``T`` from ``seeds`` (warnings silenced)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        return problem.solve(gamma, ecd=ecd, starts=starts, screen=screen, level=level,
                             fixed={"T": T}, initial=[(z, T) for z in seeds])


def _continue(problem: EfficiencyProblem, cfg: Config, gamma: float, T: float,
              src: WarmStart, ecd: bool, *, z0: NDArray[np.float64],
              warm: WarmStart | None) -> PeriodPoint | None:
    """One solve at fixed ``T`` on ``src``'s nodes from ``z0``; its motion if verified.

    With ``warm`` its multipliers warm-start Ipopt; without, the multipliers start at zero.
    """
    nlp = problem.nlp_at(src.level, cfg)
    if src.x.size != nlp.nx or src.lam_g.size != nlp.ng:
        return None
    inst = problem.instance(gamma, config=cfg, ecd=ecd, fixed={"T": T})
    lam = None if warm is None else (warm.lam_x, warm.lam_g)
    sp0 = None if warm is None else nlp.spring_of(warm.x)  # cold: the best spring of z0
    q0 = nlp.postures_of(src.x if warm is None else warm.x)  # free postures: the known ones
    o = inst.solve_at(nlp, z0, T, sp0=sp0, lam=lam, q0=q0)
    if not o.success:
        return None
    got = refine(inst, inst.candidate(nlp, o, src.level)).candidate
    if not got.verified:
        return None
    z, _, _ = got.nlp.split(got.outcome.x)
    return PeriodPoint(T=float(T), eta=float(got.report.eta_fine),
                       z=np.asarray(z, dtype=float), level=int(got.level))


def _outward(Ts: NDArray[np.float64], T_ref: float) -> list[int]:
    """Indices of ``Ts`` ordered by distance (in ``log T``) from ``T_ref``."""
    return sorted(range(Ts.size), key=lambda k: abs(np.log(Ts[k] / T_ref)))
