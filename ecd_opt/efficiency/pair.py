"""The pair of optima the main job compares: with and without the ECD constraints.

Notation
--------
``eta`` [-] efficiency, ``T`` [s] period, ``gamma`` [-] the second-law
weight. The *price of the second law* is ``eta_without - eta_with`` [-]:
what the ECD class and the averaged second-law inequality cost. The ECD
optimum is feasible without ECD, so ``eta_without >= eta_with`` must hold.

:func:`solve_pair` solves both problems, each screened globally and
independent of the other, so that a second process
(:class:`ecd_opt._side.SideProcess`) can solve the relaxed problem while
this one solves the ECD problem, with the same answers as one process
solving both. They are then *cross-seeded* (:func:`cross_seed`) so that
the price compares global answers, not two basins: the relaxed problem is
re-solved from the ECD optimum (which is feasible for it) when an ECD row
binds there or when that optimum is better (an ECD optimum where no ECD
row binds is a KKT point of the relaxed problem as well), and whenever the
relaxed optimum beats the ECD one the ECD solve is re-run from it (at most
:data:`CROSS_ROUNDS` rounds). With ``[springs]`` on, the rigid arm's
optimum on the same task is solved first: it is the saving's reference
and a start of both solves.
"""

from __future__ import annotations

import dataclasses
import logging
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from .._side import SideLost, SideProcess
from ..config.core import Config
from ..config.solve import SolveSettings
from ..config.springs import SpringSettings
from ..errors import ConvergenceWarning
from ..model import Model
from .certainty import carried
from .landscape import merge
from .problem import EfficiencyProblem, EfficiencyResult, shared_problem
from .statements import interface_prices, price_of_second_law
from .tolerance import eta_tolerance

__all__ = ["SolvedPair", "solve_pair", "cross_seed", "relaxed_from", "ecd_binds",
           "price_of_second_law", "interface_prices", "solve_without_ecd", "warm_problem",
           "CROSS_ROUNDS", "CROSS_RTOL"]

logger = logging.getLogger(__name__)

#: rounds of cross-seeding between the two solves
CROSS_ROUNDS = 3
#: a solve is re-run from the other's optimum only when that optimum is better by more than
#: this relative margin (far below the fine-grid accuracy ``solve.eta_rtol``; a tie is no
#: other basin)
CROSS_RTOL = 1e-6

Progress = Callable[[str], None]


@dataclass(frozen=True)
class SolvedPair:
    """The two optima of one task, cross-seeded, and what it took.

    Attributes
    ----------
    with_ecd, without_ecd : EfficiencyResult
        The optimum with the ECD class and second-law rows, and without.
    rigid : EfficiencyResult or None
        With ``[springs]`` on: the rigid arm's optimum (with ECD) on the same task.
    stats : dict
        Seconds of each stage (``rigid_seconds``, ``build_seconds``,
        ``with_ecd_seconds``, ``without_ecd_seconds``, ``cross_seed_seconds``, ...)
        and ``cross_seed_rounds``.
    problem : EfficiencyProblem
        The built problem both were solved on.
    """

    with_ecd: EfficiencyResult
    without_ecd: EfficiencyResult
    rigid: EfficiencyResult | None
    stats: dict[str, Any] = field(default_factory=dict)
    problem: EfficiencyProblem | None = field(default=None, repr=False, compare=False)


def solve_pair(config: Config, gamma: float, *, starts: int | None = None,
               model: Model | None = None, problem: EfficiencyProblem | None = None,
               side: SideProcess | None = None, progress: Progress | None = None
               ) -> SolvedPair:
    """The optimum with and without ECD of ``config``'s task, cross-seeded.

    The two solves are independent (each screened, from the same starts);
    with ``side`` the one without ECD runs there. After the ECD solve, the
    relaxed problem is solved from the ECD optimum when an ECD row binds
    there (while the other process finishes), then :func:`cross_seed`. The
    answers do not depend on ``side``.

    Parameters
    ----------
    config : Config
        The task, arm, drive and ``[solve]`` settings.
    gamma : float
        Second-law weight [-].
    starts : int, optional
        Multi-start count of both solves (default ``solve.starts``).
    model : ArmModel, optional
        Reuse a built model.
    problem : EfficiencyProblem, optional
        Reuse a built problem of ``config``'s structure (e.g. in a sweep).
    side : SideProcess, optional
        A second process, warmed with :func:`warm_problem`, for the solve without ECD.
    progress : callable, optional
        One line per finished solve.

    Returns
    -------
    SolvedPair
    """
    stats: dict[str, Any] = {}
    rigid: EfficiencyResult | None = None
    initial: list[tuple[Any, float]] = []
    if config.springs.enabled:  # the rigid arm on the same task, also the first start
        t = time.perf_counter()
        rigid_cfg = dataclasses.replace(config, springs=SpringSettings())
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            rigid = EfficiencyProblem.build(rigid_cfg, model=model).solve(
                gamma, ecd=True, starts=starts)
        stats["rigid_seconds"] = time.perf_counter() - t
        initial = [(rigid.z, rigid.T)] if rigid.success else []
    t = time.perf_counter()
    prob = EfficiencyProblem.build(config, model=model) if problem is None else problem
    stats["build_seconds"] = time.perf_counter() - t
    free_args: dict[str, Any] = {"ecd": False, "starts": starts, "initial": list(initial)}
    elsewhere = None if side is None else side.submit(solve_without_ecd, config, gamma,
                                                      free_args)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        t = time.perf_counter()
        res_ecd = prob.solve(gamma, config=config, ecd=True, starts=starts,
                             initial=list(initial))
        stats["with_ecd_seconds"] = time.perf_counter() - t
        _say(progress, _stage_line("with ECD", res_ecd, stats["with_ecd_seconds"]))
        t = time.perf_counter()  # cross-seeding's first re-solve, made while the other runs
        pre = (relaxed_from(prob, gamma, res_ecd, config=config)
               if res_ecd.success and ecd_binds(res_ecd) else None)
        stats["relaxed_from_ecd_seconds"] = time.perf_counter() - t
        t = time.perf_counter()
        if elsewhere is None:
            res_free = prob.solve(gamma, config=config, **free_args)
            stats["without_ecd_seconds"] = time.perf_counter() - t
        else:
            try:
                res_free, stats["without_ecd_seconds"] = elsewhere.result()
            except SideLost as exc:  # solved here instead: the same answer, later
                logger.warning("%s: solving without ECD in this process", exc)
                res_free = prob.solve(gamma, config=config, **free_args)
                elsewhere = None
                stats["without_ecd_seconds"] = time.perf_counter() - t
            stats["without_ecd_wait_seconds"] = time.perf_counter() - t
        _say(progress, _stage_line("without ECD", res_free, stats["without_ecd_seconds"])
             + ("" if elsewhere is None else " (in a second process)"))
        t = time.perf_counter()
        res_ecd, res_free, rounds = cross_seed(prob, gamma, res_ecd, res_free, config=config,
                                               free_seeded=False, relaxed=pre)
        stats["cross_seed_seconds"] = time.perf_counter() - t
        stats["cross_seed_rounds"] = rounds
    return SolvedPair(with_ecd=res_ecd, without_ecd=res_free, rigid=rigid, stats=stats,
                      problem=prob)


def warm_problem(config: Config) -> None:
    """Build ``config``'s efficiency problem in this process (a second process's first task)."""
    shared_problem(config)


def solve_without_ecd(config: Config, gamma: float, kwargs: dict[str, Any]
                      ) -> tuple[EfficiencyResult, float]:
    """``shared_problem(config).solve(gamma, config=config, **kwargs)`` and its seconds.

    The task :func:`solve_pair` hands a second process; convergence warnings
    are the caller's to judge from the result.
    """
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        res = shared_problem(config).solve(gamma, config=config, **kwargs)
    return res, time.perf_counter() - t0


def cross_seed(prob: EfficiencyProblem, gamma: float, ecd: EfficiencyResult,
               free: EfficiencyResult, rounds: int = CROSS_ROUNDS, *,
               config: Config | None = None, free_seeded: bool = True,
               relaxed: EfficiencyResult | None = None,
               ) -> tuple[EfficiencyResult, EfficiencyResult, int]:
    """Re-run each solve from the other's optimum while that helps; returns the re-solves made.

    The ECD optimum is feasible without ECD, so ``eta_free >= eta_ecd``
    must hold; a relaxed optimum above the ECD one (by more than
    :data:`CROSS_RTOL`) may lie in a basin the ECD solve missed. With
    ``free_seeded = False`` (the relaxed solve did not start from the ECD
    optimum) the relaxed problem is also re-solved from the ECD optimum when
    an ECD row binds there (:func:`ecd_binds`): the relaxed optimum of the
    ECD optimum's basin may then be better than both; ``relaxed`` is that
    re-solve when it was made already (:func:`relaxed_from`, counted as a
    re-solve). Each re-run starts only from the other optimum, on the nodes where it was
    verified (no screen, no local starts); it replaces the earlier answer only when
    it is verified and better, and the landscapes are merged. If the
    relaxed answer still ends below the ECD one, the ECD optimum itself,
    re-verified without ECD (:meth:`EfficiencyProblem.relax`), is the
    relaxed answer: ``eta_free >= eta_ecd`` by construction. ``config`` is
    the config of both solves (default: the one ``prob`` was built with).
    """
    made = 0
    seeded = free_seeded or not ecd_binds(ecd)
    if relaxed is not None:
        made, seeded = 1, True
        if relaxed.success and (not free.success or relaxed.eta > free.eta):
            free = _adopt(free, relaxed)
    for _ in range(rounds):
        changed = False
        if free.success and (not ecd.success or free.eta > ecd.eta * (1 + CROSS_RTOL)):
            again = prob.solve(gamma, config=config, ecd=True, starts=0, screen="none",
                               initial=[(free.z, free.T)], level=_level(free, config, prob))
            made += 1
            if again.success and (not ecd.success or again.eta > ecd.eta):
                ecd, changed = _adopt(ecd, again), True
        if ecd.success and (not seeded or not free.success
                            or ecd.eta > free.eta * (1 + CROSS_RTOL)):
            again = relaxed_from(prob, gamma, ecd, config=config)
            made += 1
            seeded = True
            if again.success and (not free.success or again.eta > free.eta):
                free, changed = _adopt(free, again), True
        if not changed:
            break
    if ecd.success and free.eta < ecd.eta:  # round-off or a worse basin: the ECD point wins
        relaxed = prob.relax(ecd, config=config)
        if relaxed.success:
            free = dataclasses.replace(relaxed, starts=free.starts,
                                       local_optima=merge(free.local_optima),
                                       screen=free.screen,
                                       certainty=carried(free.certainty, relaxed.certainty,
                                                         _tied(free, relaxed)))
    return ecd, free, made


def relaxed_from(prob: EfficiencyProblem, gamma: float, ecd: EfficiencyResult, *,
                 config: Config | None = None) -> EfficiencyResult:
    """The problem without ECD solved from the ECD optimum alone, on its verified nodes."""
    return prob.solve(gamma, config=config, ecd=False, starts=0, screen="none",
                      initial=[(ecd.z, ecd.T)], level=_level(ecd, config, prob))


def ecd_binds(r: EfficiencyResult) -> bool:
    """Whether the ECD class or the second-law row binds at the ECD optimum ``r``."""
    return bool(r.active.get("ecd_class", False) or r.active.get("second_law", False))


def _level(r: EfficiencyResult, config: Config | None, prob: EfficiencyProblem) -> int:
    """The refinement level ``r`` was verified at (where a re-run from it starts)."""
    cfg = prob.config if config is None else config
    return min(int(r.stats.get("refinements", 0)), cfg.solve.max_refinements)


def _adopt(old: EfficiencyResult, new: EfficiencyResult) -> EfficiencyResult:
    """``new`` as the answer, keeping the landscape, starts and screen of ``old`` too."""
    stats = dict(new.stats)
    stats["cross_seeded"] = True
    return dataclasses.replace(new, stats=stats, starts=old.starts + new.starts,
                               local_optima=merge(old.local_optima, new.local_optima),
                               screen=old.screen,
                               certainty=carried(old.certainty, new.certainty,
                                                 _tied(old, new)))


def _tied(old: EfficiencyResult, new: EfficiencyResult) -> bool:
    """Whether two answers are one within the tolerance of ``old``'s solve."""
    if not old.success:
        return False
    return eta_tolerance(old.config.solve if old.config is not None else SolveSettings()
                         ).tied(old.eta, new.eta)


def _say(progress: Progress | None, line: str) -> None:
    logger.info("%s", line)
    if progress is not None:
        progress(line)


def _stage_line(name: str, r: EfficiencyResult, seconds: float) -> str:
    st = r.stats
    ver = r.verification
    if r.success:
        verified = "verified on the fine grid"
    elif st.get("converged", 0) and ver is not None and not ver.passed:
        verified = f"fine-grid check failed ({', '.join(ver.failures)})"
    else:
        verified = f"not solved ({r.status.value})"
    return (f"efficiency {name}: {st.get('converged', 0)}/{st.get('starts', 0)} starts "
            f"converged, {st.get('refinements', 0)} refinement(s), {verified}, "
            f"{seconds:.1f} s")
