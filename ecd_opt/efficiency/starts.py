"""Where the local solves of the efficiency NLP start: given, padded, screened, local.

Notation
--------
A *start* is a point ``(z, T)`` of the box (free coefficients [rad], period
[s]) and its *origin*: ``"initial"`` (given by the caller, e.g. another
optimum), ``"lower_harmonics"`` (the optimum with fewer harmonics, padded
with zeros: the same motion, so more harmonics never lose), ``"screen"``
(a candidate of the global phase, :mod:`ecd_opt.efficiency.screen`; in a
continuation, of the screen of the new coefficients) or ``"local"``
(``z = 0``, the straight line in time, then seeded random ``z`` of spread
:data:`Z_START_SCALE`, at periods spread geometrically over ``[T_min, T_max]``).
:func:`gather_starts` returns them in that order as a :class:`StartSet`
(:func:`continuation_starts` those of a continuation); every start is
clipped into the box. The screen lists :data:`RESERVE_FACTOR` times
``polish`` far-apart candidates; those after the first ``polish`` are the
set's reserve, solved only by a further search
(:mod:`ecd_opt.efficiency.second_search`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _validate as v
from ..batch import SCREEN_PARAMS, ScreenEvaluator, screen_outputs, screen_params
from ..config.core import Config
from ..errors import InputError
from ..fourier import BoundaryMap
from .instance import SolveInstance, class_bounds, position_bounds
from .screen import ScreenBounds, ScreenReport, merit, screen

__all__ = ["StartPlan", "StartSet", "gather_starts", "continuation_starts", "pad_harmonics",
           "screen_parameters", "screened_candidates", "Z_START_SCALE", "SPRING_SHORTLIST",
           "NEW_Z_FACTOR", "NEW_Z_MIN", "NEW_BUDGET_SHARE",
           "RESERVE_FACTOR"]

#: rad, spread of the random ``z`` of the local starts
Z_START_SCALE = 0.1
#: with co-designed springs the screen short-lists this many times ``polish`` candidates,
#: which are re-ranked with their exact best springs
SPRING_SHORTLIST = 3
#: the screen lists this many times ``polish`` far-apart candidates; those after the first
#: ``polish`` are the reserve of a second search
RESERVE_FACTOR = 2

Point = tuple[NDArray[np.float64], float]
#: multipliers ``(lam_x, lam_g)`` of a start
Multipliers = tuple[NDArray[np.float64], NDArray[np.float64]]


@dataclass(frozen=True)
class StartPlan:
    """How one solve starts (validated by :meth:`EfficiencyProblem.solve`).

    Attributes
    ----------
    starts : int
        Local starts (0 allowed with ``initial`` or a screen).
    seed : int
        Seed of the screen and the local starts.
    initial : tuple of (z, T)
        Given starts, tried first.
    method : str
        Global phase: ``"de"``, ``"random"`` or ``"none"``.
    workers : int
        Processes for the Ipopt starts.
    """

    starts: int
    seed: int
    initial: tuple[tuple[ArrayLike, float], ...]
    method: str
    workers: int


@dataclass(frozen=True)
class StartSet:
    """The starts of one solve, in order, and what the screen did.

    Attributes
    ----------
    points : tuple of (z, T)
        The starts, inside the box.
    origins : tuple of str
        The origin of each (see the module notes).
    screen : ScreenReport or None
        The global phase's report (``None`` without one).
    multipliers : tuple of (lam_x, lam_g) or None
        Warm multipliers of each start (empty: none).
    reserve : tuple of (z, T)
        The screen's next best far-apart candidates after the ``polish`` it
        hands Ipopt (up to :data:`RESERVE_FACTOR` times ``polish`` in all),
        not solved: the first starts of a second search
        (:mod:`ecd_opt.efficiency.second_search`).
    """

    points: tuple[Point, ...]
    origins: tuple[str, ...]
    screen: ScreenReport | None
    multipliers: tuple[Multipliers | None, ...] = ()
    reserve: tuple[Point, ...] = ()


def gather_starts(inst: SolveInstance, plan: StartPlan, screener: ScreenEvaluator,
                  lower: Point | None = None) -> StartSet:
    """The starts of ``inst`` in order: given, padded lower-harmonic optimum, screened, local.

    Parameters
    ----------
    inst : SolveInstance
        The solve.
    plan : StartPlan
        Counts, seed and method.
    screener : ScreenEvaluator
        Node-level figures of many candidates, for the global phase.
    lower : (z, T), optional
        The padded optimum of the problem with fewer harmonics.
    """
    lo, hi = inst.lo, inst.hi
    nf = inst.n_free
    out: list[Point] = []
    origins: list[str] = []

    def add(z: ArrayLike, T: float, origin: str) -> None:
        out.append((np.clip(np.asarray(z, float), lo[:nf], hi[:nf]),
                    float(np.clip(T, lo[nf], hi[nf]))))
        origins.append(origin)

    for i, (z, T) in enumerate(plan.initial):
        add(v.array(f"initial[{i}].z", z, (nf,)), T, "initial")
    if lower is not None:
        add(lower[0], lower[1], "lower_harmonics")
    scr = None
    reserve: list[Point] = []
    polish = inst.config.solve.polish
    if plan.method != "none" and polish > 0:
        cands, scr = screened_candidates(inst, plan, screener, RESERVE_FACTOR * polish)
        scr = dataclasses.replace(scr, candidates=min(scr.candidates, polish))
        for z, T in cands[:polish]:
            add(z, T, "screen")
        reserve = cands[polish:]
    rng = np.random.default_rng(plan.seed)
    n_starts = plan.starts
    u = (np.arange(n_starts) + 0.5) / max(n_starts, 1)
    T0s = lo[nf] * (hi[nf] / lo[nf]) ** u  # geometric spread over [T_min, T_max]
    for k in range(n_starts):
        z0 = np.zeros(nf) if k == 0 else rng.uniform(-Z_START_SCALE, Z_START_SCALE, nf)
        add(z0, T0s[k], "local")
    return StartSet(points=tuple(out), origins=tuple(origins), screen=scr,
                    reserve=tuple(reserve))


def continuation_starts(inst: SolveInstance, plan: StartPlan, screener: ScreenEvaluator,
                        padded: Point, lower_harmonics: int,
                        multipliers: Multipliers | None = None) -> StartSet:
    """The starts of a continuation: given, the padded lower optimum, screened new coefficients.

    The screen (``plan.method``, a tenth of ``solve.screen_budget``) searches
    only the coefficients of the harmonics the lower optimum lacks, within
    :data:`NEW_Z_FACTOR` times the largest coefficient of its highest
    harmonic (at least :data:`NEW_Z_MIN` rad) scaled by ``(m / j)^2`` for
    harmonic ``j``, every other coefficient and ``T`` held at the padded
    optimum's; its best candidate is a start only
    when its node merit beats the padded optimum's by more than
    ``solve.eta_rtol`` (a candidate of the padded optimum's own basin would
    only repeat its solve). No local starts: the global search was the lower
    problem's.

    Parameters
    ----------
    inst : SolveInstance
        The solve (the problem with more harmonics).
    plan : StartPlan
        Given starts, seed and method (``starts`` is not used).
    screener : ScreenEvaluator
        Node-level figures of many candidates.
    padded : (z, T)
        The lower optimum padded with zeros (:func:`pad_harmonics`).
    lower_harmonics : int
        Its harmonics: the coefficients of harmonics above are the new ones.
    multipliers : (lam_x, lam_g), optional
        The padded start's warm multipliers (those of the lower optimum on
        the same nodes).

    Returns
    -------
    StartSet
    """
    lo, hi = inst.lo, inst.hi
    nf = inst.n_free
    z_pad = np.clip(np.asarray(padded[0], float), lo[:nf], hi[:nf])
    T_pad = float(np.clip(padded[1], lo[nf], hi[nf]))
    points: list[Point] = [(np.clip(np.asarray(v.array(f"initial[{i}].z", z, (nf,)), float),
                                    lo[:nf], hi[:nf]), float(np.clip(T, lo[nf], hi[nf])))
                           for i, (z, T) in enumerate(plan.initial)]
    origins = ["initial"] * len(points)
    warm: list[Multipliers | None] = [None] * len(points)
    points.append((z_pad, T_pad))
    origins.append("lower_harmonics")
    warm.append(multipliers)
    st = inst.config.solve
    scr = None
    if plan.method != "none" and st.polish > 0:
        cand, scr = _screened_new(inst, plan, screener, (z_pad, T_pad), lower_harmonics)
        if cand is not None:
            points.append(cand)
            origins.append("screen")
            warm.append(None)
    return StartSet(points=tuple(points), origins=tuple(origins), screen=scr,
                    multipliers=tuple(warm))


#: the new coefficients of harmonic ``j`` are screened within this many times the lower
#: optimum's largest coefficient of its highest harmonic ``m`` (at least :data:`NEW_Z_MIN`),
#: times ``(m / j)^2``: the same size of acceleration
NEW_Z_FACTOR = 2.0
#: rad, the least half width of that box at ``j = m``
NEW_Z_MIN = 1e-2
#: the screen of the new coefficients spends ``solve.screen_budget`` divided by this
NEW_BUDGET_SHARE = 10


def _screened_new(inst: SolveInstance, plan: StartPlan, screener: ScreenEvaluator,
                  padded: Point, m_low: int) -> tuple[Point | None, ScreenReport]:
    """The screen of the new coefficients around ``padded`` and its candidate, if better."""
    st = inst.config.solve
    z_pad, T_pad = padded
    nf = inst.n_free
    harm = inst.evaluator.averages.bmap.free_harmonics()
    new = harm > m_low
    top = np.abs(z_pad[harm == m_low]).max(initial=0.0)
    w = np.minimum(max(NEW_Z_FACTOR * top, NEW_Z_MIN) * (m_low / harm) ** 2,
                   st.screen_half_width)
    lo = np.concatenate([np.where(new, np.maximum(inst.lo[:nf], -w), z_pad), [T_pad]])
    hi = np.concatenate([np.where(new, np.minimum(inst.hi[:nf], w), z_pad), [T_pad]])
    bounds = _bounds(inst)
    spar = screen_parameters(screener, inst.config, inst.par)
    cands, scr = screen(screener, spar, lo, hi, bounds, method=plan.method,
                        budget=max(st.screen_budget // NEW_BUDGET_SHARE, 100), count=1,
                        seed=plan.seed, order=np.r_[harm, 0])
    if not cands:
        return None, scr
    X = np.array([np.concatenate([z, [T]]) for z, T in (padded, cands[0])])
    f = merit(screener.evaluate(X, spar), bounds)
    if f[1] < f[0] * (1.0 - st.eta_rtol):
        return cands[0], scr
    return None, scr


def _bounds(inst: SolveInstance) -> ScreenBounds:
    """The screen's merit bounds of ``inst`` (class, second law, limits)."""
    st = inst.config.solve
    q_lo, q_hi = position_bounds(inst.config)
    n = inst.config.n_links
    inf_n = np.full(n, np.inf)
    return ScreenBounds(
        W_out=float(inst.par[-1]), ecd=inst.ecd, phi_min=class_bounds(inst.config),
        gamma=inst.gamma,
        tau_max=inf_n if st.tau_max is None else np.array(st.tau_max),
        speed_max=inf_n if st.speed_max is None else np.array(st.speed_max),
        q_lo=q_lo, q_hi=q_hi, outputs=screen_outputs(n))


def screened_candidates(inst: SolveInstance, plan: StartPlan, screener: ScreenEvaluator,
                        count: int | None = None) -> tuple[list[Point], ScreenReport]:
    """The screen's best far-apart candidates of ``inst`` and its report.

    Up to ``count`` (default ``solve.polish``) candidates, seeded by
    ``plan.seed``, best first (the first ``k`` are the same for any
    ``count >= k``); under co-design the screen short-lists
    :data:`SPRING_SHORTLIST` times ``solve.polish`` (at least ``count``),
    re-ranked with their best springs.
    """
    st = inst.config.solve
    lo, hi = inst.lo, inst.hi
    nf = inst.n_free
    bounds = _bounds(inst)
    s_lo = lo.copy()
    s_hi = hi.copy()
    w = st.screen_half_width
    s_lo[:nf] = np.where(lo[:nf] < hi[:nf], np.maximum(lo[:nf], -w), lo[:nf])
    s_hi[:nf] = np.where(lo[:nf] < hi[:nf], np.minimum(hi[:nf], w), hi[:nf])
    codesign = inst.levels.codesign
    want = st.polish if count is None else count
    listed = max(want, st.polish * SPRING_SHORTLIST) if codesign else want
    spar = screen_parameters(screener, inst.config, inst.par)
    cands, scr = screen(screener, spar, s_lo, s_hi, bounds, method=plan.method,
                        budget=st.screen_budget, count=listed, seed=plan.seed,
                        order=np.r_[inst.evaluator.averages.bmap.free_harmonics(), 0])
    if codesign:
        cands = _rank_with_springs(inst, cands, screener, bounds)[:want]
    return cands, scr


def screen_parameters(screener: ScreenEvaluator, cfg: Config, par: NDArray[np.float64]
                      ) -> NDArray[np.float64]:
    """The screener's ``par``: the NLP's, and with co-design the rest range and ``k_max``."""
    if screener.n_par == SCREEN_PARAMS:
        return par
    n = screener.n_links
    base = screen_params(n)
    if n != 2 and screener.n_par == base:  # a chain without co-design: the NLP's first entries
        return np.asarray(par[:base], float)
    if n != 2:  # the chain's rest ranges follow its task points AB (chain_layout)
        k_max = np.asarray(cfg.springs.stiffness_max, float)
        return np.concatenate([par[:base], par[base + 4:base + 4 + 2 * n], k_max])
    k_max = np.asarray(cfg.springs.stiffness_max or (0.0, 0.0), float)
    return np.concatenate([par[:SCREEN_PARAMS + 4], k_max])


def _rank_with_springs(inst: SolveInstance, cands: list[Point], screener: ScreenEvaluator,
                       bounds: ScreenBounds) -> list[Point]:
    """Screened candidates re-ranked by their merit with each one's exact best spring.

    The screen ranks each motion with its least-squares spring
    (:func:`ecd_opt.batch.screen_spring`, or none when that is worse); the
    spring changes only the input energy (the ECD rows do not depend on
    it), so each short-listed candidate's ``E_in`` is replaced by that of
    its exact best spring (the inner convex solve) and the merit
    recomputed.
    """
    if not cands:
        return cands
    cfg, par = inst.config, inst.par
    X = np.array([np.concatenate([z, [T]]) for z, T in cands])
    fig = screener.evaluate(X, screen_parameters(screener, cfg, par))
    base = inst.levels.base
    for i, (z, T) in enumerate(cands):
        res = base.best_spring(z, T, par, cfg.springs.stiffness_max, cfg.springs.rest_range)
        if res is not None:
            fig[i, 0] = res.E_in_nodes
    order = np.argsort(merit(fig, bounds), kind="stable")
    return [cands[i] for i in order]


def pad_harmonics(c: ArrayLike, bmap: BoundaryMap, qA: ArrayLike, qB: ArrayLike
                  ) -> NDArray[np.float64]:
    """Free coefficients (of ``bmap``) of the lower-harmonic motion ``c`` padded with zeros.

    The padded motion is the same motion: it meets the same boundary
    conditions, so it is a feasible start of the problem with more harmonics.
    """
    c = np.asarray(c, float)
    n = bmap.joints
    m_lo = (c.size // n - 1) // 2
    m_hi = bmap.basis.harmonics
    if m_lo > m_hi:
        raise InputError(f"cannot pad {m_lo} harmonics to {m_hi}")
    cj = c.reshape(n, 2 * m_lo + 1)
    out = np.zeros((n, 2 * m_hi + 1))
    out[:, : m_lo + 1] = cj[:, : m_lo + 1]
    out[:, m_hi + 1 : m_hi + 1 + m_lo] = cj[:, m_lo + 1 :]
    qab = np.concatenate([np.asarray(qA, float), np.asarray(qB, float)])
    z, *_ = np.linalg.lstsq(bmap.Ns, out.ravel() - bmap.S @ qab, rcond=None)
    return np.asarray(z, float)
