"""``ecd-opt sweep``: the main job at every point of a ``[sweep]`` grid, on any backend.

The arm may be a chain of 2 to 6 links; its keys include one field of one link
(``"arm.links.1.m"``) and the number of links (``"arm.n_links"``,
:mod:`ecd_opt.sweep.keys`).

Writes into ``--out DIR`` (default ``sweep-results/``): ``sweep.rows.jsonl``
(the journal, one row appended per finished point), ``sweep.csv`` and
``sweep.json`` (one row per point in grid order), ``eta_vs_<key>.png`` per
swept key and ``heatmap.png`` for two or more keys. A rerun of the same
command resumes: only points without a row are solved; the journal only
grows. The folder holds nothing but the sweep's own files (a single run's
folder or a user's file there is refused). ``-q`` prints no line per point.
Exit 0 when every point succeeded, 1 when some failed (the rows say which
and why), 2 on bad input (one line, before any work, nothing written), 130
on Ctrl-C and 143 on SIGTERM (the interrupted points have no row).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ..sweep.runner import SweepProgress, run_sweep
from ._common import add_config_argument, add_json_argument, config_from, emit, emit_json
from ._scheduler import add_scheduler_arguments, backend_from

NAME = "sweep"
HELP = "solve the main job over a [sweep] grid of config values (serial, processes or Dask)"

DEFAULT_OUT = "sweep-results"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sweep``."""
    add_config_argument(parser)
    add_scheduler_arguments(parser, "processes", "processes")
    parser.add_argument("--out", metavar="DIR", default=DEFAULT_OUT,
                        help=f"output folder (default: {DEFAULT_OUT}/); rerun to resume")
    parser.add_argument("--no-plots", action="store_true", help="skip the figures")
    add_json_argument(parser)


class _Progress:
    """tqdm on a terminal, else one line per point on stderr."""

    def __init__(self) -> None:
        self.bar: Any = None
        self.tty = sys.stderr.isatty()

    def __call__(self, p: SweepProgress) -> None:
        if self.tty:
            if self.bar is None:
                from tqdm.auto import tqdm

                self.bar = tqdm(total=p.total, initial=p.done - 1, unit="point", desc="sweep")
            self.bar.update(1)
            return
        eta = p.row.get("eta")
        sys.stderr.write(f"sweep: point {p.row.get('point')} done ({p.done}/{p.total}), "
                         f"{p.row.get('status')}, eta = {'-' if eta is None else f'{eta:.6g}'}"
                         f", ETA {p.eta_seconds:.0f} s\n")
        sys.stderr.flush()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run(args: argparse.Namespace) -> int:
    """Validate, run the sweep, write the files, print the summary."""
    config = config_from(args, chains=True)
    be = backend_from(args)
    progress = None if args.quiet else _Progress()  # -q: no line per point
    try:
        # run_sweep checks --out and takes its lock before any point is solved
        res = run_sweep(config, backend=be, out=args.out, plots=not args.no_plots,
                        on_point=progress)
    finally:
        if progress is not None:
            progress.close()
    if args.json:
        emit_json(res.to_dict())
    else:
        emit(res.summary())
        emit(f"wrote sweep.csv, sweep.json and {len(res.files) - 2} figures to {args.out}/")
    if not res.success:
        sys.stderr.write(f"ecd-opt sweep: {res.failed} of {len(res.rows)} points failed "
                         "(see status and message in sweep.csv)\n")
        return 1
    return 0
