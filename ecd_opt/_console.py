"""The ``ecd-opt`` script (private): the second process first, then the command, a quick exit.

``ecd-opt solve`` on two or more CPUs solves the problem without ECD and
draws the cycle figures in a second process (:func:`ecd_opt.cli._solve.job_side_process`).
This module starts that process before importing anything heavy, so that
its own imports run while this process imports the package and reads the
config; the command then hands it its work, or closes it (another
command, ``--help``, bad input, ``solve.workers > 1``).

When the command returns, its files are written and closed; freeing the
CasADi graphs it built, one node at a time, would then take about half a
second after the default ``ecd-opt solve``. The command hands them over
(``main(keep=...)``), the standard streams and the log are flushed, and the
process ends with ``os._exit`` while they are still alive.
An exception that the command lets through (a bug) takes the usual path,
with its traceback.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
from collections.abc import Sequence
from typing import NoReturn

__all__ = ["console"]

#: what the second process of ``ecd-opt solve`` imports as soon as it starts
_PRELOAD = ("ecd_opt.efficiency.pair",)


def console() -> NoReturn:
    """Run ``ecd-opt`` with ``sys.argv[1:]`` and exit with its code."""
    argv = sys.argv[1:]
    started = None
    built: list[object] = []  # kept alive until os._exit: freeing them takes 0.5 s
    if command_of(argv) == "solve" and (os.cpu_count() or 1) >= 2:
        from ._side import SideProcess

        try:  # the worker imports the solver's modules beside this process's own imports
            started = SideProcess(preload=_PRELOAD)
        except (OSError, RuntimeError, ValueError):  # no second process here: solve alone
            started = None
    try:
        from .cli.main import main

        code = main(argv, side=started, keep=built)
    finally:
        if started is not None:
            started.close(abort=True)  # a no-op when solve took it over
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):  # a closed pipe has nothing left to flush
            stream.flush()
    logging.shutdown()
    os._exit(code)


def command_of(argv: Sequence[str]) -> str | None:
    """The sub-command of ``argv``: its first word that is not an option (``-v``, ``-q``)."""
    return next((a for a in argv if not a.startswith("-")), None)
