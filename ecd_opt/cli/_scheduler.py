"""``--scheduler`` and ``--workers``: the execution backend of ``sweep`` and ``classify``."""

from __future__ import annotations

import argparse
from typing import Any

from ..errors import InputError
from ..parallel import SCHEDULERS, Backend


def add_scheduler_arguments(parser: argparse.ArgumentParser, default: str | None,
                            default_text: str) -> None:
    """Add ``--scheduler WHERE`` (default ``default``) and ``--workers N``."""
    parser.add_argument("--scheduler", default=default, metavar="WHERE",
                        help=f"{' | '.join(SCHEDULERS)} | tcp://HOST:PORT: in this process, "
                             "on local processes, on a Dask LocalCluster, or on a running Dask "
                             f"scheduler (default: {default_text})")
    parser.add_argument("--workers", metavar="N", default=None,
                        help="worker processes of processes / local (default: all cores)")


def backend_from(args: argparse.Namespace, default: str = "processes") -> Backend:
    """The validated backend of ``--scheduler`` (``default`` if absent) and ``--workers``."""
    workers: Any = args.workers
    if workers is not None:
        try:
            workers = int(workers)
        except ValueError:
            raise InputError(f"--workers must be an integer >= 1, got {args.workers!r}"
                             ) from None
    return Backend(args.scheduler or default, workers)
