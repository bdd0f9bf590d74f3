"""Further searches where the starts of a solve disagree.

Notation
--------
A *basin* is a distinct local optimum of the landscape
(:mod:`ecd_opt.efficiency.landscape`), ``eta`` [-] its fine-grid
efficiency. The starts of the first search (the screen's candidates,
origin ``"screen"``, and the local starts, ``"local"``) *disagree* when
Ipopt takes them into basins whose ``eta`` differ by more than the
tolerance of :mod:`ecd_opt.efficiency.tolerance` (tied basins are one
answer, as the default problem's two tied optima are): the landscape has
competing basins, and another seed of the screen may single out another
one (on the ``far-gearing`` and ``el-elbow-tb0.4`` problems of
``benchmarks/bench_global_round2.py`` seeds ended in optima 3% and 26%
apart, and a seed whose screen candidates all reached one
basin had local starts in another).

:func:`search_more` then solves the first screen's next far-apart
candidates (its reserve, :attr:`~ecd_opt.efficiency.starts.StartSet.reserve`,
origin ``"screen_reserve"``) and :data:`SECOND_POLISH_FACTOR` times
``solve.polish`` candidates of a screen with another seed (``solve.seed +``
:data:`SECOND_SEED_OFFSET`, origin ``"second_screen"``); a further screen
(seed ``solve.seed + r`` :data:`SECOND_SEED_OFFSET` in search ``r``, at
most :data:`MORE_SEARCHES` after the first) only while the last one found
a better answer: the search stops when it stagnates. A further search's
answer replaces the earlier one only when it verifies better by more than
``solve.eta_rtol`` (within it, the same answer). Where the starts agree
nothing more is spent. Measured on that suite (5 seeds, the pair): hits
3/5 -> 5/5 on ``far-gearing``, 1/5 -> 2/5 on ``el-elbow-tb0.4``
(``docs/efficiency.md``). How sure the answer then is:
:mod:`ecd_opt.efficiency.certainty`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..batch import ScreenEvaluator
from ..result import StartRecord
from .certainty import SECOND_ORIGINS
from .instance import SolveInstance
from .landscape import C_ATOL, T_RTOL, Entry, LocalOptimum, survey, with_refined
from .local import LocalSolves, solve_local
from .refine import Selection, select
from .starts import Point, StartPlan, StartSet, screened_candidates
from .tolerance import EtaTolerance, eta_tolerance

__all__ = ["Searched", "disagree", "search_more", "SECOND_SEED_OFFSET", "SECOND_POLISH_FACTOR",
           "MORE_SEARCHES", "FIRST_ORIGINS"]

#: the screen of search ``r`` (the first is 0) has the seed ``solve.seed`` plus ``r`` times this
SECOND_SEED_OFFSET = 7919
#: searches after the first at most (one more only when the last found a better answer)
MORE_SEARCHES = 2
#: origins of the starts whose basins decide whether the first search disagrees
FIRST_ORIGINS = ("screen", "local")
#: the second screen hands Ipopt this many times ``solve.polish`` candidates
SECOND_POLISH_FACTOR = 2


@dataclass(frozen=True)
class Searched:
    """The local stage, landscape and selection after :func:`search_more`.

    Attributes
    ----------
    local : LocalSolves
        Every start's outcome (the further searches' after the first's).
    entries : tuple of Entry
        The landscape, refined figures in place; a basin that both searches
        reached is one entry with the starts of both.
    selection : Selection
        The answer.
    screen_seeds : tuple of int
        The seeds of the screens of the searches after the first (empty: none ran).
    """

    local: LocalSolves
    entries: tuple[Entry, ...]
    selection: Selection
    screen_seeds: tuple[int, ...] = ()


def disagree(entries: Sequence[Entry], records: Sequence[StartRecord],
             tol: EtaTolerance) -> bool:
    """Whether the starts of the first search (the screen's candidates and the local
    starts) ended in basins whose ``eta`` differ by more than ``tol`` (tied basins are one
    answer)."""
    first = {r.index for r in records if r.origin in FIRST_ORIGINS}
    etas: list[float] = []
    for e in entries:
        eta = e.optimum.eta
        if first & set(e.optimum.starts) and np.isfinite(eta):
            if not any(tol.tied(eta, x) for x in etas):
                etas.append(eta)
    return len(etas) > 1


def search_more(inst: SolveInstance, plan: StartPlan, screener: ScreenEvaluator,
                first: Searched, reserve: Sequence[Point] = ()) -> Searched:
    """More searches while the first one's starts disagree (else ``first``).

    The second search solves ``reserve`` and the candidates of a screen
    with another seed; a further one (at most :data:`MORE_SEARCHES` in all)
    runs only when the last found a better answer (it stops on stagnation).

    Parameters
    ----------
    inst : SolveInstance
        The solve.
    plan : StartPlan
        Its start plan (search ``r``'s screen has the seed ``plan.seed + r``
        :data:`SECOND_SEED_OFFSET`).
    screener : ScreenEvaluator
        Node-level figures of many candidates.
    first : Searched
        The first search: its local stage, landscape (refined figures in
        place) and selection.
    reserve : sequence of (z, T)
        The first screen's next candidates (:attr:`StartSet.reserve`), solved
        first (origin ``"screen_reserve"``).

    Returns
    -------
    Searched
        ``first`` when its starts agree (or there is no screen).
    """
    st = inst.config.solve
    if (plan.method == "none" or st.polish == 0
            or not disagree(first.entries, first.local.records, eta_tolerance(st))):
        return first
    out = first
    for r in range(1, MORE_SEARCHES + 1):
        seed = plan.seed + r * SECOND_SEED_OFFSET
        cands, _ = screened_candidates(inst, dataclasses.replace(plan, seed=seed), screener,
                                       SECOND_POLISH_FACTOR * st.polish)
        extra = tuple(reserve) if r == 1 else ()
        before = out.selection.chosen
        out = _searched(inst, plan, out, StartSet(
            points=(*extra, *cands), screen=None,
            origins=(SECOND_ORIGINS[0],) * len(extra) + (SECOND_ORIGINS[1],) * len(cands)))
        out = dataclasses.replace(out, screen_seeds=(*out.screen_seeds, seed))
        if out.selection.chosen is before:  # nothing better: the search has stagnated
            break
    return out


def _searched(inst: SolveInstance, plan: StartPlan, done: Searched, starts: StartSet
              ) -> Searched:
    """``done`` and Ipopt from ``starts``: one landscape, the better answer (by more than
    ``solve.eta_rtol``; within it, ``done``'s)."""
    local, sel = done.local, done.selection
    if not starts.points:
        return done
    local2 = solve_local(inst, starts, local.level, plan.workers)
    entries2 = survey(inst, local2)
    sel2 = select(inst, local2, entries2)
    entries2 = with_refined(entries2, sel2.refined)
    chosen, c2 = sel.chosen, sel2.chosen
    rtol = inst.config.solve.eta_rtol
    if c2.verified and (not chosen.verified
                        or c2.report.eta_fine > chosen.report.eta_fine * (1.0 + rtol)):
        chosen = c2
    n1 = len(local.outcomes)
    joined = LocalSolves(
        nlp=local.nlp, level=local.level, outcomes=local.outcomes + local2.outcomes,
        records=local.records + tuple(dataclasses.replace(r, index=r.index + n1)
                                      for r in local2.records))
    return Searched(joined, _joined(done.entries, entries2, n1),
                    Selection(chosen=chosen, seconds=sel.seconds + sel2.seconds),
                    done.screen_seeds)


def _joined(first: Sequence[Entry], second: Sequence[Entry], offset: int) -> tuple[Entry, ...]:
    """One landscape of two searches: a basin of the second (start indices shifted by
    ``offset``) that is one of the first adds its starts to it."""
    out = list(first)
    for e in second:
        o = e.optimum
        starts = tuple(k + offset for k in o.starts)
        for j, f in enumerate(out):
            p = f.optimum
            if _same(p, o):
                out[j] = dataclasses.replace(f, optimum=dataclasses.replace(
                    p, starts=p.starts + starts, count=p.count + len(starts)))
                break
        else:
            out.append(Entry(start=e.start + offset, report=e.report,
                             optimum=dataclasses.replace(o, starts=starts)))
    return tuple(out)


def _same(a: LocalOptimum, b: LocalOptimum) -> bool:
    """One basin: the landscape's tolerances on ``T`` and the free coefficients."""
    return (abs(a.T - b.T) <= T_RTOL * abs(a.T) and a.z.shape == b.z.shape
            and float(np.max(np.abs(a.z - b.z), initial=0.0)) <= C_ATOL)
