"""Harmonic continuation: the optimum followed to more harmonics until ``eta`` stops rising.

Notation
--------
``m`` harmonics of the joint Fourier series; the *levels* ``m_0 < m_1 <
...`` are the ladder of :mod:`ecd_opt.efficiency.ladder` (4, 6, 8, 12, 16,
...), each on ``N(m)`` nodes (the node rule there). ``eta_k`` [-] the
verified (fine-grid) efficiency of the ECD optimum at level ``k``; its
*gain* is ``(eta_k - eta_{k-1}) / eta_{k-1}``. ``tau_peak`` [N m] the
fine-grid peaks of the motor torques; the *high share* [-] the share of
their power above the base harmonics
(:func:`~ecd_opt.efficiency.verification.high_harmonic_share`).

A Fourier series of ``m`` harmonics is a *trajectory class*: its optimum is
the best motion within the class, not the best the drive allows. With
``[fourier] harmonics = "auto"`` the main job solves the pair of optima
(with and without ECD) globally at ``m_0``, then each level from the one
below (:meth:`~ecd_opt.efficiency.problem.EfficiencyProblem.continue_from`:
the padded optimum, a small screen of the new coefficients, the verified
node count, refinement; the padded motion itself when nothing verifies
better), cross-seeds the pair at each level
(:func:`~ecd_opt.efficiency.pair.cross_seed`; when the relaxed optimum below
was no better than the ECD one and no ECD row binds at the new ECD optimum,
that optimum is a KKT point of the relaxed problem too and, re-verified
without ECD, is its answer: one solve a level instead of two), and stops at the first level
whose ECD gain is below ``fourier.harmonics_rtol`` (*converged*) or at
``max_harmonics``. Each level holds the one below, so ``eta`` never
decreases along the continuation. :func:`probe_next_level` solves one level
above a fixed ``m`` once, from its optimum: what more harmonics would give.

*Regularity.* On a drive with losses (copper loss) torque costs energy, the
continuation converges to a smooth motion and the torque peaks settle. A
drive without losses does not penalise torque: more harmonics then buy
sharper torques for vanishing gains (a direct collocation of the default
mechanical problem reaches 0.519365 against 0.519350 at 4 harmonics with
torque peaks of 400 to 1,400 N m that grow with its mesh), the problem has
no smooth optimum, and the answer is the best within the trajectory class.
:func:`regularity_verdict` says which, from two signs: a level whose best
motion at the nodes gains only between them (it fails the fine-grid check,
so the level below is held), or torque peaks above :data:`TORQUE_GROWTH`
times those of the first level.
"""

from __future__ import annotations

import logging
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..config.core import Config
from ..errors import ConvergenceWarning
from ..model import Model
from ..result import ResultContract
from ..status import SolveStatus
from .ladder import harmonic_ladder, next_rung, rung_config
from .pair import CROSS_RTOL, SolvedPair, cross_seed, ecd_binds
from .problem import EfficiencyProblem, EfficiencyResult

__all__ = ["Level", "HarmonicContinuation", "ContinuedPair", "continue_pair",
           "probe_next_level", "regularity_verdict", "TORQUE_GROWTH"]

logger = logging.getLogger(__name__)

#: a level's peak torque above this many times the first level's means no smooth optimum
TORQUE_GROWTH = 3.0

Progress = Callable[[str], None]


@dataclass(frozen=True)
class Level:
    """One level of a continuation (figures of its ECD optimum, fine grid).

    Attributes
    ----------
    harmonics : int
        ``m``.
    points : int
        Nodes of the verified optimum (after refinement).
    success : bool
        The ECD optimum is verified.
    eta : float
        Its efficiency [-].
    eta_free : float
        Efficiency of the optimum without ECD [-] (NaN in a probe).
    gain : float
        ``(eta - eta_below) / eta_below`` (NaN at the first level).
    T : float
        Period [s].
    tau_peak : tuple of float
        Peak motor torques [N m].
    torque_high_share : float
        Share of the torque power above the base harmonics [-].
    held : bool
        The answer is the level below's motion, padded: no solve of this
        level verified better.
    nodes_eta, nodes_tau_peak : float
        The best optimum this level's solve found at the nodes: its node
        ``eta`` [-] and largest peak torque [N m] (NaN at the first level).
    seconds : float
        Wall time of the level [s].
    """

    harmonics: int
    points: int
    success: bool
    eta: float
    eta_free: float
    gain: float
    T: float
    tau_peak: tuple[float, ...]
    torque_high_share: float
    held: bool
    nodes_eta: float
    nodes_tau_peak: float
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {k: (list(x) if isinstance(x, tuple) else x) for k, x in vars(self).items()}

    def line(self) -> str:
        """One progress line."""
        gain = "" if not np.isfinite(self.gain) else f" ({100 * self.gain:+.2f}%)"
        held = ", the level below held" if self.held else ""
        return (f"harmonics {self.harmonics}: eta = {self.eta:.6g}{gain}{held}, peak torque "
                f"{', '.join(f'{x:.3g}' for x in self.tau_peak)} N m, "
                f"{100 * self.torque_high_share:.2g}% of the torque power above the base "
                f"harmonics, N = {self.points}, {self.seconds:.1f} s")


@dataclass(frozen=True, repr=False)
class HarmonicContinuation(ResultContract):
    """``eta`` against the harmonics: a continuation, or the probe of one level above.

    Attributes
    ----------
    success : bool
        Every level's ECD optimum is verified.
    status : SolveStatus
        ``SOLVED``, or the status of the first level that failed.
    message : str
        Why it stopped (converged, the last level, a failure).
    stats : dict
        ``seconds`` of the whole continuation.
    levels : tuple of Level
        The levels solved, first the one the global solve found.
    harmonics : int
        Harmonics of the reported optimum: the last level solved (in a
        probe, the first: the probe does not replace it).
    converged : bool
        The last level gained less than ``rtol`` over the one below.
    rtol : float
        ``fourier.harmonics_rtol``.
    max_harmonics : int
        ``fourier.max_harmonics``.
    probe : bool
        One level above a fixed ``m``, solved for information only.
    smooth : bool
        :func:`regularity_verdict`: no level needed torque peaks above
        :data:`TORQUE_GROWTH` times the first level's.
    verdict : str
        The regularity in words.
    """

    success: bool
    status: SolveStatus
    message: str
    stats: dict[str, Any]
    levels: tuple[Level, ...]
    harmonics: int
    converged: bool
    rtol: float
    max_harmonics: int
    probe: bool
    smooth: bool
    verdict: str

    _headline: ClassVar[tuple[str, ...]] = ("harmonics", "converged", "probe", "smooth")

    @property
    def eta(self) -> tuple[float, ...]:
        """``eta`` of each level [-]."""
        return tuple(lv.eta for lv in self.levels)

    def table(self) -> list[str]:
        """The ``eta`` against ``m`` table, one line per level."""
        n = len(self.levels[0].tau_peak) if self.levels else 2
        lines = [f"{'m':>4s}{'N':>6s}{'eta':>11s}{'gain':>9s}{'peak torque [N m]':>{10 * n}s}"
                 f"{'above base':>12s}  "]
        for lv in self.levels:
            gain = f"{100 * lv.gain:+8.3f}%" if np.isfinite(lv.gain) else f"{'':9s}"
            lines.append(f"{lv.harmonics:4d}{lv.points:6d}{lv.eta:11.6f}{gain}"
                         + "".join(f"{x:10.3g}" for x in lv.tau_peak)
                         + f"{100 * lv.torque_high_share:11.2g}%"
                         + ("  (level below held)" if lv.held else ""))
        return lines

    def summary(self) -> str:
        """The table, why it stopped and the regularity."""
        return "\n".join([*self.table(), self.message, self.verdict])

    def plot(self, ax: Any = None) -> Any:
        """``eta`` against the harmonics (:func:`ecd_opt.plotting.plot_harmonics`)."""
        from ..plotting import plot_harmonics

        return plot_harmonics([lv.to_dict() for lv in self.levels], ax=ax)


@dataclass(frozen=True)
class ContinuedPair:
    """The pair of optima after a continuation, and the problem they were solved on.

    Attributes
    ----------
    with_ecd, without_ecd : EfficiencyResult
        The optima at the last level.
    problem : EfficiencyProblem
        That level's problem (for the figures that re-solve it).
    continuation : HarmonicContinuation
        The levels.
    """

    with_ecd: EfficiencyResult
    without_ecd: EfficiencyResult
    problem: EfficiencyProblem
    continuation: HarmonicContinuation


def continue_pair(pair: SolvedPair, gamma: float, config: Config, *,
                  progress: Progress | None = None) -> ContinuedPair:
    """Follow the pair of optima of ``config``'s first level up the ladder (see the notes).

    Parameters
    ----------
    pair : SolvedPair
        The optima at :data:`~ecd_opt.config.core.BASE_HARMONICS` (with their problem).
    gamma : float
        Second-law weight [-].
    config : Config
        The run, with ``harmonics = "auto"``.
    progress : callable, optional
        One line per level.

    Returns
    -------
    ContinuedPair
    """
    t0 = time.perf_counter()
    f = config.fourier
    ecd, free = pair.with_ecd, pair.without_ecd
    if pair.problem is None:
        raise ValueError("continue_pair: the pair carries no problem")
    problem: EfficiencyProblem = pair.problem
    levels = [_level(ecd, free, None, float("nan"), pair.stats.get("with_ecd_seconds", 0.0))]
    ladder = harmonic_ladder(f.harmonics, f.max_harmonics)
    converged, failed = False, None
    for m in ladder[1:]:
        if not (ecd.success and free.success):
            failed = ecd if not ecd.success else free
            break
        t = time.perf_counter()
        cfg = rung_config(config, m)
        prob = EfficiencyProblem.build(cfg, model=problem.model, chain=False)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            e = prob.continue_from(ecd, gamma, config=cfg)
            if e.success and free.eta <= ecd.eta * (1 + CROSS_RTOL) and not ecd_binds(e):
                fr = prob.relax(e, config=cfg)  # a KKT point of the relaxed problem too
            else:
                fr = prob.continue_from(free, gamma, config=cfg)
                e, fr, _ = cross_seed(prob, gamma, e, fr, config=cfg, free_seeded=False)
        level = _level(e, fr, ecd, ecd.eta, time.perf_counter() - t)
        levels.append(level)
        _say(progress, level.line())
        ecd, free, problem = e, fr, prob
        if not e.success:
            failed = e
            break
        if level.gain < f.harmonics_rtol:
            converged = True
            break
    cont = _continuation(levels, config, probe=False, converged=converged, failed=failed,
                         seconds=time.perf_counter() - t0)
    _say(progress, cont.message)
    _say(progress, cont.verdict)
    return ContinuedPair(with_ecd=ecd, without_ecd=free, problem=problem, continuation=cont)


def probe_next_level(result: EfficiencyResult, gamma: float, config: Config, *,
                     model: Model | None = None) -> HarmonicContinuation | None:
    """Solve the level above ``result``'s harmonics once, from it: what more harmonics give.

    Parameters
    ----------
    result : EfficiencyResult
        A verified optimum (with ECD) at a fixed number of harmonics.
    gamma : float
        Second-law weight [-].
    config : Config
        Its run (``max_harmonics`` bounds the level).
    model : ArmModel or ChainModel, optional
        Reuse a built model of the arm (two links or a chain).

    Returns
    -------
    HarmonicContinuation or None
        Two levels (the given optimum, the one above; ``probe = True``), or
        ``None`` when ``result`` is not verified or has ``max_harmonics``.
    """
    m = result.harmonics
    m_next = next_rung(m, config.fourier.max_harmonics)
    if m_next is None or not result.success:
        return None
    t0 = time.perf_counter()
    cfg = rung_config(config, m_next)
    prob = EfficiencyProblem.build(cfg, model=model, chain=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        up = prob.continue_from(result, gamma, config=cfg)
    levels = [_level(result, None, None, float("nan"), 0.0),
              _level(up, None, result, result.eta, time.perf_counter() - t0)]
    return _continuation(levels, config, probe=True, converged=levels[1].gain < config.fourier
                         .harmonics_rtol, failed=None if up.success else up,
                         seconds=time.perf_counter() - t0)


def regularity_verdict(levels: tuple[Level, ...], answer: int | None = None
                       ) -> tuple[bool, str]:
    """Whether the levels point to a smooth optimum, and the sentence that says so.

    No smooth optimum is in sight when, at some level above the first,

    - the best optimum the level's solve found at the nodes gains only
      between them: it claims a node ``eta`` above the level's verified one
      and fails the fine-grid check, so the level below is held (sharper
      torques than the node rule can price), or
    - the level's answer, or that node optimum, needs a peak torque above
      :data:`TORQUE_GROWTH` times the first level's.

    Parameters
    ----------
    levels : tuple of Level
        The levels, first the global one.
    answer : int, optional
        Harmonics of the reported optimum (default: the last level's).

    Returns
    -------
    smooth : bool
    verdict : str
    """
    first, last = levels[0], levels[-1]
    answer = last.harmonics if answer is None else answer
    base = max(first.tau_peak)
    if len(levels) < 2 or not np.isfinite(base) or base <= 0:
        return True, "regularity: one level only"
    peaks = [max(max(lv.tau_peak), lv.nodes_tau_peak if np.isfinite(lv.nodes_tau_peak) else 0.0)
             for lv in levels[1:]]
    gain = (last.eta - first.eta) / first.eta
    cheats = [lv for lv in levels[1:] if lv.held and lv.nodes_eta > lv.eta]
    worst = int(np.argmax(peaks))
    tail = ("more harmonics buy sharper torques, not efficiency (a drive without losses does "
            "not penalise torque); the answer is the best motion within the trajectory class "
            f"of {answer} harmonics, not a smooth optimum of the drive")
    if cheats:
        lv = cheats[0]
        return False, (
            f"no smooth optimum: at {lv.harmonics} harmonics the best motion at the nodes "
            f"(eta {lv.nodes_eta:.6g} there, torque peaks up to {lv.nodes_tau_peak:.3g} N m "
            f"against {base:.3g}) gains only between the nodes and fails the fine-grid check, "
            f"so the {levels[levels.index(lv) - 1].harmonics}-harmonic motion is held; " + tail)
    if peaks[worst] > TORQUE_GROWTH * base:
        at = levels[1 + worst]
        return False, (
            f"no smooth optimum: from {first.harmonics} to {at.harmonics} harmonics the torque "
            f"peaks grow from {base:.3g} to {peaks[worst]:.3g} N m "
            f"({peaks[worst] / base:.3g}x) while eta gains {100 * gain:.3g}%; " + tail)
    return True, (
        f"smooth: from {first.harmonics} to {last.harmonics} harmonics eta gains "
        f"{100 * gain:.3g}%, the torque peaks stay within {max(peaks) / base:.3g}x of "
        f"{base:.3g} N m and {100 * last.torque_high_share:.2g}% of the torque power is above "
        "the base harmonics")


def _level(ecd: EfficiencyResult, free: EfficiencyResult | None,
           below: EfficiencyResult | None, eta_below: float, seconds: float) -> Level:
    """The level row of the ECD optimum ``ecd`` (``below``: the optimum it continued)."""
    nodes = [o for o in ecd.local_optima if np.isfinite(o.eta_nodes)]
    best = max(nodes, key=lambda o: o.eta_nodes) if nodes and below is not None else None
    held = bool(below is not None and ecd.stats.get("held_lower", False))
    return Level(
        harmonics=ecd.harmonics, points=int(ecd.stats.get("points", 0)), success=ecd.success,
        eta=ecd.eta, eta_free=float("nan") if free is None else free.eta,
        gain=(ecd.eta - eta_below) / eta_below if np.isfinite(eta_below) else float("nan"),
        T=ecd.T, tau_peak=ecd.tau_peak, torque_high_share=ecd.torque_high_share, held=held,
        nodes_eta=float("nan") if best is None else best.eta_nodes,
        nodes_tau_peak=float("nan") if best is None else float(max(best.tau_peak)),
        seconds=float(seconds))


def _continuation(levels: list[Level], config: Config, *, probe: bool, converged: bool,
                  failed: EfficiencyResult | None, seconds: float) -> HarmonicContinuation:
    """The continuation's result from its levels."""
    f = config.fourier
    last = levels[-1]
    smooth, verdict = regularity_verdict(tuple(levels), levels[0].harmonics if probe else None)
    if failed is not None:
        status = failed.status
        message = (f"stopped at {last.harmonics} harmonics: the optimum is not verified "
                   f"({failed.status.value}, {failed.message})")
    elif probe:
        status = SolveStatus.SOLVED
        message = (f"with {last.harmonics} harmonics eta = {last.eta:.4f}, "
                   f"{100 * last.gain:+.1f}% (the {levels[0].harmonics}-harmonic optimum "
                   f"is the answer; [fourier] harmonics = \"auto\" continues further)")
    elif converged:
        status = SolveStatus.SOLVED
        message = (f"converged at {last.harmonics} harmonics: eta gained "
                   f"{100 * last.gain:.3g}% over {levels[-2].harmonics}, less than "
                   f"harmonics_rtol = {f.harmonics_rtol:g}")
    else:
        status = SolveStatus.SOLVED
        message = (f"not converged at max_harmonics = {last.harmonics}: the last level "
                   f"still gained {100 * last.gain:.3g}% (harmonics_rtol = "
                   f"{f.harmonics_rtol:g})" if len(levels) > 1 else
                   f"one level only ({last.harmonics} harmonics = max_harmonics)")
    return HarmonicContinuation(
        success=failed is None, status=status, message=message, stats={"seconds": seconds},
        levels=tuple(levels), harmonics=levels[0].harmonics if probe else last.harmonics,
        converged=converged, rtol=f.harmonics_rtol, max_harmonics=f.max_harmonics,
        probe=probe, smooth=smooth, verdict=verdict)


def _say(progress: Progress | None, line: str) -> None:
    logger.info("%s", line)
    if progress is not None:
        progress(line)
