"""The global phase of the efficiency solve: screen the whole box before Ipopt.

Notation
--------
``X = (z, T)`` a candidate motion: free Fourier coefficients ``z`` [rad] in
``|z_j| <= screen_z`` (default ``z_max``, the NLP's box) and period ``T`` [s]
in ``[T_min, T_max]`` (searched in ``log T``). ``eta_nodes = W_out / E_in``
[-] with ``E_in`` [J] at the ``N`` quadrature nodes of the NLP
(:class:`ecd_opt.batch.ScreenEvaluator`).
``v(X) >= 0`` the relative violation of the constraints the solve imposes
(ECD class ``phi12_avg >= phi_min`` [W], the second-law inequality,
torque, speed and position limits and the elbow branch), each scaled to a
dimensionless size.

Ipopt finds the local optimum of the basin it starts in; on electrical
drives the best basin can be narrow and far from the straight line between
``A`` and ``B``. The screen ranks candidates by the penalised merit

``f(X) = E_in / W_out + PENALTY v(X)``

(``1 / eta`` among feasible candidates; a violating candidate ranks below a
feasible one unless it is clearly more efficient and only slightly
infeasible), then hands Ipopt the best candidates that are far apart
(:func:`spread_best`), not copies of one basin:

- ``de``: :func:`scipy.optimize.differential_evolution` (vectorised,
  seeded, no polishing) in two stages. Half the ``budget`` goes to the
  coordinates below the highest harmonic (the highest-harmonic ones held at
  ``z = 0``): a smaller space where DE reaches the narrow basins, the best
  motions of electrical drives having little of the highest harmonic. The
  rest goes to the whole box, from a population of which half are the best
  far-apart candidates of the first stage and half uniform. Starts are the
  best far-apart candidates of both stages. The first stage runs only when
  the highest harmonic holds at most :data:`TOP_SHARE_MAX` of the searched
  coordinates (4 harmonics: 4 of 11); with more (3 harmonics: 4 of 7, the
  first stage searching 2 coefficients and ``T``) the lower harmonics are
  too small a space to hold the best basins, whose highest-harmonic
  coefficients are then large, and the screen is one DE over the whole box
  run until it stagnates (:class:`Effort`: its best merit improved by less
  than :data:`STALL_RTOL` in :data:`STALL_GENERATIONS` generations), then
  a new population while the ``budget`` is not spent, at most
  :data:`EXTEND_FACTOR` times the ``budget`` in all. Measured on the
  ``lowm-*`` problems of ``benchmarks/bench_global_round2.py`` (3
  harmonics, ``R`` 0.1 and 0.3, a task across the workspace), the solve
  with ECD alone, seeds 0 to 7 (``R = 0.1`` and ``0.3``): the two stages
  reached the best basin in 1 and 2 of 8 runs; with the further search of
  :mod:`ecd_opt.efficiency.second_search`, one DE of the fixed ``budget``
  in 5 of 8 (``R = 0.1``), one DE to stagnation with new populations in 7
  and 8 of 8. The DE then often converges (its population collapses) in a
  worse basin before the ``budget`` is spent: a new population is a second
  chance, more generations of the first none;
- ``random``: ``budget`` uniform candidates (seeded);
- ``none``: no candidates.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import differential_evolution

from .._repr import RoundedRepr
from ..batch import SCREEN_OUTPUTS, ScreenEvaluator

__all__ = ["Effort", "Staging", "ScreenBounds", "ScreenReport", "merit", "screen", "spread_best",
           "stages", "PENALTY", "TOP_SHARE_MAX", "STALL_GENERATIONS", "STALL_RTOL",
           "EXTEND_FACTOR"]

logger = logging.getLogger(__name__)

#: weight of the relative constraint violation in the merit [-]
PENALTY = 10.0
#: smallest normalised distance (max over coordinates, box = [0, 1]) between two candidates
MIN_SEPARATION = 0.1
#: members per coordinate of a DE population (scipy's ``popsize``)
POPSIZE = 15
#: smallest distance between the lower-harmonic candidates that seed the whole-box DE
SEED_SEPARATION = 0.02
#: the lower-harmonic stage of ``de`` runs only when the highest harmonic holds at most this
#: share of the searched coordinates [-]
TOP_SHARE_MAX = 0.5
#: a DE that runs until it stagnates stops when its best merit improved by less than
#: :data:`STALL_RTOL` (relative) over this many generations
STALL_GENERATIONS = 10
#: relative improvement of the best merit below which a DE has stagnated [-]
STALL_RTOL = 1e-4
#: a DE that runs until it stagnates spends at most this many times ``budget``
EXTEND_FACTOR = 3
_COL = {name: i for i, name in enumerate(SCREEN_OUTPUTS)}


@dataclass(frozen=True)
class ScreenBounds:
    """What a candidate must satisfy (``None``/infinite entries are not imposed).

    Attributes
    ----------
    W_out : float
        Useful work per cycle [J], > 0.
    ecd : bool
        Whether the ECD class and second-law rows are imposed.
    phi_min, gamma : float
        ECD class bound [W] and second-law weight [-]; for a chain ``phi_min`` holds
        one bound per interface (``-inf``: free).
    tau_max, speed_max : ndarray (n,)
        Limits [N m], [rad/s] (``inf`` when absent).
    q_lo, q_hi : ndarray (n,)
        Position bounds [rad] (``-inf``/``inf`` when absent; they include the
        elbow branch of ``keep_elbow``).
    outputs : tuple of str
        The columns of the screen's figures (:attr:`ecd_opt.batch.ScreenEvaluator.outputs`;
        a chain of ``n`` links has ``n - 1`` interfaces and ``n`` joints).
    """

    W_out: float
    ecd: bool
    phi_min: Any
    gamma: float
    tau_max: NDArray[np.float64]
    speed_max: NDArray[np.float64]
    q_lo: NDArray[np.float64]
    q_hi: NDArray[np.float64]
    outputs: tuple[str, ...] = SCREEN_OUTPUTS


@dataclass(frozen=True)
class Effort:
    """How many evaluations one DE stage spends.

    Attributes
    ----------
    least, most : int
        Evaluations at least and at most (whole generations); with
        ``least == most`` a fixed count.
    stall_generations : int
        The stage stops, once past ``least``, when its best merit improved by
        less than ``stall_rtol`` (relative) over this many generations.
    stall_rtol : float
        Relative improvement of the best merit that still counts as progress [-].
    """

    least: int
    most: int
    stall_generations: int = STALL_GENERATIONS
    stall_rtol: float = STALL_RTOL

    @classmethod
    def fixed(cls, budget: int) -> Effort:
        """Exactly ``budget`` evaluations (whole generations)."""
        return cls(budget, budget)

    @classmethod
    def until_stagnation(cls, budget: int) -> Effort:
        """Runs to stagnation, restarted while below ``budget``, at most
        :data:`EXTEND_FACTOR` times it."""
        return cls(budget, EXTEND_FACTOR * budget)

    def stalled(self, best: list[float], pop: int) -> bool:
        """Whether a DE whose best merit per generation is ``best`` (population ``pop``) stops."""
        done = (len(best) + 1) * pop  # the initial population and the generations
        if self.least >= self.most or done < self.least or len(best) <= self.stall_generations:
            return False
        old = best[-1 - self.stall_generations]
        return bool(old - best[-1] <= self.stall_rtol * abs(old))


@dataclass(frozen=True)
class Staging:
    """The stages of ``de``: the lower-harmonic stage's coordinates and the whole-box effort.

    Attributes
    ----------
    low : ndarray of int
        Indices into the searched coordinates of the first stage (empty: one stage).
    effort : Effort
        The effort of the whole-box stage (the first stage, if any, spends half
        the ``budget``).
    """

    low: NDArray[np.int64]
    effort: Effort


def stages(order: NDArray[np.int64], budget: int) -> Staging:
    """The stages of ``de`` over coordinates of harmonics ``order`` (``T``: 0).

    The coordinates below the highest harmonic first when there are some and
    the highest harmonic holds at most :data:`TOP_SHARE_MAX` of them, then
    the whole box for the rest of ``budget``; when it holds more, one stage
    over the whole box, run until it stagnates (:meth:`Effort.until_stagnation`);
    without lower harmonics, one stage of ``budget``.
    """
    o = np.asarray(order, np.int64)
    low = np.flatnonzero(o < o.max(initial=0))
    if low.size == 0 or low.size == o.size:
        return Staging(np.zeros(0, np.int64), Effort.fixed(budget))
    if (o.size - low.size) > TOP_SHARE_MAX * o.size:
        return Staging(np.zeros(0, np.int64), Effort.until_stagnation(budget))
    return Staging(low, Effort.fixed(budget))


@dataclass(frozen=True, repr=False)
class ScreenReport(RoundedRepr):
    """What the screen did: ``method``, ``evaluations``, ``seconds``, the best merit's ``eta``."""

    method: str
    evaluations: int
    seconds: float
    best_eta: float
    candidates: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"method": self.method, "evaluations": self.evaluations, "seconds": self.seconds,
                "best_eta": self.best_eta, "candidates": self.candidates}


def merit(fig: NDArray[np.float64], b: ScreenBounds) -> NDArray[np.float64]:
    """Penalised ``1 / eta`` of the rows of ``fig`` (columns ``b.outputs``)."""
    if b.outputs != SCREEN_OUTPUTS:
        return _chain_merit(fig, b)
    E_in, phi, E1, E2 = (fig[:, _COL[k]] for k in ("E_in", "phi12_avg", "E1_avg", "E2_avg"))
    E_in = np.where(E_in > 0, E_in, np.inf)
    viol = np.zeros(fig.shape[0])
    e_scale = np.abs(E1) + np.abs(E2) + 1e-12
    if b.ecd:
        # phi12 in W against the mean power of the useful work; the second law relative
        viol += np.maximum(b.phi_min - phi, 0.0) / (e_scale + b.phi_min + 1e-12)
        viol += np.maximum(phi, 0.0) * np.maximum(E1 - b.gamma * E2, 0.0) / (
            (np.abs(phi) + 1e-12) * e_scale)
    for key, lim in (("tau", b.tau_max), ("dq", b.speed_max)):
        for i in range(2):
            if np.isfinite(lim[i]):
                viol += np.maximum(fig[:, _COL[f"{key}{i + 1}_peak"]] - lim[i], 0.0) / lim[i]
    for i in range(2):
        if np.isfinite(b.q_lo[i]):
            viol += np.maximum(b.q_lo[i] - fig[:, _COL[f"q{i + 1}_min"]], 0.0)
        if np.isfinite(b.q_hi[i]):
            viol += np.maximum(fig[:, _COL[f"q{i + 1}_max"]] - b.q_hi[i], 0.0)
    out: NDArray[np.float64] = E_in / b.W_out + PENALTY * viol
    return np.where(np.isfinite(out), out, 1e300)


def _chain_merit(fig: NDArray[np.float64], b: ScreenBounds) -> NDArray[np.float64]:
    """:func:`merit` of a chain: a class term per constrained interface, the second law of
    the pair (2, 1), the limits of every joint."""
    col = {name: i for i, name in enumerate(b.outputs)}
    n = sum(1 for k in b.outputs if k.startswith("tau"))
    E_in = fig[:, col["E_in"]]
    E_in = np.where(E_in > 0, E_in, np.inf)
    E = fig[:, [col[f"E{i + 1}_avg"] for i in range(n)]]
    phi = fig[:, [col[f"phi{i + 1}{i + 2}_avg"] for i in range(n - 1)]]
    viol = np.zeros(fig.shape[0])
    e_scale = np.abs(E).sum(axis=1) + 1e-12
    if b.ecd:
        bounds = np.broadcast_to(np.asarray(b.phi_min, float), (n - 1,))
        for i in range(n - 1):
            if np.isfinite(bounds[i]):
                viol += np.maximum(bounds[i] - phi[:, i], 0.0) / (
                    e_scale + abs(bounds[i]) + 1e-12)
        viol += np.maximum(phi[:, 0], 0.0) * np.maximum(E[:, 0] - b.gamma * E[:, 1], 0.0) / (
            (np.abs(phi[:, 0]) + 1e-12) * e_scale)
    for key, lim in (("tau", b.tau_max), ("dq", b.speed_max)):
        for i in range(n):
            if np.isfinite(lim[i]):
                viol += np.maximum(fig[:, col[f"{key}{i + 1}_peak"]] - lim[i], 0.0) / lim[i]
    for i in range(n):
        if np.isfinite(b.q_lo[i]):
            viol += np.maximum(b.q_lo[i] - fig[:, col[f"q{i + 1}_min"]], 0.0)
        if np.isfinite(b.q_hi[i]):
            viol += np.maximum(fig[:, col[f"q{i + 1}_max"]] - b.q_hi[i], 0.0)
    out: NDArray[np.float64] = E_in / b.W_out + PENALTY * viol
    return np.where(np.isfinite(out), out, 1e300)


def spread_best(U: NDArray[np.float64], f: NDArray[np.float64], k: int,
                min_separation: float = MIN_SEPARATION) -> list[int]:
    """Indices of the ``k`` best rows of ``U`` (by ``f``) that are pairwise far apart.

    ``U`` holds candidates in the unit box; two rows closer than
    ``min_separation`` in every coordinate count as one basin.
    """
    chosen: list[int] = []
    for i in np.argsort(f, kind="stable"):
        if len(chosen) >= k:
            break
        if not chosen or np.min(np.max(np.abs(U[chosen] - U[i]), axis=1)) >= min_separation:
            chosen.append(int(i))
    return chosen


def screen(
    evaluator: ScreenEvaluator,
    par: NDArray[np.float64],
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
    bounds: ScreenBounds,
    *,
    method: str,
    budget: int,
    count: int,
    seed: int,
    order: NDArray[np.int64] | None = None,
) -> tuple[list[tuple[NDArray[np.float64], float]], ScreenReport]:
    """Search the box ``[lo, hi]`` (last entry ``T``) and return up to ``count`` starts.

    Coordinates with ``lo == hi`` (held fixed) are not searched. ``order``
    gives the harmonic of each coordinate (0 for ``T``); with ``de`` the
    coordinates below the highest harmonic are searched first (the others
    held at ``z = 0``), then the whole box from a population seeded by the
    best of them.

    Returns
    -------
    starts : list of (z, T)
        Best candidates that are far apart, best first.
    report : ScreenReport
    """
    t0 = time.perf_counter()
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    if method == "none" or count == 0:
        return [], ScreenReport(method, 0, 0.0, float("nan"), 0)
    free = np.flatnonzero(hi > lo)
    a = lo.copy()
    span = hi - lo
    a[-1], span[-1] = np.log(lo[-1]), np.log(hi[-1]) - np.log(lo[-1])
    seen_U: list[NDArray[np.float64]] = []
    seen_f: list[NDArray[np.float64]] = []

    def to_X(U: NDArray[np.float64]) -> NDArray[np.float64]:
        X = np.tile(lo, (U.shape[0], 1))
        X[:, free] = a[free] + U * span[free]
        if hi[-1] > lo[-1]:
            X[:, -1] = np.exp(X[:, -1])
        return X

    def objective(U: NDArray[np.float64]) -> NDArray[np.float64]:
        f = merit(evaluator.evaluate(to_X(U), par), bounds)
        seen_U.append(U.copy())
        seen_f.append(f)
        return f

    rng = np.random.default_rng(seed)
    D = free.size
    effort = Effort.fixed(budget)
    if method == "de":
        o = np.zeros(lo.size, np.int64) if order is None else np.asarray(order, np.int64)
        plan = stages(o[free], budget)
        low, effort = plan.low, plan.effort
        init: NDArray[np.float64] | None = None
        if low.size:  # the lower harmonics first, the others at z = 0
            centre = np.clip(-a[free] / np.where(span[free] > 0, span[free], 1.0), 0.0, 1.0)

            def lifted(u: NDArray[np.float64]) -> NDArray[np.float64]:
                U = np.tile(centre, (u.shape[1], 1))
                U[:, low] = u.T
                return objective(U)

            _evolve(lifted, low.size, Effort.fixed(budget // 2), rng)
            U0, f0 = np.vstack(seen_U), np.concatenate(seen_f)
            seeds = spread_best(U0, f0, POPSIZE * D // 2, min_separation=SEED_SEPARATION)
            init = np.vstack([U0[seeds], rng.uniform(0.0, 1.0, (POPSIZE * D - len(seeds), D))])
        used = sum(u.shape[0] for u in seen_U)
        if effort.least >= effort.most:  # a fixed count
            _evolve(lambda u: objective(np.ascontiguousarray(np.atleast_2d(u.T))), D,
                    Effort.fixed(effort.most - used), rng, init)
        while effort.least < effort.most and used < effort.least:  # to stagnation, then a
            # new population while below the floor
            _evolve(lambda u: objective(np.ascontiguousarray(np.atleast_2d(u.T))), D,
                    dataclasses.replace(effort, least=0, most=effort.most - used), rng)
            used = sum(u.shape[0] for u in seen_U)
    used = sum(u.shape[0] for u in seen_U)
    if effort.least >= effort.most and budget > used:  # what DE's whole generations leave,
        # or the random screen (a DE run to stagnation spent what it needed)
        objective(rng.uniform(0.0, 1.0, (budget - used, D)))
    U = np.vstack(seen_U)
    f = np.concatenate(seen_f)
    idx = spread_best(U, f, count)
    X = to_X(U[idx])
    starts = [(x[:-1].copy(), float(x[-1])) for x in X]
    best = float(1.0 / f[idx[0]]) if idx and f[idx[0]] < 1e299 else float("nan")
    rep = ScreenReport(method, int(f.size), time.perf_counter() - t0, best, len(starts))
    logger.info("screen %s: %d evaluations in %.2f s, best eta_nodes %.5g", method, f.size,
                rep.seconds, best)
    return starts, rep


def _evolve(objective: Any, D: int, effort: Effort, rng: np.random.Generator,
            init: NDArray[np.float64] | None = None) -> None:
    """Vectorised, seeded differential evolution over ``[0, 1]^D`` (whole generations).

    ``init`` is the first population; by default a Sobol sequence (when the
    population is a power of two) or a Latin hypercube. It runs
    ``effort.most`` evaluations, or fewer when it stagnates
    (:meth:`Effort.stalled`).
    """
    pop = POPSIZE * D if init is None else init.shape[0]
    first: Any = init if init is not None else ("sobol" if _pow2(pop) else "latinhypercube")
    best: list[float] = []

    def stop(intermediate_result: Any) -> bool:
        best.append(float(intermediate_result.fun))
        return effort.stalled(best, pop)

    differential_evolution(objective, [(0.0, 1.0)] * D, popsize=POPSIZE,
                           maxiter=max(effort.most // pop - 1, 1), tol=0.0, atol=0.0,
                           polish=False, init=first, rng=rng, vectorized=True,
                           updating="deferred", mutation=(0.5, 1.0), recombination=0.7,
                           callback=None if effort.least >= effort.most else stop)


def _pow2(n: int) -> bool:
    return n > 0 and n & (n - 1) == 0
