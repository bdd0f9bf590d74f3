"""The main job of ``ecd-opt solve``: gamma, the optimum with and without ECD.

Notation
--------
``gamma_21 = sup E1_avg / E2_avg`` [-] (:mod:`ecd_opt.gamma`); ``eta`` [-]
efficiency, ``T`` [s] period, ``phi12_avg`` [W], ``E1_avg / E2_avg`` [-] at
each optimum. The *price of the second law* is ``eta_without - eta_with``
[-]: what the ECD class and the averaged second-law inequality cost.

:func:`run_job` orders the stages: the config, ``gamma_21`` (unless
``solve.gamma`` is set, :func:`ecd_opt.gamma.solve_gamma`), the pair of
optima with and without ECD (:func:`ecd_opt.efficiency.pair.solve_pair`,
which screens, solves, cross-seeds and verifies), the ``eta_T`` curve
(:func:`ecd_opt.efficiency.period_stage.along_period`, which adopts a better
period's motion), the harmonics, the statements within one tolerance (the
price, what binds, time symmetry: :mod:`ecd_opt.efficiency.statements`,
:mod:`ecd_opt.symmetry`), and the spring summary; it returns a
:class:`JobResult`. It makes no
optimisation decision of its own. Writing ``result.json``,
``trajectory.npz`` and the figures is
:func:`ecd_opt.reports.write_job_outputs`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import time
import warnings
from collections.abc import Callable, Collection, Iterator
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ._side import SideProcess, side_process_pays
from .booking import link_gamma_note, shoulder_spring
from .config.core import Config, resolve_config
from .config.drive import DriveParams
from .efficiency.continuation import HarmonicContinuation, continue_pair, probe_next_level
from .efficiency.fixed_period import EtaAlongPeriod
from .efficiency.landscape import LocalOptimum
from .efficiency.limits import diagnose_limits
from .efficiency.near_free import NEAR_FREE, NearFree, near_free
from .efficiency.pair import price_of_second_law, solve_pair, warm_problem
from .efficiency.period_stage import ETA_T_POINTS, along_period
from .efficiency.problem import (
    EfficiencyProblem,
    EfficiencyResult,
    check_efficiency_task,
    default_gamma,
)
from .efficiency.springs import SpringReport, spring_report, spring_summary
from .efficiency.statements import binding_rows
from .efficiency.tolerance import EtaTolerance, eta_tolerance
from .errors import ConvergenceWarning, SolverError
from .gamma import GammaProblem, GammaResult, solve_gamma
from .model import ArmModel, Model, build_model
from .result import ResultContract
from .status import SolveStatus
from .symmetry import TimeSymmetry, time_symmetry

__all__ = ["JobResult", "run_job", "NEAR_FREE"]

logger = logging.getLogger(__name__)


Progress = Callable[[str], None]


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
        ``"computed"`` (``gamma_21`` from :func:`solve_gamma`), ``"config"``, or
        ``"unbounded"`` (``gamma = inf``: ``[ecd] spring_energy = "link"`` with a
        shoulder spring, :mod:`ecd_opt.booking`; the second-law row is vacuous).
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
    harmonics : HarmonicContinuation or None
        ``eta`` against the harmonics: with ``[fourier] harmonics = "auto"``
        the continuation the two optima come from (then :attr:`config` is
        the config of its last level, with that many harmonics and nodes:
        the one that evaluates the stored optima); with ``next_level`` the
        probe of one level above (the optima stay those of the config).
    problem : EfficiencyProblem or None
        The problem the optima were solved on (not written by :meth:`to_dict`).
    eta_T : EtaAlongPeriod or None
        ``eta*(T)`` at fixed periods around the ECD optimum (the ``eta_T`` stage,
        :func:`~ecd_opt.efficiency.period_stage.along_period`; ``None`` when
        ``run_job(periods=0)``): none of its points is above the optimum unless
        the stage could not adopt it. With ``[fourier] harmonics = "auto"`` the
        curve of the first level, before the continuation (which never lowers
        ``eta``), so the continuation starts from the adopted motion.
    eta_T_adopted : tuple of float
        The periods [s] of the curve whose motion became the ECD optimum.
    tolerance : EtaTolerance or None
        The statement tolerance of every comparison printed
        (:mod:`ecd_opt.efficiency.tolerance`).
    time_symmetry : dict or None
        :class:`~ecd_opt.symmetry.TimeSymmetry` of each optimum about ``t_b``
        (``with_ecd``, ``without_ecd``).
    ecd_rows : dict or None
        Whether each ECD row is active, binds or is met by symmetry
        (:func:`~ecd_opt.efficiency.statements.binding_rows`).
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
    harmonics: HarmonicContinuation | None = None
    problem: EfficiencyProblem | None = field(default=None, compare=False, repr=False)
    eta_T: EtaAlongPeriod | None = None
    eta_T_adopted: tuple[float, ...] = ()
    tolerance: EtaTolerance | None = None
    time_symmetry: dict[str, TimeSymmetry] | None = None
    ecd_rows: dict[str, dict[str, Any]] | None = None

    _headline: ClassVar[tuple[str, ...]] = ("gamma", "gamma_source", "eta_with_ecd",
                                            "eta_without_ecd", "delta_eta")
    _json_properties: ClassVar[tuple[str, ...]] = ("gamma_21", "near_free")
    _json_exclude: ClassVar[tuple[str, ...]] = ("spring_report", "problem")

    @property
    def price(self) -> dict[str, Any]:
        """:attr:`price_of_second_law`."""
        return self.price_of_second_law

    @property
    def gamma_21(self) -> float | None:
        """``gamma_21`` when it was computed, else ``None``."""
        return None if self.gamma_result is None else self.gamma_result.gamma_21

    @property
    def near_free(self) -> NearFree | None:
        """The ECD optimum as a near-free motion (``E_in < NEAR_FREE W_out``), else ``None``:
        its share of ``W_out`` and whether a loss of the drive bounds ``eta``
        (:mod:`ecd_opt.efficiency.near_free`)."""
        a = self.with_ecd
        return near_free(a.E_in, a.W_out, self.config.drive)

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

    def plot(self, names: Collection[str] | None = None, *, ax: None = None) -> dict[str, Any]:
        """The figures ``ecd-opt solve`` draws of the job, as a dict of figures by name.

        The ECD optimum with the optimum without ECD overlaid (when it succeeded),
        :meth:`EfficiencyResult.plot` with ``free=self.without_ecd``.

        Parameters
        ----------
        names : collection of str, optional
            Draw only these (default: all).
        ax : None
            Not taken (a ``TypeError`` names what to use), as in
            :meth:`EfficiencyResult.plot`.

        Returns
        -------
        dict of str to matplotlib.figure.Figure
        """
        return self.with_ecd.plot(names, free=self.without_ecd, ax=ax)

    def summary(self) -> str:
        """The short table printed by ``ecd-opt solve``."""
        a, b = self.with_ecd, self.without_ecd
        src = {"computed": "gamma_21, computed", "unbounded": "gamma_21 unbounded under the "
               "link booking"}.get(self.gamma_source, "from config")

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
            *(f"{f'phi{i + 1}{i + 2}_avg [W]':22s}" + cells("14.4g", lambda r, i=i: r.phi_avg[i])
              for i in range(1, a.n_links - 1)),
            f"{'E1_avg / E2_avg':22s}" + cells("14.6g", lambda r: r.energy_ratio),
            f"{'verified':22s}" + "".join(
                f"{'yes' if r.success else r.status.value:>14s}" for r in (a, b)),
        ]
        lines.append(f"price of the second law: {self.price['statement']}")
        if self.tolerance is not None:
            tol = self.tolerance
            lines.append(f"tolerance of every comparison: rtol = eta_rtol + tol = {tol.rtol:.6g}"
                         f" (two optima within {tol.bound(a.eta, b.eta):.2g} in eta are tied)")
        lines += _symmetry_lines(self.time_symmetry)
        lines += _period_lines(self.eta_T, self.eta_T_adopted, a)
        lines += _spring_lines(self.springs)
        lines += _harmonics_lines(self.harmonics)
        lines += [f"local optima {what}: {r.landscape_line()}"
                  for what, r in (("with ECD", a), ("without ECD", b))]
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)


@contextlib.contextmanager
def second_process(config: Config, *,
                   started: SideProcess | None = None) -> Iterator[SideProcess | None]:
    """A second process warmed with ``config``'s efficiency problem, for :func:`run_job`
    (its ``side=``) and :func:`ecd_opt.reports.write_job_outputs`, or ``None`` where it
    would not pay (one CPU, or ``solve.workers > 1``).

    The solve without ECD then runs there while this process solves the ECD problem;
    the answers are the same bit for bit. The process is started with ``spawn``: a
    script that uses it guards its entry point with ``if __name__ == "__main__":``.
    Leaving the block closes the process; on an exception (an interrupt) it is ended at
    once. If it cannot start, a warning is logged and ``None`` is yielded.

    Parameters
    ----------
    config : Config
        The job's config (validated).
    started : SideProcess, optional
        A process started earlier; this block takes it over (and closes it when it does
        not pay).

    Examples
    --------
    >>> with second_process(cfg) as side:             # doctest: +SKIP
    ...     job = run_job(cfg, side=side)
    """
    if not side_process_pays(config.solve.n_workers):
        if started is not None:
            started.close(abort=True)
        yield None
        return
    try:
        side = SideProcess() if started is None else started
    except (OSError, RuntimeError, ValueError) as exc:  # no second process here: one does all
        logger.warning("no second process for the job (%s): solving in this one", exc)
        yield None
        return
    with side:
        side.submit(warm_problem, config)
        yield side


def run_job(
    config: Config | str | os.PathLike[str] | None = None,
    *,
    starts: int | None = None,
    model: Model | None = None,
    problem: EfficiencyProblem | None = None,
    gamma_problem: GammaProblem | None = None,
    strict: bool = False,
    progress: Progress | None = None,
    side: SideProcess | None = None,
    next_level: bool = False,
    periods: int = ETA_T_POINTS,
    **overrides: Any,
) -> JobResult:
    """Compute gamma, then the efficiency optimum with and without ECD.

    With ``[fourier] harmonics = "auto"`` both optima are then continued to
    more harmonics (:func:`~ecd_opt.efficiency.continuation.continue_pair`).

    Parameters
    ----------
    config : Config, path-like or None
        The run: a config, a TOML file, or ``None`` for the embedded one.
    starts : int, optional
        Multi-start count of both efficiency solves (default ``solve.starts``).
    model : ArmModel or ChainModel, optional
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
    side : SideProcess, optional
        A second process warmed with this ``config``
        (:func:`ecd_opt.efficiency.pair.warm_problem`): the solve without ECD
        runs there while this process solves the ECD problem, and half of the
        ``eta_T`` periods (the same answers as without it).
    next_level : bool
        With a fixed number of harmonics, also solve the level above once
        from the ECD optimum (:func:`~ecd_opt.efficiency.continuation.probe_next_level`):
        what more harmonics would give (``ecd-opt solve`` does).
    periods : int
        Fixed periods of the ``eta_T`` stage
        (:func:`~ecd_opt.efficiency.period_stage.along_period`: ``eta*(T)``
        around the ECD optimum; a better motion it finds becomes the answer);
        0 skips it (then :attr:`JobResult.eta_T` is ``None``; a sweep does), as does an
        ECD optimum that is not verified.
    **overrides
        Keys of ``[solve]`` for this run, as ``ecd-opt solve``'s options set them
        (``seed``, ``T_min``, ``T_max``, ``tau_max``, ``speed_max``, ``q_min``,
        ``q_max``, ``phi_min`` ...), validated like the file; an unknown key raises
        :class:`~ecd_opt.errors.InputError` naming the closest one.

    Returns
    -------
    JobResult
        Without ``strict``, never raises on non-convergence.
    """
    t0 = time.perf_counter()
    config = resolve_config(config, **overrides)
    check_efficiency_task(config)
    chain = config.n_links != 2
    model = build_model(config.n_links) if model is None else model
    stats: dict[str, Any] = {}
    gres: GammaResult | None = None
    if config.solve.gamma is None and config.ecd.springs_to_links and shoulder_spring(config):
        gamma, source = float("inf"), "unbounded"  # the link booking's gamma_21 (booking notes)
        _say(progress, "gamma_21 = inf (spring_energy = link with a shoulder spring)")
    elif config.solve.gamma is None and chain:  # gamma_21 of the chain's first interface
        t = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            gamma = default_gamma(config)
        stats["gamma_seconds"] = time.perf_counter() - t
        source = "computed"
        _say(progress, f"gamma_21 = {gamma:.9g} (chain of {config.n_links} links, interface "
                       f"12; {stats['gamma_seconds']:.1f} s)")
    elif config.solve.gamma is None:
        t = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            gres = solve_gamma(config, model=model if isinstance(model, ArmModel) else None,
                               problem=gamma_problem)
        stats["gamma_seconds"] = time.perf_counter() - t
        gamma, source = float(gres.gamma_21), "computed"
        _say(progress, f"gamma_21 = {gamma:.9g} ({gres.status.value}, "
                       f"{len(gres.starts)} starts, {stats['gamma_seconds']:.1f} s)")
    else:
        gamma, source = float(config.solve.gamma), "config"
    pair = solve_pair(config, gamma, starts=starts, model=model, problem=problem, side=side,
                      progress=progress)
    stats.update(pair.stats)
    res_ecd, res_free, rigid = pair.with_ecd, pair.without_ecd, pair.rigid
    problem, harmonics, solved = pair.problem, None, config
    curve: EtaAlongPeriod | None = None
    adopted: tuple[float, ...] = ()
    if periods and problem is not None and res_ecd.success:  # a curve of an optimum
        # with harmonics = "auto" the curve is the first level's, so that the continuation
        # starts from (and its table ends at) the answer
        stage = along_period(problem, gamma, res_ecd, res_free, config=config, count=periods,
                             side=side)
        res_ecd, res_free, curve, adopted = (stage.with_ecd, stage.without_ecd, stage.curve,
                                             stage.adopted)
        pair = dataclasses.replace(pair, with_ecd=res_ecd, without_ecd=res_free)
        stats.update(stage.stats)
        _say(progress, _period_lines(curve, adopted, res_ecd)[0]
             + f" ({stage.stats['eta_T_seconds']:.1f} s)")
    t = time.perf_counter()
    if config.fourier.auto:  # the pair followed up the ladder of harmonics
        cont = continue_pair(pair, gamma, config, progress=progress)
        res_ecd, res_free, problem = cont.with_ecd, cont.without_ecd, cont.problem
        harmonics = cont.continuation
        solved = problem.config
    stats["harmonics_seconds"] = time.perf_counter() - t
    t = time.perf_counter()
    if not config.fourier.auto and next_level:
        harmonics = probe_next_level(res_ecd, gamma, config, model=model)
        if harmonics is not None:
            _say(progress, f"more harmonics: {harmonics.message}")
    stats["harmonics_seconds"] += time.perf_counter() - t
    stats["seconds"] = time.perf_counter() - t0
    tol = eta_tolerance(solved.solve)
    f = solved.task.tb_fraction
    sym = {"with_ecd": time_symmetry(res_ecd.c, res_ecd.harmonics, f),
           "without_ecd": time_symmetry(res_free.c, res_free.harmonics, f)}
    rows = binding_rows(res_ecd, res_free, symmetric=sym["with_ecd"].symmetric, tolerance=tol)
    price = price_of_second_law(res_ecd, res_free, tol)
    notes = _notes(gres, gamma, res_ecd, res_free, drive=config.drive, rows=rows,
                   symmetry=sym["with_ecd"], price=price)
    booked = link_gamma_note(config) if config.solve.gamma is None else None
    if booked:
        notes.insert(0, booked)
    limited = config.solve.tau_max is not None or config.solve.speed_max is not None
    if limited and not res_ecd.success and problem is not None:
        notes.append(diagnose_limits(problem, solved, gamma).message())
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
    if config.springs.enabled and problem is not None:
        if chain:  # the optimum's own postures at A and B (free postures: the NLP's)
            q, _, _ = res_ecd.trajectory.evaluate([0.0, config.task.tb_fraction * res_ecd.T])
            qA, qB = q[:, 0], q[:, 1]
        else:
            qA, qB = config.task.joint_endpoints(config.arm)
        ev = dataclasses.replace(problem.evaluator, config=solved, qA=qA, qB=qB)
        report = spring_report(ev, res_ecd.trajectory, res_ecd.spring)
        summary = spring_summary(report, config.springs.mode, res_ecd, rigid)
    if failed and strict:
        raise SolverError(f"ecd-opt job: {status.value} ({message})")
    return JobResult(
        success=not failed, status=status, message=message, stats=stats, gamma=gamma,
        gamma_source=source, gamma_result=gres, with_ecd=res_ecd, without_ecd=res_free,
        price_of_second_law=price, config=solved,
        notes=tuple(notes), rigid=rigid, springs=summary, spring_report=report,
        harmonics=harmonics, problem=problem, eta_T=curve, eta_T_adopted=tuple(adopted),
        tolerance=tol, time_symmetry=sym, ecd_rows=rows,
    )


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


def _harmonics_lines(h: HarmonicContinuation | None) -> list[str]:
    if h is None:
        return []
    if h.probe:
        return [f"more harmonics: {h.message}", f"  {h.verdict}"]
    return ["eta against the harmonics (with ECD):", *(f"  {x}" for x in h.table()),
            f"  {h.message}", f"  {h.verdict}"]


def _symmetry_lines(sym: dict[str, TimeSymmetry] | None) -> list[str]:
    if sym is None:
        return []

    def word(s: TimeSymmetry) -> str:
        return (f"{'symmetric' if s.symmetric else 'not symmetric'} "
                f"(asymmetry {s.asymmetry:.2g}, tolerance {s.rtol:.2g})")

    return [f"time symmetry about t_b: with ECD {word(sym['with_ecd'])}, "
            f"without ECD {word(sym['without_ecd'])}"]


def _period_lines(curve: EtaAlongPeriod | None, adopted: tuple[float, ...],
                  a: EfficiencyResult) -> list[str]:
    if curve is None:
        return []
    best = curve.best()
    n = int(curve.success.sum())
    if best is None:
        return [f"eta against T: none of the {curve.T.size} fixed periods verified"]
    line = (f"eta against T ({n}/{curve.T.size} fixed periods verified, result.json eta_T): "
            f"best eta {best.eta:.8g} at T = {best.T:.4g} s")
    if a.success and best.eta <= a.eta:
        line += ", none above the optimum"
    elif a.success:
        line += f", {best.eta - a.eta:.2g} above the optimum (its free-T re-solve ended lower)"
    if adopted:
        line += ("; the optimum was adopted from the curve at T = "
                 + ", ".join(f"{x:.4g}" for x in adopted) + " s")
    return [line]


def _notes(gres: GammaResult | None, gamma: float, a: EfficiencyResult,
           b: EfficiencyResult, drive: DriveParams | None = None, *,
           rows: dict[str, dict[str, Any]] | None = None,
           symmetry: TimeSymmetry | None = None,
           price: dict[str, Any] | None = None) -> list[str]:
    notes = []
    if gres is not None and not gres.success:
        notes.append(f"gamma_21 solve did not converge ({gres.message})")
    free = near_free(a.E_in, a.W_out, drive)
    if free is not None:
        notes.append(free.note())
    for what, r in (("with ECD", a), ("without ECD", b)):
        better = getattr(r, "better_unverified", None)
        if better is not None:
            notes.append(unverified_note(what, r, better))
    if not a.success:  # what binds at an unverified iterate is no finding
        return notes
    rows = binding_rows(a, b) if rows is None else rows
    price = price_of_second_law(a, b) if price is None else price
    law, cls = rows["second_law"], rows["ecd_class"]
    if not np.isfinite(gamma):
        pass  # the booking's note says why the row is vacuous
    elif not law["active"]:
        notes.append(
            f"the second-law row does not bind: E1_avg / E2_avg = {a.energy_ratio:.4g} < "
            f"gamma = {gamma:.4g}, so with phi12_avg >= 0 it is implied by the ECD class "
            "(with gamma = gamma_21, the sup of that ratio, it can never bind)")
    elif law["binds"]:
        notes.append(f"the second-law row binds (E1_avg / E2_avg = {a.energy_ratio:.4g}, "
                     f"gamma = {gamma:.4g}; multiplier {law['multiplier']:.3g}, price "
                     f"{price['statement']})")
    else:
        notes.append(f"the second-law row is active (E1_avg / E2_avg = {a.energy_ratio:.4g}, "
                     f"gamma = {gamma:.4g}) but does not shape the answer: "
                     f"{price['statement']} against the optimum without ECD")
    if a.active.get("z_max", False):
        notes.append(f"a Fourier coefficient of the ECD optimum is at its bound |z_j| = "
                     f"solve.z_max = {a.config.solve.z_max if a.config else float('nan'):g} "
                     "rad: the box of the trajectory class binds, and a larger solve.z_max "
                     "may give a better motion")
    chain = getattr(a, "n_links", 2) != 2
    phis = ", ".join(f"{x:.3g}" for x in a.phi_avg) if chain else ""
    if cls["binds"] and chain:
        notes.append(f"an ECD class bound binds: phi_avg = {phis} W (interfaces 12, 23, ...) "
                     f"at phi_min = {a.phi_min} (price {price['statement']})")
    elif cls["binds"]:
        notes.append(f"the ECD class bound binds: phi12_avg = {a.phi12_avg:.3g} W at "
                     f"phi_min = {a.phi_min:.3g} W (multiplier {cls['multiplier']:.3g}; the "
                     f"optimum without ECD has phi12_avg = {b.phi12_avg:.3g} W; price "
                     f"{price['statement']})")
    elif cls["met_by_symmetry"] and symmetry is not None and chain:
        notes.append(f"the ECD class bounds are met by symmetry: the ECD optimum is "
                     f"time-symmetric about t_b (asymmetry {symmetry.asymmetry:.2g}), so every "
                     f"interface average vanishes for it (computed: {phis} W), not by a "
                     f"trade-off ({price['statement']} against the optimum without ECD)")
    elif cls["met_by_symmetry"] and symmetry is not None:
        notes.append(f"the ECD class bound is met by symmetry: the ECD optimum is "
                     f"time-symmetric about t_b (asymmetry {symmetry.asymmetry:.2g}), so "
                     f"phi12_avg = 0 exactly for a symmetric motion (the computed "
                     f"{a.phi12_avg:.3g} W is the trace of its residual asymmetry) and "
                     "phi12_avg >= phi_min = 0 holds with equality by "
                     f"symmetry, not by a trade-off ({price['statement']} against the "
                     "optimum without ECD)")
    elif cls["active"] and chain:
        notes.append(f"an ECD class bound is met (phi_avg = {phis} W at phi_min = "
                     f"{a.phi_min}) but does not shape the answer: {price['statement']} "
                     "against the optimum without ECD")
    elif cls["active"]:
        notes.append(f"the ECD class bound is met (phi12_avg = {a.phi12_avg:.3g} W at "
                     f"phi_min = {a.phi_min:.3g} W) but does not shape the answer: "
                     f"{price['statement']} against the optimum without ECD")
    bound = price.get("bound", float("nan"))
    if a.success and b.success and a.eta - b.eta > bound:
        notes.append("the relaxed optimum is below the ECD one beyond the tolerance: a local "
                     "optimum of the relaxed problem")
    return notes


def unverified_note(what: str, r: EfficiencyResult, better: LocalOptimum) -> str:
    """The note of an optimum ``better`` than the answer ``r`` that did not verify."""
    fails = ", ".join(better.failures) or "Ipopt's convergence"
    answer = (f"the best verified one, eta = {r.eta:.6g}" if r.success
              else f"an unverified iterate, eta = {r.eta:.6g}")
    return (f"{what}: a better optimum did not verify: eta = {better.eta:.6g} at T = "
            f"{better.T:.4g} s (failed: {fails}); the answer is {answer} (both in the "
            "landscape, result.json local_optima)")


def _say(progress: Progress | None, line: str) -> None:
    logger.info("%s", line)
    if progress is not None:
        progress(line)
