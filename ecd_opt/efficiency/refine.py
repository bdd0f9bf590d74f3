"""Select and refine: the best verified optimum of a solve, on as many nodes as it needs.

Notation
--------
*Level* ``k``: the NLP on ``N 2^k`` nodes (:mod:`ecd_opt.efficiency.levels`).
An optimum is *verified* when Ipopt converged and the fine-grid check
passed (:mod:`ecd_opt.efficiency.verification`); when its node and
fine-grid ``eta`` disagree (or a limit is broken between nodes) it is
re-solved on more nodes from its own point (:func:`refine`), at most up to
``solve.max_refinements``.

:func:`select` picks the best verified optimum of the landscape; the best
unverified ones (at most :data:`REFINE_CANDIDATES`, those whose node ``eta``
beats the best verified) are refined first and win only if they then
verify better. :func:`hold_padded` makes more harmonics never lose: the
verified optimum with fewer harmonics, padded, is itself a candidate.
"""

from __future__ import annotations

import logging
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .._nlp import NlpOutcome
from ._epigraph import with_spring
from .instance import Candidate, SolveInstance
from .landscape import Entry
from .local import LocalSolves
from .result import EfficiencyResult
from .verification import VerificationReport

__all__ = ["Refined", "Selection", "refine", "select", "hold_padded", "next_level",
           "REFINE_CANDIDATES"]

logger = logging.getLogger(__name__)

#: distinct unverified optima (best node eta first) re-solved on refined nodes
REFINE_CANDIDATES = 2


@dataclass(frozen=True)
class Refined:
    """A candidate after refinement, and the seconds its re-solves took."""

    candidate: Candidate
    seconds: float


@dataclass(frozen=True)
class Selection:
    """What :func:`select` chose.

    Attributes
    ----------
    chosen : Candidate
        The answer (verified when anything verified).
    seconds : float
        Time of the refined re-solves [s].
    refined : dict of int to Candidate
        The converged refined re-solves by entry index (their figures
        replace the base-node ones in the landscape).
    """

    chosen: Candidate
    seconds: float
    refined: Mapping[int, Candidate] = field(default_factory=dict)


def next_level(rep: VerificationReport, level: int, top: int, rtol: float) -> int:
    """The refinement level to solve next after the fine-grid check ``rep`` failed at ``level``.

    The node rule's error in ``E_in`` comes from the kinks of ``[P]^+`` and
    falls as ``N^-2``: on the default task the gap ``|eta_nodes - eta_fine|
    / eta_fine`` is 6.4e-3, 1.3e-3 and 3.4e-4 at 64, 128 and 256 nodes.
    When the efficiency check is the only failure, the answer is the first
    level whose predicted gap ``gap 4^-(k - level)`` is at most ``rtol / 2``
    (at least ``level + 1``, at most ``top``), so a level that would only
    fail again is skipped; otherwise (a limit between nodes) ``level + 1``.
    """
    nxt = level + 1
    if set(rep.failures) <= {"eta_nodes_vs_fine"} and np.isfinite(rep.eta_rel_diff):
        steps = np.log(max(rep.eta_rel_diff, 1e-300) / (0.5 * rtol)) / np.log(4.0)
        nxt = level + max(1, int(np.ceil(steps)))
    return min(nxt, top)


def refine(inst: SolveInstance, cand: Candidate, top: int | None = None) -> Refined:
    """Re-solve on more nodes from ``cand`` until the fine-grid check passes.

    Each refined solve starts from the coarser one's point. The next level
    is :func:`next_level`, at most ``top`` (default ``solve.max_refinements``).
    Multipliers are not carried over: spread to the finer nodes they cost
    0.97x to 2.6x the iterations of zero multipliers
    (``benchmarks/bench_refine.py``).
    """
    st = inst.config.solve
    top = st.max_refinements if top is None else top
    o, nlp, rep, level = cand.outcome, cand.nlp, cand.report, cand.level
    seconds = 0.0
    while o.success and rep.needs_refinement and level < top:
        level = next_level(rep, level, top, st.eta_rtol)
        logger.info("fine-grid check failed (%s): refining to level %d",
                    ", ".join(rep.failures), level)
        nlp_r = inst.nlp(level)
        z_b, T_b, _ = nlp.split(o.x)
        o = inst.solve_at(nlp_r, z_b, T_b, sp0=nlp.spring_of(o.x), q0=nlp.postures_of(o.x))
        seconds += o.seconds
        nlp = nlp_r
        rep = inst.verify(nlp, o)
    return Refined(Candidate(outcome=o, nlp=nlp, report=rep, level=level), seconds)


def select(inst: SolveInstance, local: LocalSolves, entries: Sequence[Entry],
           top: int | None = None) -> Selection:
    """The best verified optimum, after refining the promising unverified ones (to at most
    level ``top``, default ``solve.max_refinements``)."""
    outcomes, nlp0, base = local.outcomes, local.nlp, local.level
    chosen: Candidate | None = None
    best_eta = -np.inf
    for e in entries:
        if e.report.passed and not e.report.needs_refinement and e.report.eta_fine > best_eta:
            chosen = Candidate(outcomes[e.start], nlp0, e.report, base)
            best_eta = e.report.eta_fine
    refined: dict[int, Candidate] = {}
    fallback: Candidate | None = None
    seconds, tried = 0.0, 0
    for j, e in enumerate(entries):  # best node eta first
        rep = e.report
        if tried >= REFINE_CANDIDATES:
            break
        if not rep.needs_refinement or not rep.eta_nodes > best_eta:
            continue
        tried += 1
        own = Candidate(outcomes[e.start], nlp0, rep, base)
        r = refine(inst, own, top)
        seconds += r.seconds
        c = r.candidate
        if c.outcome.success:
            refined[j] = c
        # verified on the energy scale at the base nodes (a near-free motion whose
        # relative gap more nodes did not close): the better of the two verified ones
        ok = [x for x in (c, own) if x.outcome.success and x.report.passed]
        if ok and max(x.report.eta_fine for x in ok) > best_eta:
            chosen = max(ok, key=lambda x: x.report.eta_fine)
            best_eta = chosen.report.eta_fine
        elif fallback is None:
            fallback = c
    for j, e in enumerate(entries):  # verified on the energy scale, not refined (eta > 1)
        rep = e.report
        if j not in refined and rep.passed and rep.needs_refinement and rep.eta_fine > best_eta:
            chosen, best_eta = Candidate(outcomes[e.start], nlp0, rep, base), rep.eta_fine
    if chosen is None:
        chosen = fallback
    if chosen is None:  # nothing converged, or nothing refinable: the best iterate
        good = [k for k, o in enumerate(outcomes) if o.success]
        if good:
            best_k = min(good, key=lambda k: outcomes[k].f)
        else:
            counts = Counter(o.status for o in outcomes)
            common = counts.most_common(1)[0][0]
            best_k = next(k for k, o in enumerate(outcomes) if o.status == common)
        chosen = inst.candidate(nlp0, outcomes[best_k], base)
    return Selection(chosen=chosen, seconds=seconds, refined=refined)


def hold_padded(inst: SolveInstance, low: EfficiencyResult, z0: NDArray[np.float64],
                chosen: Candidate, level: int) -> Candidate:
    """More harmonics never lose: the padded lower optimum, when it verifies better, wins.

    The verified optimum ``low`` with fewer harmonics, padded (``z0``), is a
    feasible motion of this problem and verifies as ``low`` did
    (:func:`_padded`, at ``level``, where ``low`` was verified). It replaces
    ``chosen`` when ``chosen`` is unverified or verifies worse; the padded
    start's own Ipopt solve is one of the local starts (solved on the same
    level: on fewer nodes it may slide into a basin that cheats between
    them).
    """
    cand = _padded(inst, low, z0, level)
    if cand.verified and (not chosen.verified
                          or cand.report.eta_fine > chosen.report.eta_fine):
        return cand
    return chosen


def _padded(inst: SolveInstance, low: EfficiencyResult, z0: NDArray[np.float64],
            level: int) -> Candidate:
    """The padded lower optimum itself as an outcome at ``level`` (its own multipliers).

    The same motion as the verified lower optimum, so it verifies the
    same: the guarantee when no Ipopt solve of this problem does better.
    """
    nlp = inst.nlp(level)
    par = inst.par
    spring = np.asarray(low.spring, float)
    slack_par = with_spring(par, spring) if nlp.springs else par
    x = np.concatenate([z0, [low.T], nlp.slack_start(z0, low.T, slack_par, margin=0.0),
                        *([spring] if nlp.springs else []),
                        *([par[:2 * nlp.n_links]] if nlp.free_postures else [])])
    E_in = float(nlp.averages(x, par)[0])
    lam_x, lam_g = np.zeros(nlp.nx), np.zeros(nlp.ng)
    lam_x[nlp.n_free] = low.multipliers.get("T", 0.0)
    for row in ("ecd_class", "second_law"):
        lam_g[nlp.rows[row]] = low.multipliers.get(row, 0.0)
    g = np.asarray(nlp.solver.solver.get_function("nlp_g")(x, par), float).ravel()
    o = NlpOutcome(success=True, status=low.status,
                   message=f"{low.message} (lower-harmonic optimum, padded)", x=x,
                   f=E_in / float(par[-1]), g=g, lam_x=lam_x, lam_g=lam_g,
                   iterations=0, seconds=0.0, stats={"iter_count": 0})
    return inst.candidate(nlp, o, level)
