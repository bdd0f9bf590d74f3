"""A second process for the main job: the relaxed solve and the cycle figures (private).

Notation
--------
The *helper* is one worker process started (``spawn``) at the beginning of
``ecd-opt solve``. It builds the job's efficiency problem itself from the
config (the same code on the same config builds the same NLP, so its
solves give the same answers, bit for bit, as this process would;
:mod:`ecd_opt._worker` keeps what it built) while this process builds its
own, then takes *tasks* in order: a module-level function and plain,
picklable arguments, answered in the same order. No CasADi object crosses
the pipe. The main job (:func:`ecd_opt.job.run_job`) solves the problem
without ECD there while it solves the ECD problem here, and the figures
(:func:`ecd_opt.reports.write_job_outputs`) draw the cycle figures there
while this process solves the ``eta_T`` periods.

The helper ignores ``SIGINT``: a Ctrl-C reaches this process (also when the
terminal sends it to both), and leaving the :class:`JobHelper` block on an
exception terminates the helper at once. The helper's log records are
collected per task and re-emitted here, where the logging configuration
of the command applies; its Python warnings become log records of
``py.warnings`` (INFO), as the ``ecd-opt`` command does with its own.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import warnings
from collections.abc import Callable
from multiprocessing.connection import Connection
from types import TracebackType
from typing import Any, Generic, TypeVar

from .parallel import START_METHOD

__all__ = ["HelperLost", "JobHelper", "Pending", "helper_wanted"]

_R = TypeVar("_R")

#: seconds a helper gets to leave after the end of the block, before it is terminated
_JOIN_SECONDS = 10.0


class HelperLost(RuntimeError):
    """The helper process ended, or its pipe broke, before answering (the caller does the
    task itself)."""


def helper_wanted(n_workers: int) -> bool:
    """Whether a helper pays: two or more CPUs, and the Ipopt starts run serially.

    With ``solve.workers > 1`` the starts already use worker processes (the
    helper, a daemon process, could not start its own).
    """
    return (os.cpu_count() or 1) >= 2 and n_workers == 1


class Pending(Generic[_R]):
    """The answer of one task, read from the helper when asked for (tasks answer in order)."""

    def __init__(self, helper: JobHelper, ticket: int) -> None:
        self._helper = helper
        self._ticket = ticket

    def result(self) -> _R:
        """The task's return value; its exception is raised here.

        Raises
        ------
        HelperLost
            The helper ended before answering (the task may not have run).
        """
        out: _R = self._helper._answer(self._ticket)
        return out


class JobHelper:
    """One helper process (see the module notes); use it as a context manager.

    Parameters
    ----------
    warm : callable
        Module-level function run first in the helper (e.g. building the
        problem), with ``args``.
    args : tuple
        Its plain, picklable arguments.
    """

    def __init__(self, warm: Callable[..., Any], *args: Any) -> None:
        ctx: Any = multiprocessing.get_context(START_METHOD)  # a spawn context
        self._conn, child = ctx.Pipe()
        level = logging.getLogger().getEffectiveLevel()
        self._proc = ctx.Process(target=_serve, args=(child, level), daemon=True,
                                 name="ecd-opt-helper")
        self._proc.start()
        child.close()
        self._sent = 0
        self._read = 0
        self._answers: dict[int, tuple[bool, Any]] = {}
        self._closed = False
        self._lost: HelperLost | None = None
        self._warm = self.submit(warm, *args)

    def submit(self, fn: Callable[..., _R], /, *args: Any, **kwargs: Any) -> Pending[_R]:
        """Queue ``fn(*args, **kwargs)`` in the helper; returns at once."""
        if self._closed:
            raise HelperLost("the helper process is closed")
        self._sent += 1
        try:
            self._conn.send((fn, args, kwargs))
        except (BrokenPipeError, ConnectionError, OSError) as exc:
            self._lost = HelperLost(f"the helper process is gone ({exc})")
        return Pending(self, self._sent)

    def ready(self) -> None:
        """Wait for the warm-up task; its exception is raised here."""
        self._warm.result()

    def _answer(self, ticket: int) -> Any:
        while self._read < ticket:
            if self._lost is not None:
                raise self._lost
            try:
                ok, value, records = self._conn.recv()
            except (EOFError, ConnectionError, OSError):
                self._proc.join(1.0)
                self._lost = HelperLost(f"the helper process ended (exit code "
                                        f"{self._proc.exitcode})")
                raise self._lost from None
            self._read += 1
            for rec in records:
                logging.getLogger(rec.name).handle(rec)
            self._answers[self._read] = (ok, value)
        ok, value = self._answers.pop(ticket)
        if not ok:
            raise value
        return value

    def close(self, abort: bool = False) -> None:
        """Stop the helper: after its queued tasks, or at once with ``abort``.

        A helper whose every task has been answered is terminated too: it
        holds nothing but built problems, and a clean interpreter exit that
        frees large CasADi graphs takes a noticeable fraction of a second.
        """
        if self._closed:
            return
        self._closed = True
        abort = abort or self._read == self._sent
        if not abort:
            try:
                self._conn.send(None)
            except (BrokenPipeError, OSError):
                abort = True
        if abort:
            self._proc.terminate()
        self._proc.join(_JOIN_SECONDS)
        if self._proc.is_alive():  # pragma: no cover - a helper stuck in a solve
            self._proc.kill()
            self._proc.join()
        self._conn.close()

    def __enter__(self) -> JobHelper:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close(abort=kind is not None)


class _Collect(logging.Handler):
    """Keeps the records of one task, to send them to the parent."""

    def __init__(self) -> None:
        super().__init__()
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        record.msg, record.args = record.getMessage(), None  # plain text pickles
        record.exc_info = record.exc_text = None
        self.records.append(record)


def _show(message: Warning | str, category: type[Warning], filename: str, lineno: int,
          file: Any = None, line: str | None = None) -> None:
    logging.getLogger("py.warnings").info("%s: %s", category.__name__, message)


def _serve(conn: Connection, level: int) -> None:
    """The helper's loop: run each task received, send ``(ok, value, records)`` back."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    collect = _Collect()
    root = logging.getLogger()
    root.handlers[:] = [collect]
    root.setLevel(level)
    warnings.showwarning = _show
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        fn, args, kwargs = task
        collect.records = []
        try:
            out: tuple[bool, Any] = (True, fn(*args, **kwargs))
        except Exception as exc:  # noqa: BLE001 - every failure goes back to the parent
            out = (False, exc)
        try:
            conn.send((*out, collect.records))
        except Exception as exc:  # noqa: BLE001 - an answer that does not pickle
            conn.send((False, RuntimeError(f"helper answer not sendable: {exc}"), []))
