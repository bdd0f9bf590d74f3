"""Entry point of ``ecd-opt``: sub-commands, error handling, exit codes.

Exit codes: 0 success; 1 a solver failure or failed verification (the
result still says what happened); 2 bad input (one line on stderr, no
traceback); 130 interrupted (Ctrl-C: one line, no result folder written);
143 terminated (``SIGTERM``: cleaned up like a Ctrl-C).

Figures are drawn with matplotlib's Agg backend whatever ``MPLBACKEND``
says; Python warnings (numpy ``RuntimeWarning``...) and CasADi's own
messages go to the log, shown with ``-v``.

Each sub-command lives in its own module of this package, exposing ``NAME``,
``HELP``, ``add_arguments(parser)`` and ``run(args) -> int``.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import sys
import warnings
from collections.abc import Iterator, Sequence
from types import ModuleType
from typing import Any, NoReturn

from .. import __version__, _interrupt
from .._side import SideProcess
from ..errors import EcdOptError, InputError
from . import _classify, _evaluate, _gamma, _reproduce, _solve, _sweep, _variation

COMMANDS: tuple[ModuleType, ...] = (_solve, _evaluate, _gamma, _variation, _classify, _sweep,
                                    _reproduce)

EXIT_OK, EXIT_FAILED, EXIT_INPUT = 0, 1, 2
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line and exits 2."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(EXIT_INPUT)


def _add_verbosity(parser: argparse.ArgumentParser) -> None:
    """``-v`` / ``-q``, accepted before and after the sub-command (no default: not reset)."""
    parser.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS,
                        help="more logging (-vv: debug)")
    parser.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                        help="no progress lines on stderr")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every sub-command."""
    parser = _Parser(prog="ecd-opt", description=(
        "Energy cyclo-directionality analysis and efficiency optimisation of cyclic "
        "two-link arm motions."))
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    _add_verbosity(parser)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for mod in COMMANDS:
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP)
        _add_verbosity(p)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: Sequence[str] | None = None, *, side: SideProcess | None = None,
         keep: list[Any] | None = None) -> int:
    """Run ``ecd-opt`` with ``argv`` (default ``sys.argv[1:]``); return the exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        Command-line arguments (default ``sys.argv[1:]``).
    side : SideProcess, optional
        A second process started before this module was imported (the
        ``ecd-opt`` script's, for ``solve``); ``solve`` takes it over, any
        other command leaves it to the caller to close.
    keep : list, optional
        ``solve`` appends the large objects it built (the CasADi problem and
        model): the ``ecd-opt`` script keeps them alive until its quick
        exit, which skips freeing them.

    Returns
    -------
    int
        0 success, 1 solver failure, 2 bad input, 130 interrupted, 143 terminated.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code) if isinstance(exc.code, int) else EXIT_INPUT
    args.verbose = int(getattr(args, "verbose", 0) or 0)
    args.quiet = bool(getattr(args, "quiet", False))
    args.started_side = side
    args.keep = keep
    logging.basicConfig(level=logging.WARNING - 10 * min(args.verbose, 2),
                        format="%(levelname)s %(name)s: %(message)s")
    _agg_backend()
    with _interrupt.watching():
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    """The sub-command with the exit codes of :func:`main` (an interrupt is 130, even one
    that a CasADi call turned into another exception)."""
    try:
        with _warnings_to_log():
            return int(args._run(args))
    except KeyboardInterrupt as exc:
        return _interrupted(args, isinstance(exc, _interrupt.Terminated))
    except Exception as exc:
        if _interrupt.requested():
            return _interrupted(args, False)
        if isinstance(exc, InputError):
            sys.stderr.write(f"ecd-opt {args.command}: error: {exc}\n")
            return EXIT_INPUT
        if isinstance(exc, EcdOptError):
            sys.stderr.write(f"ecd-opt {args.command}: failed: {exc}\n")
            return EXIT_FAILED
        raise


def _interrupted(args: argparse.Namespace, term: bool) -> int:
    """One line on stderr; 143 for a ``SIGTERM``, 130 for a Ctrl-C."""
    if term or _interrupt.terminated():
        sys.stderr.write(f"ecd-opt {args.command}: terminated\n")
        return EXIT_TERMINATED
    sys.stderr.write(f"ecd-opt {args.command}: interrupted\n")
    return EXIT_INTERRUPTED


def _agg_backend() -> None:
    """Draw with Agg: files only, whatever ``MPLBACKEND`` says (a bad one would raise)."""
    if "matplotlib" in sys.modules:
        import matplotlib

        matplotlib.use("Agg")
    else:
        os.environ["MPLBACKEND"] = "Agg"


@contextlib.contextmanager
def _warnings_to_log() -> Iterator[None]:
    """Route Python warnings to the ``py.warnings`` logger (INFO, shown with ``-v``)."""
    log = logging.getLogger("py.warnings")

    def show(message: Warning | str, category: type[Warning], filename: str, lineno: int,
             file: Any = None, line: str | None = None) -> None:
        log.info("%s: %s", category.__name__, message)

    with warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.showwarning = show
        yield

