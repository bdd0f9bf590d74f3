"""Run a design sweep on a backend, resumable, with tables and figures.

Notation
--------
Points, rows and columns as in :mod:`ecd_opt.sweep.grid` and
:mod:`ecd_opt.sweep.table`. A point is *done* when the journal of the
output folder holds its row (failed points included: their status is their
result); a rerun of the same sweep into the same folder solves only the
points that are not done.

:func:`run_sweep` validates everything first (every point's config, the
backend, the output folder: a folder with anything but this sweep's own
files, or a journal of another sweep), so bad input raises
:class:`~ecd_opt.errors.InputError` before any solve and before anything is
written. A point interrupted by Ctrl-C (or SIGTERM), even one whose
interrupt a CasADi call turned into an error, is not a result: nothing is
journalled for it and the interrupt is raised; the error row of an
interrupt in a worker alone is not journalled either (a rerun solves it). At most one worker per
point to solve is started. Each worker process solves its points with the main
job (:func:`ecd_opt.job.run_job`), reusing the NLPs it built for the same
harmonics, nodes and ``tb_fraction`` (:mod:`ecd_opt.sweep.point`); points are
submitted grouped by that key.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import time
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from .. import _interrupt
from .._io import save_figure
from .._rundir import check_out_dir, lock_folder
from ..config.core import Config
from ..efficiency.problem import efficiency_key
from ..parallel import Backend, open_executor, run_tasks
from ..result import ResultContract
from ..status import SolveStatus
from . import point
from .grid import SweepPoint, expand_grid
from .keys import point_mapping
from .table import (
    JOURNAL_NAME,
    TABLE_NAMES,
    SweepJournal,
    check_sweep_folder,
    fingerprint,
    record_files,
    write_tables,
)
from .table import columns as table_columns

__all__ = ["SweepProgress", "SweepResult", "run_sweep", "figure_names"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class SweepProgress:
    """Handed to ``on_point`` after each finished point.

    Attributes
    ----------
    done, total : int
        Points done (this run and earlier ones) of all points.
    reused : int
        Points done by an earlier run (from the journal).
    row : dict
        The row of the point that just finished.
    elapsed : float
        Wall time of this run so far [s].
    eta_seconds : float
        Estimated time left, from the mean time per point of this run [s].
    """

    done: int
    total: int
    reused: int
    row: dict[str, Any]
    elapsed: float
    eta_seconds: float


@dataclass(frozen=True, repr=False)
class SweepResult(ResultContract):
    """Outcome of :func:`run_sweep` (the package's result contract).

    Attributes
    ----------
    success : bool
        Every point succeeded.
    status : SolveStatus
        ``SOLVED``, or ``FAILED`` when some point did not succeed.
    message : str
        How many points failed, or ``"all points solved"``.
    stats : dict
        ``seconds`` (this run), ``points``, ``computed`` (this run),
        ``reused`` (from the journal), ``failed``, ``backend``, ``workers``.
    keys : tuple of str
        The swept dotted keys.
    rows : tuple of dict
        One row per point, in point order (:mod:`ecd_opt.sweep.table`).
    files : tuple of Path
        Files written (tables, figures); not in :meth:`to_dict`.
    columns : tuple of str
        The columns of the table, in order (:func:`ecd_opt.sweep.table.columns`: a sweep
        with chains has per-interface and per-link ones); not in :meth:`to_dict`.
    """

    success: bool
    status: SolveStatus
    message: str
    stats: dict[str, Any]
    keys: tuple[str, ...]
    rows: tuple[dict[str, Any], ...]
    files: tuple[Path, ...] = field(default=())
    columns: tuple[str, ...] = field(default=())

    _headline: ClassVar[tuple[str, ...]] = ("keys", "failed", "best_eta")
    _json_exclude: ClassVar[tuple[str, ...]] = ("files", "columns")
    _json_properties: ClassVar[tuple[str, ...]] = ("failed",)

    @property
    def failed(self) -> int:
        """Number of points that did not succeed."""
        return sum(1 for r in self.rows if not r.get("success"))

    @property
    def best_eta(self) -> float | None:
        """The largest verified ``eta`` (with ECD) of the sweep, or ``None``."""
        etas = [r["eta"] for r in self.rows if r.get("eta") is not None]
        return max(etas) if etas else None

    def to_pandas(self) -> Any:
        """The table as a :class:`pandas.DataFrame`: one row per point, :attr:`columns` in order.

        Empty cells (an unverified optimum, an interface a point's chain lacks) are NaN
        in number columns; list values (``task.force``, springs) stay lists.

        Raises
        ------
        ImportError
            Without pandas (``pip install pandas``).
        """
        try:
            import pandas as pd
        except ImportError:  # pragma: no cover - pandas is optional
            raise ImportError("SweepResult.to_pandas needs pandas: "
                              "pip install 'ecd_opt[pandas]' (or pandas)") from None
        cols = list(self.columns or table_columns(self.keys))
        frame = pd.DataFrame([{c: r.get(c) for c in cols} for r in self.rows], columns=cols)
        for c in cols:  # empty cells of a number column are NaN, not None
            if frame[c].dtype == object and all(
                    x is None or (isinstance(x, (int, float)) and not isinstance(x, bool))
                    for x in frame[c]):
                frame[c] = pd.to_numeric(frame[c])
        return frame

    def summary(self) -> str:
        """A few lines: counts, time, the best point."""
        st = self.stats
        lines = [f"ecd-opt sweep: {self.message}; {st['points']} points over "
                 f"{', '.join(self.keys)} ({st['computed']} solved now, {st['reused']} from an "
                 f"earlier run) in {st['seconds']:.1f} s on {st['backend']}"]
        good = [r for r in self.rows if r.get("eta") is not None]
        if good:
            best = max(good, key=lambda r: r["eta"])
            where = ", ".join(f"{k} = {best[k]}" for k in self.keys)
            lines.append(f"best eta (with ECD) {best['eta']:.6g} at {where}")
        return "\n".join(lines)


def figure_names(keys: tuple[str, ...]) -> tuple[str, ...]:
    """Figure files of a sweep over ``keys``: one per key, a heat map for two or more."""
    names = tuple(f"eta_vs_{k}.png" for k in keys)
    return names + (("heatmap.png",) if len(keys) >= 2 else ())


def run_sweep(
    config: Config,
    *,
    backend: Backend | str = "serial",
    workers: int | None = None,
    out: str | Path | None = None,
    plots: bool = True,
    on_point: Callable[[SweepProgress], None] | None = None,
    executor: Executor | None = None,
) -> SweepResult:
    """Solve every point of ``config.sweep`` on ``backend``; resume from ``out``.

    Parameters
    ----------
    config : Config
        Base config with a ``[sweep]`` table.
    backend : Backend or str
        ``"serial"``, ``"processes"``, ``"local"`` or ``"tcp://HOST:PORT"``.
    workers : int, optional
        Worker processes when ``backend`` is a string (default: one per core).
    out : path, optional
        Output folder: the journal (rows appended as points finish),
        ``sweep.csv``, ``sweep.json`` and the figures. ``None``: nothing is
        written and nothing resumed.
    plots : bool
        Write the figures.
    on_point : callable, optional
        Called in this process with a :class:`SweepProgress` after each point.
    executor : concurrent.futures.Executor, optional
        Run on this already open executor (e.g. one cluster for several
        sweeps, whose workers keep their built NLPs) instead of opening
        ``backend``'s; it is left open.

    Returns
    -------
    SweepResult
        Failed points are rows with their status; never raises for them.

    Raises
    ------
    InputError
        For a bad grid, backend or output folder, before any work.
    """
    t0 = time.perf_counter()
    points = expand_grid(config)
    be = backend if isinstance(backend, Backend) else Backend(backend, workers)
    be.check_reachable()
    keys = config.sweep.keys
    base = config.to_dict()
    base.pop("sweep", None)
    fp = fingerprint(base, keys)
    names = (JOURNAL_NAME, *TABLE_NAMES, *figure_names(keys))
    out_dir = None if out is None else check_out_dir(out)
    with contextlib.ExitStack() as stack, _interrupt.watching(sigterm=False):
        done: dict[str, dict[str, Any]] = {}
        if out_dir is not None:
            # one sweep at a time per folder, never beside other files; a refused run
            # leaves no folder behind
            stack.enter_context(lock_folder(
                out_dir, check=lambda d: check_sweep_folder(d, fp, names)))
            by_key = {p.key: p for p in points}
            for row in SweepJournal.read_rows(out_dir / JOURNAL_NAME, fp):
                p = by_key.get(_row_key(row, keys))
                if p is not None:
                    done[p.key] = {**row, "point": p.index}
        todo = sorted((p for p in points if p.key not in done),
                      key=lambda p: efficiency_key(p.config))
        logger.info("sweep: %d points, %d done earlier, %d to solve on %s", len(points),
                    len(done), len(todo), be.scheduler)
        plan = _Plan(points=tuple(points), todo=tuple(todo), done=done,
                     backend=_fewer_workers(be, len(todo)), keys=keys, base=base,
                     fingerprint=fp, out_dir=out_dir, plots=plots)
        return _run(plan, on_point, executor, t0)


def _fewer_workers(be: Backend, tasks: int) -> Backend:
    """``be`` with at most one worker per task (a one-point grid starts one worker)."""
    n = be.n_workers
    if be.scheduler in ("processes", "local") and n is not None and tasks < n:
        return dataclasses.replace(be, workers=max(tasks, 1))
    return be


def _task_config(base: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    """The point's config as a mapping: ``base`` with the swept values (already validated)."""
    return point_mapping(base, values)


def _interrupted(row: dict[str, Any]) -> bool:
    """Whether a point's row is the error of an interrupt in its worker (not a result)."""
    return row.get("status") == "error" and "KeyboardInterrupt" in str(row.get("message"))


@dataclass(frozen=True)
class _Plan:
    """What a validated sweep will do: every point, the ones to solve, where and into where."""

    points: tuple[SweepPoint, ...]
    todo: tuple[SweepPoint, ...]
    done: dict[str, dict[str, Any]]  # rows of the journal, by point key
    backend: Backend
    keys: tuple[str, ...]
    base: dict[str, Any]  # the base config (no [sweep] table)
    fingerprint: str
    out_dir: Path | None
    plots: bool


def _run(plan: _Plan, on_point: Callable[[SweepProgress], None] | None,
         executor: Executor | None, t0: float) -> SweepResult:
    points, todo, done, be = plan.points, plan.todo, plan.done, plan.backend
    keys, base, fp, out_dir, plots = (plan.keys, plan.base, plan.fingerprint, plan.out_dir,
                                      plan.plots)
    reused = len(done)
    journal = None
    if out_dir is not None:
        record_files(out_dir, (JOURNAL_NAME,))
        journal = SweepJournal(out_dir / JOURNAL_NAME, fp, keys)
        journal.open()
    rows = dict(done)
    t_run = time.perf_counter()
    n_max = max(p.config.n_links for p in points)  # the chains' columns (table notes)
    tasks = [point.PointTask(index=p.index, values=p.values, config=_task_config(base, p.values),
                             chain=n_max > 2) for p in todo]

    def finished(i: int, row: dict[str, Any]) -> None:
        # an interrupted point is not a result: after a Ctrl-C or SIGTERM here (perhaps one
        # that a CasADi call turned into an error row) nothing more is journalled
        _interrupt.check()
        rows[todo[i].key] = row
        if journal is not None and not _interrupted(row):  # a worker's own interrupt: the
            journal.append(row)  # row is shown in this run's tables, the rerun solves it
        n_now = len(rows) - reused
        elapsed = time.perf_counter() - t_run
        left = len(points) - len(rows)
        prog = SweepProgress(done=len(rows), total=len(points), reused=reused, row=row,
                             elapsed=elapsed, eta_seconds=elapsed / n_now * left)
        logger.info("sweep point %d/%d done: %s eta=%s", prog.done, prog.total,
                    row.get("status"), row.get("eta"))
        if on_point is not None:
            on_point(prog)

    try:
        if tasks and executor is not None:
            run_tasks(executor, point.solve_point, tasks, on_result=finished)
        elif tasks:
            with open_executor(be) as ex:
                run_tasks(ex, point.solve_point, tasks, on_result=finished)
    finally:
        if journal is not None:
            journal.close()
    _interrupt.check()
    cols = table_columns(keys, n_max)
    ordered = tuple(rows[p.key] for p in points)
    if n_max > 2:  # a point of fewer links has empty cells for what its chain lacks
        ordered = tuple({**dict.fromkeys(cols), **r} for r in ordered)
    failed = sum(1 for r in ordered if not r.get("success"))
    stats = {"seconds": time.perf_counter() - t0, "points": len(points),
             "computed": len(todo), "reused": reused, "failed": failed,
             "backend": be.scheduler, "workers": be.n_workers if tasks else 0}
    message = (f"{failed} of {len(points)} points failed" if failed
               else "all points solved")
    files: list[Path] = []
    if out_dir is not None:
        meta = {"success": not failed, "message": message, "stats": stats, "config": base}
        record_files(out_dir, TABLE_NAMES + (figure_names(keys) if plots else ()))
        files += write_tables(out_dir, keys, ordered, meta, n_max)
        if plots:
            files += _write_figures(out_dir, keys, ordered)
    return SweepResult(success=not failed,
                       status=SolveStatus.FAILED if failed else SolveStatus.SOLVED,
                       message=message, stats=stats, keys=keys, rows=ordered,
                       files=tuple(files), columns=cols)


def _row_key(row: dict[str, Any], keys: tuple[str, ...]) -> str:
    from ..config.sweep import identity

    return identity({k: row.get(k) for k in keys})


def _write_figures(out: Path, keys: tuple[str, ...],
                   rows: tuple[dict[str, Any], ...]) -> list[Path]:
    from ..plotting import plot_sweep_eta, plot_sweep_heatmap

    paths = []
    for key, name in zip(keys, figure_names(keys)):
        ax = plot_sweep_eta(rows, key, keys)
        ax.figure.tight_layout()
        paths.append(save_figure(ax.figure, out / name, dpi=110))
    if len(keys) >= 2:
        ax = plot_sweep_heatmap(rows, keys[0], keys[1])
        ax.figure.tight_layout()
        paths.append(save_figure(ax.figure, out / "heatmap.png", dpi=110))
    return paths
