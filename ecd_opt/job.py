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
which screens, solves, cross-seeds and verifies), the notes on what binds,
and the spring summary; it returns a :class:`JobResult`. It makes no
optimisation decision of its own. Writing ``result.json``,
``trajectory.npz`` and the figures is
:func:`ecd_opt.reports.write_job_outputs`.
"""

from __future__ import annotations

import dataclasses
import logging
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ._side import SideProcess
from .config.core import Config
from .efficiency.continuation import HarmonicContinuation, continue_pair, probe_next_level
from .efficiency.limits import diagnose_limits
from .efficiency.pair import price_of_second_law, solve_pair
from .efficiency.problem import (
    EfficiencyProblem,
    EfficiencyResult,
    check_chain_features,
    check_efficiency_task,
    default_gamma,
)
from .efficiency.springs import SpringReport, spring_report, spring_summary
from .errors import ConvergenceWarning, SolverError
from .gamma import GammaProblem, GammaResult, solve_gamma
from .model import ArmModel, Model, build_model
from .result import ResultContract
from .status import SolveStatus

__all__ = ["JobResult", "run_job"]

logger = logging.getLogger(__name__)

#: ``E_in < NEAR_FREE * W_out`` (``eta > 1000``) at the ECD optimum is reported as a
#: near-free motion: a lossless, spring-loaded arm needs almost no input energy
NEAR_FREE = 1e-3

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
    harmonics : HarmonicContinuation or None
        ``eta`` against the harmonics: with ``[fourier] harmonics = "auto"``
        the continuation the two optima come from (then :attr:`config` is
        the config of its last level, with that many harmonics and nodes:
        the one that evaluates the stored optima); with ``next_level`` the
        probe of one level above (the optima stay those of the config).
    problem : EfficiencyProblem or None
        The problem the optima were solved on (not written by :meth:`to_dict`).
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

    _headline: ClassVar[tuple[str, ...]] = ("gamma", "gamma_source", "eta_with_ecd",
                                            "eta_without_ecd", "delta_eta")
    _json_properties: ClassVar[tuple[str, ...]] = ("gamma_21",)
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
            *(f"{f'phi{i + 1}{i + 2}_avg [W]':22s}" + cells("14.4g", lambda r, i=i: r.phi_avg[i])
              for i in range(1, a.n_links - 1)),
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
        lines += _harmonics_lines(self.harmonics)
        lines += [f"local optima {what}: {r.landscape_line()}"
                  for what, r in (("with ECD", a), ("without ECD", b))]
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)


def run_job(
    config: Config | None = None,
    *,
    starts: int | None = None,
    model: Model | None = None,
    problem: EfficiencyProblem | None = None,
    gamma_problem: GammaProblem | None = None,
    strict: bool = False,
    progress: Progress | None = None,
    side: SideProcess | None = None,
    next_level: bool = False,
) -> JobResult:
    """Compute gamma, then the efficiency optimum with and without ECD.

    With ``[fourier] harmonics = "auto"`` both optima are then continued to
    more harmonics (:func:`~ecd_opt.efficiency.continuation.continue_pair`).

    Parameters
    ----------
    config : Config, optional
        The run (default: the embedded one).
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
        runs there while this process solves the ECD problem (the same
        answers as without it).
    next_level : bool
        With a fixed number of harmonics, also solve the level above once
        from the ECD optimum (:func:`~ecd_opt.efficiency.continuation.probe_next_level`):
        what more harmonics would give (``ecd-opt solve`` does).

    Returns
    -------
    JobResult
        Without ``strict``, never raises on non-convergence.
    """
    t0 = time.perf_counter()
    config = Config() if config is None else config
    check_chain_features(config)
    check_efficiency_task(config)
    chain = config.n_links != 2
    model = build_model(config.n_links) if model is None else model
    stats: dict[str, Any] = {}
    gres: GammaResult | None = None
    if config.solve.gamma is None and chain:  # gamma_21 of the chain's first interface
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
    t = time.perf_counter()
    if config.fourier.auto:  # the pair followed up the ladder of harmonics
        cont = continue_pair(pair, gamma, config, progress=progress)
        res_ecd, res_free, problem = cont.with_ecd, cont.without_ecd, cont.problem
        harmonics = cont.continuation
        solved = problem.config
    elif next_level and not chain:
        harmonics = probe_next_level(res_ecd, gamma, config,
                                     model=model if isinstance(model, ArmModel) else None)
        if harmonics is not None:
            _say(progress, f"more harmonics: {harmonics.message}")
    stats["harmonics_seconds"] = time.perf_counter() - t
    stats["seconds"] = time.perf_counter() - t0
    notes = _notes(gres, gamma, res_ecd, res_free)
    limited = config.solve.tau_max is not None or config.solve.speed_max is not None
    if limited and not res_ecd.success and problem is not None and not chain:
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
    if config.springs.enabled and problem is not None and not chain:
        qA, qB = config.task.joint_endpoints(config.arm)
        ev = dataclasses.replace(problem.evaluator, config=solved, qA=qA, qB=qB)
        report = spring_report(ev, res_ecd.trajectory, res_ecd.spring)
        summary = spring_summary(report, config.springs.mode, res_ecd, rigid)
    if failed and strict:
        raise SolverError(f"ecd-opt job: {status.value} ({message})")
    return JobResult(
        success=not failed, status=status, message=message, stats=stats, gamma=gamma,
        gamma_source=source, gamma_result=gres, with_ecd=res_ecd, without_ecd=res_free,
        price_of_second_law=price_of_second_law(res_ecd, res_free), config=solved,
        notes=tuple(notes), rigid=rigid, springs=summary, spring_report=report,
        harmonics=harmonics, problem=problem,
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
    if a.active.get("z_max", False):
        notes.append(f"a Fourier coefficient of the ECD optimum is at its bound |z_j| = "
                     f"solve.z_max = {a.config.solve.z_max if a.config else float('nan'):g} "
                     "rad: the box of the trajectory class binds, and a larger solve.z_max "
                     "may give a better motion")
    if a.active.get("ecd_class", False) and a.n_links == 2:
        notes.append(f"the ECD class bound binds: phi12_avg = {a.phi12_avg:.3g} W at "
                     f"phi_min = {a.phi_min:.3g} W")
    elif a.active.get("ecd_class", False):
        phis = ", ".join(f"{x:.3g}" for x in a.phi_avg)
        notes.append(f"an ECD class bound binds: phi_avg = {phis} W (interfaces 12, 23, ...) "
                     f"at phi_min = {a.phi_min}")
    tol = max(a.verification.eta_rel_diff if a.verification else 0.0, 1e-9)
    if a.success and b.success and b.eta < a.eta * (1 - 2 * tol):
        notes.append("the relaxed optimum is below the ECD one: a local optimum of the "
                     "relaxed problem")
    return notes


def _say(progress: Progress | None, line: str) -> None:
    logger.info("%s", line)
    if progress is not None:
        progress(line)
