"""The main job of ``ecd-opt solve``: gamma, the optimum with and without ECD.

Notation
--------
``gamma_21 = sup E1_avg / E2_avg`` [-] (:mod:`ecd_opt.gamma`); ``eta`` [-]
efficiency, ``T`` [s] period, ``phi12_avg`` [W], ``E1_avg / E2_avg`` [-] at
each optimum. The *price of the second law* is ``eta_without - eta_with``
[-]: what the ECD class and the averaged second-law inequality cost.

:func:`run_job` computes ``gamma_21`` (unless ``solve.gamma`` is set),
solves the efficiency NLP with the ECD constraints, then without them (the
ECD optimum is one of the starts, so the relaxed optimum is never worse),
and returns a :class:`JobResult`. :func:`write_job_outputs` writes
``result.json``, ``trajectory.npz`` and the figures.
"""

from __future__ import annotations

import dataclasses
import logging
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._io import write_json, write_npz
from .config.core import Config
from .config.springs import SpringSettings
from .efficiency.problem import EfficiencyProblem, EfficiencyResult, check_efficiency_task
from .efficiency.springs import SpringReport, spring_report, spring_summary
from .errors import ConvergenceWarning
from .gamma import GammaProblem, GammaResult, solve_gamma
from .model import ArmModel, build_arm_model
from .status import SolveStatus

__all__ = ["JobResult", "run_job", "write_job_outputs", "price_of_second_law",
           "FIGURE_NAMES"]

logger = logging.getLogger(__name__)

#: figure files written by :func:`write_job_outputs`
FIGURE_NAMES: tuple[str, ...] = ("joints.png", "torques.png", "powers.png", "energies.png",
                                 "path.png", "cycle.gif")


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


@dataclass(frozen=True)
class JobResult:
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
    price : dict
        :func:`price_of_second_law`.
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
    price: dict[str, Any]
    config: Config
    notes: tuple[str, ...] = ()
    problem: EfficiencyProblem | None = field(default=None, repr=False, compare=False)
    rigid: EfficiencyResult | None = None
    springs: dict[str, Any] | None = None
    spring_report: SpringReport | None = field(default=None, repr=False, compare=False)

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
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """``result.json``: every field of both optima, gamma, price, config."""
        return {
            "success": self.success, "status": self.status.value, "message": self.message,
            "stats": self.stats, "gamma": self.gamma, "gamma_source": self.gamma_source,
            "gamma_21": (self.gamma_result.gamma_21 if self.gamma_result is not None
                         else None),
            "gamma_result": (self.gamma_result.to_dict() if self.gamma_result is not None
                             else None),
            "with_ecd": self.with_ecd.to_dict(), "without_ecd": self.without_ecd.to_dict(),
            "price_of_second_law": self.price, "notes": list(self.notes),
            "config": self.config.to_dict(),
            "springs": self.springs,
            "rigid": self.rigid.to_dict() if self.rigid is not None else None,
        }


def run_job(
    config: Config | None = None,
    *,
    starts: int | None = None,
    model: ArmModel | None = None,
    problem: EfficiencyProblem | None = None,
    gamma_problem: GammaProblem | None = None,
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

    Returns
    -------
    JobResult
        Never raises on non-convergence; check ``success``.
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
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        t = time.perf_counter()
        res_ecd = prob.solve(gamma, config=config, ecd=True, starts=starts, initial=initial)
        stats["with_ecd_seconds"] = time.perf_counter() - t
        t = time.perf_counter()
        res_free = prob.solve(gamma, config=config, ecd=False, starts=starts,
                              initial=[(res_ecd.z, res_ecd.T)])
        stats["without_ecd_seconds"] = time.perf_counter() - t
    stats["seconds"] = time.perf_counter() - t0
    notes = _notes(gres, gamma, res_ecd, res_free)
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
        report = spring_report(prob.evaluator, res_ecd.trajectory, res_ecd.spring)
        summary = spring_summary(report, config.springs.mode, res_ecd, rigid)
    return JobResult(
        success=not failed, status=status, message=message, stats=stats, gamma=gamma,
        gamma_source=source, gamma_result=gres, with_ecd=res_ecd, without_ecd=res_free,
        price=price_of_second_law(res_ecd, res_free), config=config, notes=tuple(notes),
        problem=prob, rigid=rigid, springs=summary, spring_report=report,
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


def _notes(gres: GammaResult | None, gamma: float, a: EfficiencyResult,
           b: EfficiencyResult) -> list[str]:
    notes = []
    if gres is not None and not gres.success:
        notes.append(f"gamma_21 solve did not converge ({gres.message})")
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


def trajectory_series(prob: EfficiencyProblem, res: EfficiencyResult,
                      config: Config) -> dict[str, np.ndarray]:
    """Fine-grid time series of an optimum (the arrays of ``trajectory.npz``)."""
    fine = prob.evaluator.fine
    out = fine.nodes(res.c, res.T, np.asarray(config.task.force), config.arm.to_vector(),
                     config.drive.to_vector(res.spring))
    names = fine.nodes.name_out()
    series = {k: np.asarray(x) for k, x in zip(names, out)}
    for k in ("t", "phi12", "E1", "E2", "P_ext"):
        series[k] = series[k].ravel()
    return series


def write_job_outputs(result: JobResult, out_dir: str | Path, *,
                      plots: bool = True) -> list[Path]:
    """Write ``result.json``, ``trajectory.npz`` and (optionally) the figures.

    Returns the written paths. ``trajectory.npz`` holds the ECD optimum's
    fine-grid series (``t, q, dq, ddq, tau, joint_power, electrical_power,
    phi12, E1, E2, ee``) and the same series of the optimum without ECD with
    the prefix ``free_``.
    """
    out = Path(out_dir)
    cfg = result.config
    prob = result.problem
    if prob is None:
        prob = EfficiencyProblem.build(cfg)
    series = trajectory_series(prob, result.with_ecd, cfg)
    free = trajectory_series(prob, result.without_ecd, cfg)
    if result.spring_report is not None:
        for k in ("spring_energy", "motor_torque_rigid"):  # same fine grid as the series
            series[k] = result.spring_report.series[k]
    arrays: dict[str, Any] = dict(series)
    arrays.update({f"free_{k}": x for k, x in free.items()})
    arrays["T"] = np.array(result.with_ecd.T)
    arrays["free_T"] = np.array(result.without_ecd.T)
    paths = [write_json(out / "result.json", result),
             write_npz(out / "trajectory.npz", **arrays)]
    if plots:
        paths += _write_figures(out, series, cfg)
        if result.spring_report is not None:
            from .plotting import write_spring_figures

            paths += write_spring_figures(out, result.spring_report.series)
    return paths


def _write_figures(out: Path, series: dict[str, np.ndarray], cfg: Config) -> list[Path]:
    from .plotting import write_cycle_figures, write_cycle_gif

    paths = write_cycle_figures(out, series, cfg.task.A, cfg.task.B, tau_max=cfg.solve.tau_max)
    paths.append(write_cycle_gif(out / "cycle.gif", series["t"], series["q"], cfg.arm.l1,
                                 cfg.arm.l2, cfg.task.A, cfg.task.B, frames=40, dpi=60))
    return paths


def replace_solve(config: Config, **changes: Any) -> Config:
    """``config`` with some ``[solve]`` keys changed (a sweep helper)."""
    return dataclasses.replace(config, solve=dataclasses.replace(config.solve, **changes))
