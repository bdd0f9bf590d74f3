"""Files of the main job: ``result.json``, ``trajectory.npz`` and the figures.

Notation
--------
``trajectory.npz`` holds the fine-grid series of the ECD optimum
(:data:`ecd_opt.series.SERIES_NAMES`: ``t``, ``q``, ``dq``, ``ddq``,
``tau``, ``joint_power``, ``electrical_power``, ``phi12``, ``E1``, ``E2``,
``ee``, ``P_ext``, ``input_power``, ``input_energy``, and ``T``) and the
same arrays of the optimum without ECD with the prefix ``free_``; with ``[springs]`` on, also
``springs_spring_torque``, ``springs_spring_energy``, ``springs_motor_torque``
and ``springs_motor_torque_rigid`` (:class:`~ecd_opt.efficiency.springs.SpringReport`)
and the figures ``spring_torques.png``, ``spring_energy.png``; with a
harmonic continuation (``[fourier] harmonics = "auto"``), ``harmonics.png``
(``eta`` against the harmonics, :data:`HARMONICS_FIGURE`). ``result.json`` is
:meth:`ecd_opt.job.JobResult.to_dict`. Every file is written atomically
(:mod:`ecd_opt._io`); the figures come from :mod:`ecd_opt.plotting`,
imported only when figures are written.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import os
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ._io import write_json, write_npz
from ._side import SideLost, SideProcess
from .cycle_files import write_cycle_files  # moved there: `ecd-opt evaluate` writes them too
from .efficiency.period_stage import ETA_T_POINTS
from .efficiency.problem import EfficiencyProblem
from .job import JobResult
from .model import Model, build_model
from .series import trajectory_series

__all__ = ["write_job_outputs", "import_plotting", "FIGURE_NAMES", "HARMONICS_FIGURE"]

logger = logging.getLogger(__name__)

#: figure files written by :func:`write_job_outputs`
FIGURE_NAMES: tuple[str, ...] = ("joints.png", "torques.png", "powers.png", "energies.png",
                                 "path.png", "torque_speed.png", "input_energy.png",
                                 "eta_T.png", "landscape.png", "cycle.gif", "cycle.html")
#: the figure of ``eta`` against the harmonics, written when the job ran a harmonic
#: continuation (:attr:`ecd_opt.job.JobResult.harmonics`)
HARMONICS_FIGURE = "harmonics.png"
#: cycle figures this process draws after ``eta_T.png`` while a second process draws the
#: others and the animations (about 0.4 s of the 3.6 s of drawing: the two then end together)
_DRAWN_HERE: tuple[str, ...] = ("torque_speed",)
#: the cycle figures (:func:`write_cycle_files`) by file stem
_CYCLE_STEMS: tuple[str, ...] = tuple(n.removesuffix(".png") for n in FIGURE_NAMES
                                      if n.endswith(".png")
                                      and n not in ("eta_T.png", "landscape.png"))


def write_job_outputs(result: JobResult, out_dir: str | os.PathLike[str], *,
                      plots: bool = True, model: Model | None = None,
                      problem: EfficiencyProblem | None = None,
                      progress: Callable[[str], None] | None = None,
                      side_process: bool = False,
                      side: SideProcess | None = None) -> list[Path]:
    """Write ``result.json``, ``trajectory.npz`` and (optionally) the figures.

    Parameters
    ----------
    result : JobResult
        From :func:`ecd_opt.job.run_job` (it carries its config).
    out_dir : path
        Output folder (created when missing).
    plots : bool
        Also write :data:`FIGURE_NAMES`.
    model : ArmModel or ChainModel, optional
        Reuse a built arm model for the series.
    problem : EfficiencyProblem, optional
        The job's built efficiency NLP, reused for ``eta_T.png`` (built from
        the config when absent).
    progress : callable, optional
        Called with one line when the figures are written.
    side_process : bool
        Draw the cycle figures and animations in a second process while this
        one solves ``eta_T`` (on two or more CPUs; ``ecd-opt solve`` does).
        The process is started with ``spawn``, which re-imports the calling
        script: a script that asks for it must guard its entry point with
        ``if __name__ == "__main__":``.
    side : SideProcess, optional
        The job's second process (:func:`ecd_opt.cli._solve.job_side_process`):
        it draws the cycle figures instead of a new side process.

    Returns
    -------
    list of Path
        The written files.
    """
    out = Path(out_dir)
    model = build_model(result.config.n_links) if model is None else model
    if result.problem is not None:  # the problem the optima were solved on (auto: the last level)
        problem = result.problem
    fine = None if problem is None else problem.evaluator.fine  # built: reuse its nodes
    series = trajectory_series(result.with_ecd, config=result.config, model=model,
                               averages=fine)
    free = trajectory_series(result.without_ecd, config=result.config, model=model,
                             averages=fine)
    arrays: dict[str, Any] = dict(series.as_dict())
    arrays.update({f"free_{k}": x for k, x in free.as_dict().items()})
    arrays["T"] = np.array(result.with_ecd.T)
    arrays["free_T"] = np.array(result.without_ecd.T)
    report = result.spring_report
    if report is not None:  # the spring's figures' series, on the same fine grid
        for k in ("spring_torque", "spring_energy", "motor_torque", "motor_torque_rigid"):
            arrays[f"springs_{k}"] = report.series[k]
    paths = [write_json(out / "result.json", result),
             write_npz(out / "trajectory.npz", **arrays)]
    if plots:
        t = time.perf_counter()
        draw = functools.partial(write_cycle_files, out, series,
                                 free=free if result.without_ecd.success else None,
                                 W_out=result.with_ecd.W_out)
        there = tuple(n for n in _CYCLE_STEMS if n not in _DRAWN_HERE)
        with _side_process(side_process and side is None) as own:  # beside eta_T
            drawer = side if side is not None else own
            pending: Any = None if drawer is None else drawer.submit(draw, names=there)
            cycle = [] if pending is not None else draw()
            eta_t = write_eta_period_file(out / "eta_T.png", result, problem=problem)
            landscape = write_landscape_file(out / "landscape.png", result)
            if pending is not None:
                cycle = draw(names=_DRAWN_HERE, animations=False)
                try:
                    cycle = [*pending.result(), *cycle]
                except SideLost as exc:  # drawn here instead
                    logger.warning("%s: drawing the cycle figures in this process", exc)
                    cycle = [*draw(names=there), *cycle]
        paths += [*cycle, eta_t, landscape]
        if result.harmonics is not None and not result.harmonics.probe:
            from .plotting import write_harmonics_figure

            paths.append(write_harmonics_figure(
                out / HARMONICS_FIGURE, [lv.to_dict() for lv in result.harmonics.levels]))
        if report is not None:
            from .plotting import write_spring_figures

            paths += write_spring_figures(out, report.series)
        if progress is not None:
            progress(f"figures: {len(paths) - 2} files in {time.perf_counter() - t:.1f} s")
    return paths


@contextlib.contextmanager
def _side_process(wanted: bool) -> Iterator[SideProcess | None]:
    """One second process for the cycle figures, or ``None`` (not wanted, or one CPU).

    Drawing the cycle figures and animations (matplotlib, Pillow) takes
    seconds and needs only the series; the ``eta_T`` figure needs seconds of
    Ipopt solves in this process. On two or more CPUs they run side by side.
    """
    if not wanted or (os.cpu_count() or 1) < 2:
        yield None
        return
    with SideProcess() as side:
        side.submit(import_plotting)
        yield side


def import_plotting() -> None:
    """Import the plotting modules, drawing with Agg (files only, whatever ``MPLBACKEND``
    says): a second process's task ahead of the figures it will draw."""
    import matplotlib

    matplotlib.use("Agg")
    from . import plotting  # noqa: F401 - imported now, used by a later task


def write_eta_period_file(path: str | os.PathLike[str], result: JobResult, *,
                          problem: EfficiencyProblem | None = None) -> Path:
    """``eta`` against ``T`` along the ECD optimum, re-optimised over ``z`` at fixed periods.

    The job's own curve (:attr:`~ecd_opt.job.JobResult.eta_T`, whose better
    motions the job adopted) when it has one; otherwise (a job run with
    ``periods=0``) each period is solved here from the optimum, on the nodes
    where it was verified (a continuation in ``T``, see
    :func:`~ecd_opt.efficiency.fixed_period.eta_along_period`), and a point
    above the optimum is drawn but not adopted.

    Parameters
    ----------
    path : path-like
        Target ``.png``.
    result : JobResult
        The job.
    problem : EfficiencyProblem, optional
        The job's built problem (rebuilt from the job's config when absent).

    Returns
    -------
    Path
        ``path``.
    """
    from .efficiency.fixed_period import default_periods, eta_along_period
    from .plotting import save_and_close

    cfg = result.config
    a = result.with_ecd
    if result.eta_T is not None:
        return save_and_close(result.eta_T.plot(optimum=a), path, dpi=90)
    prob = EfficiencyProblem.build(cfg) if problem is None else problem
    periods = (default_periods(a, cfg.solve.T_min, cfg.solve.T_max, ETA_T_POINTS)
               if a.success else np.geomspace(cfg.solve.T_min, cfg.solve.T_max, ETA_T_POINTS))
    level = min(int(a.stats.get("refinements", 0)), cfg.solve.max_refinements) if a.success else 0
    valley = eta_along_period(prob, result.gamma, periods, ecd=True, level=level,
                              initial=[(a.z, a.T)] if a.success else (),
                              follow=a if a.success else None)
    return save_and_close(valley.plot(optimum=a), path, dpi=90)


def write_landscape_file(path: str | os.PathLike[str], result: JobResult) -> Path:
    """The figure of the distinct local optima (eta against T, with and without ECD)."""
    from .plotting import write_landscape_figure

    return write_landscape_figure(Path(path),
                                  [o.to_dict() for o in result.with_ecd.local_optima],
                                  [o.to_dict() for o in result.without_ecd.local_optima])
