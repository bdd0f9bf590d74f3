"""``ecd-opt reproduce``: the paper's whole pipeline, number by number.

Runs the classification (default 2,000,000 samples, the ``eps = 4``
figure), ``gamma_21`` and the ``gamma_12`` witness, the static extremum,
``P``, ``Q``, the Jacobi test and the efficiency optimum of the default
task, and beyond the paper the three-link chain of ``examples/three_link.toml``
(gamma per interface, ``P``, ``Q`` with Jacobi's verdict, the sign-vector
classification on 200,000 samples; ``--no-chain`` skips it); writes
``reproduction.md`` with its figures into ``--out`` (default
``reproduction/``; checked before the work, locked while it runs, written
into a stage and moved in whole like ``solve``) and prints the comparison
table (``--json``: ``{"rows": [{quantity, paper, ours, abs_diff, note},
...]}``). Exit 0 when every
solve converged, 1 otherwise (the report still says what happened).
"""

from __future__ import annotations

import argparse

from .. import _validate as v
from .._rundir import run_folder
from ..reproduce import (
    PAPER_SAMPLES,
    REPRODUCE_COMMAND,
    reproduce,
    write_reproduction_files,
)
from ._common import (
    add_config_argument,
    add_json_argument,
    config_from,
    emit,
    emit_json,
    progress_printer,
)

NAME = "reproduce"
HELP = "the paper's whole pipeline on its parameters, compared number by number"

DEFAULT_OUT = "reproduction"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``reproduce``."""
    add_config_argument(parser)
    parser.add_argument("--out", metavar="DIR", default=DEFAULT_OUT,
                        help=f"output folder of reproduction.md and figures "
                             f"(default: {DEFAULT_OUT}/)")
    parser.add_argument("--samples", metavar="N", type=int, default=None,
                        help=f"classification samples (default: {PAPER_SAMPLES:,}, the paper's)")
    parser.add_argument("--starts", metavar="K", type=int, default=None,
                        help="multi-start count of the efficiency solves "
                             "(default: solve.starts)")
    parser.add_argument("--no-chain", dest="chain", action="store_false",
                        help="skip the three-link section (gamma per interface, P, Q, the "
                             "sign-vector classification)")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    """Reproduce, write the report, print the table; return the exit code."""
    samples = None if args.samples is None else v.integer("--samples", args.samples, 1000,
                                                          100_000_000)
    starts = None if args.starts is None else v.integer("--starts", args.starts, 1, 1000)
    config = config_from(args)
    progress = progress_printer(args)
    # like solve: --out checked and locked before the work, written into a stage, moved in whole
    with run_folder(args.out, command=REPRODUCE_COMMAND) as stage:
        rep = reproduce(config, samples=samples, starts=starts, progress=progress,
                        chain=args.chain)
        paths = write_reproduction_files(rep, stage)
    if args.json:
        emit_json(rep.to_dict())
    else:
        emit(rep.markdown().split("## Beyond the paper")[0].rstrip())
        emit(f"wrote {len(paths)} files to {args.out}/")
    return 0 if rep.success else 1
