"""``ecd-opt solve``: the main job on the configured task.

Computes ``gamma_21`` (unless ``solve.gamma`` is set), the most efficient
cycle with and without the ECD constraints, prints a short table (or
``result.json`` with ``--json``) and writes ``result.json``,
``trajectory.npz`` and the figures into ``--out`` (default
``ecd-results/``). Exit 0 when both optima are verified on the fine grid,
1 on solver failure or failed verification (the files still say what
happened), 2 on bad input (nothing is written).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .. import _validate as v
from .._io import dumps
from ..errors import InputError
from ..job import run_job
from ..reports import write_job_outputs
from ._common import add_config_argument, add_json_argument, config_from, emit

NAME = "solve"
HELP = "the most efficient cycle with and without the ECD constraints (the main job)"

DEFAULT_OUT = "ecd-results"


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
    config = config_from(args)
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise InputError(f"--out {args.out!r} exists and is not a folder")
    result = run_job(config, starts=starts)
    paths = write_job_outputs(result, args.out, plots=not args.no_plots)
    if args.json:
        emit(dumps(result))
    else:
        emit(result.summary())
        emit(f"wrote {len(paths)} files to {args.out}/")
    return 0 if result.success else 1


def _int(text: str) -> object:
    try:
        return int(text)
    except ValueError:
        return text
