"""The main job of ``ecd-opt solve``: gamma, the optimum with and without ECD.

Notation
--------
``gamma_21 = sup E1_avg / E2_avg`` [-] (:mod:`ecd_opt.gamma`); ``eta`` [-]
efficiency, ``T`` [s] period, ``phi12_avg`` [W], ``E1_avg / E2_avg`` [-] at
each optimum. The *price of the second law* is ``eta_without - eta_with``
[-]: what the ECD class and the averaged second-law inequality cost.

:func:`run_job` computes ``gamma_21`` (unless ``solve.gamma`` is set),
solves the efficiency NLP with the ECD constraints, then without them, and
returns a :class:`JobResult`. Both solves are screened globally and
independent of each other, so that a second process (:func:`job_helper`)
can solve the relaxed problem while this one solves the ECD problem, with
the same answers as one process solving both. They are then
*cross-seeded* so that the price of the second law compares global answers,
not two basins: the relaxed problem is re-solved from the ECD optimum
(which is feasible for it) when an ECD row binds there or when that optimum
is better (an ECD optimum where no ECD row binds is a KKT point of the
relaxed problem as well), and whenever the relaxed optimum beats the ECD
one the ECD solve is re-run from it (at most :data:`CROSS_ROUNDS` rounds). Writing ``result.json``,
``trajectory.npz`` and the figures is :func:`ecd_opt.reports.write_job_outputs`;
this module only orchestrates.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from . import _worker
from ._helper import HelperLost, JobHelper, helper_wanted
from .config.core import Config
from .config.springs import SpringSettings
from .efficiency.landscape import merge
from .efficiency.problem import EfficiencyProblem, EfficiencyResult, check_efficiency_task
from .efficiency.springs import SpringReport, spring_report, spring_summary
from .errors import ConvergenceWarning, SolverError
from .gamma import GammaProblem, GammaResult, solve_gamma
from .model import ArmModel, build_arm_model
from .result import ResultContract
from .status import SolveStatus

__all__ = ["JobResult", "run_job", "price_of_second_law", "job_helper", "solve_both"]

logger = logging.getLogger(__name__)

#: rounds of cross-seeding between the two solves
CROSS_ROUNDS = 3
#: ``E_in < NEAR_FREE * W_out`` (``eta > 1000``) at the ECD optimum is reported as a
#: near-free motion: a lossless, spring-loaded arm needs almost no input energy
NEAR_FREE = 1e-3
#: a solve is re-run from the other's optimum only when that optimum is better by more than
#: this relative margin (far below the fine-grid accuracy ``solve.eta_rtol``; a tie is no
#: other basin)
CROSS_RTOL = 1e-6

Progress = Callable[[str], None]


def price_of_second_law(with_ecd: EfficiencyResult,
                        without_ecd: EfficiencyResult) -> dict[str, Any]:
    """Side-by-side figures of the two optima and ``eta_without - eta_with``.

    ``delta_eta`` and ``relative`` are NaN (``null`` in JSON) unless both
    optima are verified: a difference of unverified iterates means nothing.
    """
    def row(r: EfficiencyResult) -> dict[str, Any]:
        return {"success": r.success, "eta": r.eta, "T": r.T, "phi12_avg": r.phi12_avg,
                "energy_ratio": r.energy_ratio, "E_in": r.E_in}

    both = with_ecd.success and without_ecd.success
    d_eta = without_ecd.eta - with_ecd.eta if both else float("nan")
    return {"with_ecd": row(with_ecd), "without_ecd": row(without_ecd), "delta_eta": d_eta,
            "relative": d_eta / without_ecd.eta if both and without_ecd.eta else float("nan")}


@dataclass(frozen=True, repr=False)
class JobResult(ResultContract):
    """Outcome of the main job.

    Attributes
    ----------
    success : bool
        ``gamma`` known and both optima verified on the fine grid.
    status : SolveStatus
        Of the first failing part (gamma, with ECD, without ECD), else of
        the ECD optimum.
    message : str
        The matching solver message.
    stats : dict
        ``seconds`` of the whole job and of each part.
    gamma : float
        The second-law weight used [-].
    gamma_source : str
        ``"computed"`` (``gamma_21`` from :func:`solve_gamma`) or ``"config"``.
    gamma_result : GammaResult or None
        The gamma solve, when computed.
    with_ecd, without_ecd : EfficiencyResult
        The two optima.
    price_of_second_law : dict
        :func:`price_of_second_law` (also as ``price``).
    config : Config
        The configuration of the run.
    notes : tuple of str
        Plain-language remarks (e.g. why the second-law row cannot bind).
    rigid : EfficiencyResult or None
        With ``[springs]`` on: the rigid arm's optimum (with ECD) on the same task.
    springs : dict or None
        With ``[springs]`` on: :func:`~ecd_opt.efficiency.springs.spring_summary`
        of the ECD optimum (spring, its energy and torque, the saving).
    """

    success: bool
    status: SolveStatus
    message: str
    stats: dict[str, Any]
    gamma: float
    gamma_source: str
    gamma_result: GammaResult | None
    with_ecd: EfficiencyResult
    without_ecd: EfficiencyResult
    price_of_second_law: dict[str, Any]
    config: Config
    notes: tuple[str, ...] = ()
    rigid: EfficiencyResult | None = None
    springs: dict[str, Any] | None = None
    spring_report: SpringReport | None = field(default=None, compare=False)

    _headline: ClassVar[tuple[str, ...]] = ("gamma", "gamma_source", "eta_with_ecd",
                                            "eta_without_ecd", "delta_eta")
    _json_properties: ClassVar[tuple[str, ...]] = ("gamma_21",)
    _json_exclude: ClassVar[tuple[str, ...]] = ("spring_report",)

    @property
    def price(self) -> dict[str, Any]:
        """:attr:`price_of_second_law`."""
        return self.price_of_second_law

    @property
    def gamma_21(self) -> float | None:
        """``gamma_21`` when it was computed, else ``None``."""
        return None if self.gamma_result is None else self.gamma_result.gamma_21

    @property
    def eta_with_ecd(self) -> float:
        """``eta`` of the ECD optimum [-]."""
        return self.with_ecd.eta

    @property
    def eta_without_ecd(self) -> float:
        """``eta`` of the optimum without ECD [-]."""
        return self.without_ecd.eta

    @property
    def delta_eta(self) -> float:
        """The price of the second law, ``eta_without - eta_with`` (NaN unless both verified)."""
        return float(self.price_of_second_law["delta_eta"])

    def series(self, points: int | None = None) -> dict[str, Any]:
        """Time series of both optima: ``{"with_ecd": ..., "without_ecd": ...}``."""
        return {"with_ecd": self.with_ecd.series(points),
                "without_ecd": self.without_ecd.series(points)}

    def plot(self, ax: Any = None) -> Any:
        """The standard figure set of the ECD optimum (:meth:`EfficiencyResult.plot`)."""
        return self.with_ecd.plot(ax=ax)

    def summary(self) -> str:
        """The short table printed by ``ecd-opt solve``."""
        a, b = self.with_ecd, self.without_ecd
        src = "gamma_21, computed" if self.gamma_source == "computed" else "from config"

        def cells(fmt: str, get: Any) -> str:  # an unverified iterate is not a result
            return "".join(f"{get(r):{fmt}}" if r.success else f"{'-':>14s}" for r in (a, b))

        lines = [
            f"ecd-opt solve: {self.status.value} ({self.message}); "
            f"{self.config.drive.model} drive, W_out = {a.W_out:.6g} J",
            f"gamma = {self.gamma:.6g} ({src})",
            f"{'':22s}{'with ECD':>14s}{'without ECD':>14s}",
            f"{'eta':22s}" + cells("14.6g", lambda r: r.eta),
            f"{'E_in [J]':22s}" + cells("14.6g", lambda r: r.E_in),
            f"{'T [s]':22s}" + cells("14.6g", lambda r: r.T),
            f"{'phi12_avg [W]':22s}" + cells("14.4g", lambda r: r.phi12_avg),
            f"{'E1_avg / E2_avg':22s}" + cells("14.6g", lambda r: r.energy_ratio),
            f"{'verified':22s}" + "".join(
                f"{'yes' if r.success else r.status.value:>14s}" for r in (a, b)),
        ]
        if a.success and b.success:
            lines.append(f"price of the second law: delta eta = {self.price['delta_eta']:.3g}")
        else:
            lines.append("price of the second law: not available (an optimum is not verified; "
                         "result.json holds the solver's last iterates)")
        lines += _spring_lines(self.springs)
        lines += [f"local optima {what}: {r.landscape_line()}"
                  for what, r in (("with ECD", a), ("without ECD", b))]
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)


def run_job(
    config: Config | None = None,
    *,
    starts: int | None = None,
    model: ArmModel | None = None,
    problem: EfficiencyProblem | None = None,
    gamma_problem: GammaProblem | None = None,
    strict: bool = False,
    progress: Progress | None = None,
    helper: JobHelper | None = None,
) -> JobResult:
    """Compute gamma, then the efficiency optimum with and without ECD.

    Parameters
    ----------
    config : Config, optional
        The run (default: the embedded one).
    starts : int, optional
        Multi-start count of both efficiency solves (default ``solve.starts``).
    model : ArmModel, optional
        Reuse a built model.
    problem : EfficiencyProblem, optional
        Reuse a built efficiency NLP (its harmonics, nodes and
        ``tb_fraction`` must be those of ``config``), e.g. in a sweep.
    gamma_problem : GammaProblem, optional
        Reuse a built (free) gamma NLP for ``gamma_21``.
    strict : bool
        Raise :class:`SolverError` when gamma or an optimum is not converged
        and verified (default: return the result; check ``success``).
    progress : callable, optional
        Called with one line per finished stage (gamma, each efficiency
        solve with its starts, refinements and verification).
    helper : JobHelper, optional
        From :func:`job_helper` with this ``config``: the solve without ECD
        runs there while this process solves the ECD problem (the same
        answers as without it).

    Returns
    -------
    JobResult
        Without ``strict``, never raises on non-convergence.
    """
    t0 = time.perf_counter()
    config = Config() if config is None else config
    check_efficiency_task(config)
    model = build_arm_model() if model is None else model
    stats: dict[str, Any] = {}
    gres: GammaResult | None = None
    if config.solve.gamma is None:
        t = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            gres = solve_gamma(config, model=model, problem=gamma_problem)
        stats["gamma_seconds"] = time.perf_counter() - t
        gamma, source = float(gres.gamma_21), "computed"
        _say(progress, f"gamma_21 = {gamma:.9g} ({gres.status.value}, "
                       f"{len(gres.starts)} starts, {stats['gamma_seconds']:.1f} s)")
    else:
        gamma, source = float(config.solve.gamma), "config"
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
    res_ecd, res_free = solve_both(prob, gamma, config, starts=starts, initial=initial,
                                   helper=helper, progress=progress, stats=stats)
    stats["seconds"] = time.perf_counter() - t0
    notes = _notes(gres, gamma, res_ecd, res_free)
    limited = config.solve.tau_max is not None or config.solve.speed_max is not None
    if limited and not res_ecd.success:
        from .efficiency.limits import diagnose_limits

        notes.append(diagnose_limits(prob, config, gamma).message())
        _say(progress, notes[-1])
    parts = [(gres.success if gres is not None else True,
              gres.status if gres is not None else SolveStatus.SOLVED,
              gres.message if gres is not None else ""),
             (res_ecd.success, res_ecd.status, res_ecd.message),
             (res_free.success, res_free.status, res_free.message)]
    failed = [p for p in parts if not p[0]]
    status, message = (failed[0][1], failed[0][2]) if failed else (res_ecd.status,
                                                                   res_ecd.message)
    for w in notes:
        logger.info("%s", w)
    report = summary = None
    if config.springs.enabled:
        qA, qB = config.task.joint_endpoints(config.arm)
        ev = dataclasses.replace(prob.evaluator, config=config, qA=qA, qB=qB)
        report = spring_report(ev, res_ecd.trajectory, res_ecd.spring)
        summary = spring_summary(report, config.springs.mode, res_ecd, rigid)
    if failed and strict:
        raise SolverError(f"ecd-opt job: {status.value} ({message})")
    return JobResult(
        success=not failed, status=status, message=message, stats=stats, gamma=gamma,
        gamma_source=source, gamma_result=gres, with_ecd=res_ecd, without_ecd=res_free,
        price_of_second_law=price_of_second_law(res_ecd, res_free), config=config,
        notes=tuple(notes), rigid=rigid, springs=summary, spring_report=report,
    )


def solve_both(prob: EfficiencyProblem, gamma: float, config: Config, *,
               starts: int | None = None, initial: Sequence[tuple[Any, float]] = (),
               helper: JobHelper | None = None, progress: Progress | None = None,
               stats: dict[str, Any] | None = None,
               ) -> tuple[EfficiencyResult, EfficiencyResult]:
    """The optimum with and without ECD, cross-seeded: the efficiency steps of :func:`run_job`.

    The two solves are independent (each screened, from the same
    ``initial`` starts); with ``helper`` the one without ECD runs there. After
    the ECD solve, the relaxed problem is solved from the ECD optimum when an
    ECD row binds there (while the helper finishes), then :func:`cross_seed`.
    The answers do not depend on ``helper``.

    Parameters
    ----------
    prob : EfficiencyProblem
        Built for ``config``'s structure.
    gamma : float
        Second-law weight [-].
    config : Config
        The solves' config.
    starts : int, optional
        Multi-start count of both solves (default ``solve.starts``).
    initial : sequence of (z, T)
        Extra starts of both solves.
    helper : JobHelper, optional
        A second process (:func:`job_helper`) for the solve without ECD.
    progress : callable, optional
        One line per finished solve.
    stats : dict, optional
        Filled with the stages' seconds and ``cross_seed_rounds``.

    Returns
    -------
    tuple of EfficiencyResult
        ``(with_ecd, without_ecd)``.
    """
    stats = {} if stats is None else stats
    free_args: dict[str, Any] = {"ecd": False, "starts": starts, "initial": list(initial)}
    elsewhere = None if helper is None else helper.submit(_worker.helper_solve, config, gamma,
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
            except HelperLost as exc:  # solved here instead: the same answer, later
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
    return res_ecd, res_free


def _spring_lines(s: dict[str, Any] | None) -> list[str]:
    if s is None:
        return []

    def pair(x: list[float | None], fmt: str) -> str:
        return ", ".join("-" if v is None else f"{v:{fmt}}" for v in x)

    lines = [f"parallel springs ({s['mode']}): k = {pair(s['stiffness'], '.4g')} N m/rad, "
             f"q0 = {pair(s['rest'], '.4g')} rad",
             f"  peak stored energy {pair(s['energy_max'], '.4g')} J, peak spring torque "
             f"{pair(s['torque_max'], '.4g')} N m"]
    rig = s["rigid_optimum"]
    if rig is not None and np.isfinite(s["saving"]):
        lines.append(f"  rigid arm on the same task: eta = {rig['eta']:.6g}, E_in = "
                     f"{rig['E_in']:.6g} J; with springs E_in = {s['E_in']:.6g} J: "
                     f"saving {100 * s['saving']:.3g}% of the input energy")
    else:
        lines.append("  saving against the rigid arm: not available (an optimum is not verified)")
    return lines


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
                                       screen=free.screen)
    return ecd, free, made


def relaxed_from(prob: EfficiencyProblem, gamma: float, ecd: EfficiencyResult, *,
                 config: Config | None = None) -> EfficiencyResult:
    """The problem without ECD solved from the ECD optimum alone, on its verified nodes."""
    return prob.solve(gamma, config=config, ecd=False, starts=0, screen="none",
                      initial=[(ecd.z, ecd.T)], level=_level(ecd, config, prob))


def ecd_binds(r: EfficiencyResult) -> bool:
    """Whether the ECD class or the second-law row binds at the ECD optimum ``r``."""
    return bool(r.active.get("ecd_class", False) or r.active.get("second_law", False))


@contextlib.contextmanager
def job_helper(config: Config, *, plots: bool = True,
               started: JobHelper | None = None) -> Iterator[JobHelper | None]:
    """A second process for :func:`run_job` and the figures, or ``None`` when it would not pay.

    The process builds ``config``'s efficiency problem while the caller
    builds its own. ``None`` on one CPU or with ``solve.workers > 1``
    (:func:`ecd_opt._helper.helper_wanted`). Leaving the block closes the
    process; on an exception (an interrupt) it is terminated at once.

    Parameters
    ----------
    config : Config
        The job's config (validated).
    plots : bool
        Whether it will draw figures.
    started : JobHelper, optional
        A helper started earlier, without a warm-up task (the ``ecd-opt``
        script starts one first thing); this block takes it over (and
        closes it when it is not wanted).

    Yields
    ------
    JobHelper or None
    """
    if not helper_wanted(config.solve.n_workers):
        if started is not None:
            started.close(abort=True)
        yield None
        return
    try:
        helper = JobHelper() if started is None else started
    except (OSError, RuntimeError, ValueError) as exc:  # no second process here: one does all
        logger.warning("no second process for the job (%s): solving in this one", exc)
        yield None
        return
    with helper:
        helper.warm(_worker.helper_warm, config, plots)
        yield helper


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
                               screen=old.screen)


def _notes(gres: GammaResult | None, gamma: float, a: EfficiencyResult,
           b: EfficiencyResult) -> list[str]:
    notes = []
    if gres is not None and not gres.success:
        notes.append(f"gamma_21 solve did not converge ({gres.message})")
    if np.isfinite(a.E_in) and 0.0 <= a.E_in < NEAR_FREE * a.W_out:
        notes.append(
            f"near-free motion: the optimum needs E_in = {a.E_in:.3g} J for W_out = "
            f"{a.W_out:.3g} J (eta = {a.eta:.3g}); gravity, the task force and the springs are "
            "conservative, so without losses the arm can almost oscillate through A and B by "
            "itself and eta has no finite maximum (a fine-grid check of so small an E_in is "
            "relative to almost nothing); add friction (drive.viscous, drive.coulomb) or "
            "copper loss for a meaningful optimum")
    if not a.success:  # what binds at an unverified iterate is no finding
        return notes
    if not a.active.get("second_law", False):
        notes.append(
            f"the second-law row does not bind: E1_avg / E2_avg = {a.energy_ratio:.4g} < "
            f"gamma = {gamma:.4g}, so with phi12_avg >= 0 it is implied by the ECD class "
            "(with gamma = gamma_21, the sup of that ratio, it can never bind)")
    else:
        notes.append(f"the second-law row binds (E1_avg / E2_avg = {a.energy_ratio:.4g}, "
                     f"gamma = {gamma:.4g})")
    if a.active.get("ecd_class", False):
        notes.append(f"the ECD class bound binds: phi12_avg = {a.phi12_avg:.3g} W at "
                     f"phi_min = {a.phi_min:.3g} W")
    tol = max(a.verification.eta_rel_diff if a.verification else 0.0, 1e-9)
    if a.success and b.success and b.eta < a.eta * (1 - 2 * tol):
        notes.append("the relaxed optimum is below the ECD one: a local optimum of the "
                     "relaxed problem")
    return notes
