"""``ecd-opt solve``: the main job on the configured task.

Computes ``gamma_21`` (unless ``solve.gamma`` is set), the most efficient
cycle with and without the ECD constraints (with ``[fourier] harmonics =
"auto"`` continued to more harmonics; with a fixed number, the level above
is solved once from the ECD optimum and its ``eta`` printed: what more
harmonics would give), prints a short table (or
``result.json`` with ``--json``) and writes ``result.json``,
``trajectory.npz`` and the figures into ``--out`` (default
``ecd-results/``); the folder is replaced as a whole at the end (an earlier
run's files never stay beside the new ones) and locked while the run
works. On two or more CPUs a second process solves the problem without ECD
and draws the cycle figures while this one solves the ECD problem and the
``eta_T`` periods (:func:`job_side_process`; the same answers). Exit 0
when both optima are verified on the fine grid,
1 on solver failure or failed verification (the files still say what
happened), 2 on bad input (nothing is written).
"""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Iterator

from .. import _validate as v
from .._io import dumps
from .._rundir import run_folder
from .._side import SideProcess
from ..config.core import Config
from ..config.size import check_solve_size
from ..efficiency.ladder import rung_config
from ..efficiency.problem import EfficiencyProblem
from ..job import run_job, second_process
from ..model import build_model
from ..reports import FIGURE_NAMES, HARMONICS_FIGURE, import_plotting, write_job_outputs
from ._common import add_config_argument, add_json_argument, config_from, emit, progress_printer

NAME = "solve"
HELP = "the most efficient cycle with and without the ECD constraints (the main job)"

DEFAULT_OUT = "ecd-results"
#: every file a run writes: an existing folder of only these is an earlier run
OUTPUT_NAMES = ("result.json", "trajectory.npz", *FIGURE_NAMES, HARMONICS_FIGURE)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``solve``."""
    add_config_argument(parser)
    parser.add_argument("--out", metavar="DIR", default=DEFAULT_OUT,
                        help=f"output folder (default: {DEFAULT_OUT}/)")
    parser.add_argument("--starts", metavar="K", default=None,
                        help="multi-start count (default: solve.starts of the config)")
    parser.add_argument("--no-plots", action="store_true", help="skip the figures and GIF")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    """Run the job, write the files, print the table; return the exit code."""
    starts = None if args.starts is None else v.integer("--starts", _int(args.starts), 1, 1000)
    config = config_from(args, chains=True)
    check_solve_size(config)
    if config.fourier.auto:  # the last level of the continuation must be solvable too
        check_solve_size(rung_config(config, config.fourier.max_harmonics))
    plots = not args.no_plots
    with run_folder(args.out, known=OUTPUT_NAMES, command="solve") as stage, \
            job_side_process(config, plots=plots, started=getattr(args, "started_side", None)) \
            as side:  # builds beside this process
        progress = progress_printer(args)
        model = build_model(config.n_links)
        problem = EfficiencyProblem.build(config, model=model)  # built once: job and figures
        result = run_job(config, starts=starts, model=model, problem=problem, progress=progress,
                         side=side, next_level=True)
        paths = write_job_outputs(result, stage, plots=plots, model=model, problem=problem,
                                  progress=progress, side_process=True, side=side)
        if getattr(args, "keep", None) is not None:  # freed by the script's quick exit
            args.keep.extend((model, problem))
    if args.json:
        emit(dumps(result))
    else:
        emit(result.summary())
        emit(f"wrote {len(paths)} files to {args.out}/")
    return 0 if result.success else 1


@contextlib.contextmanager
def job_side_process(config: Config, *, plots: bool = True,
                     started: SideProcess | None = None) -> Iterator[SideProcess | None]:
    """The job's second process (:func:`ecd_opt.job.second_process`), with ``plots`` the
    plotting modules' import queued right behind the solve without ECD (not before: its
    answer is waited for), then the cycle figures
    (:func:`~ecd_opt.reports.write_job_outputs`).

    Parameters
    ----------
    config : Config
        The job's config (validated).
    plots : bool
        Whether it will draw figures.
    started : SideProcess, optional
        A process started earlier (the ``ecd-opt`` script starts one first thing).
    """
    with second_process(config, started=started) as side:
        if side is not None and plots:
            side.after_next(import_plotting)
        yield side


def _int(text: str) -> object:
    try:
        return int(text)
    except ValueError:
        return text
