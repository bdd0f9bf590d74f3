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
import queue
import signal
import threading
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection
from multiprocessing.reduction import ForkingPickler
from types import TracebackType
from typing import Any, Generic, TypeVar

from .parallel import START_METHOD

__all__ = ["AfterNext", "HelperLost", "JobHelper", "Pending", "helper_wanted"]

_R = TypeVar("_R")

#: seconds a helper gets to leave after the end of the block, before it is terminated
_JOIN_SECONDS = 10.0



@dataclass(frozen=True)
class AfterNext:
    """A task's answer, with work for the helper to do once the *next* task is answered.

    Work that must not delay an answer the caller waits for (importing the
    plotting modules after the relaxed solve's answer, before the figures
    are asked for). Only ``value`` is sent back; an exception of ``later``
    is logged and dropped (the task that needs its work fails on its own).
    """

    value: Any
    later: Callable[[], Any]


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
    warm : callable, optional
        Module-level function run first in the helper (e.g. building the
        problem), with ``args``; :meth:`warm` queues one later (a helper
        started before the caller knows its work: the ``ecd-opt`` script
        starts it before importing the package's heavy modules).
    args : tuple
        Its plain, picklable arguments.
    """

    def __init__(self, warm: Callable[..., Any] | None = None, *args: Any) -> None:
        ctx: Any = multiprocessing.get_context(START_METHOD)  # a spawn context
        tasks_in, self._tasks = ctx.Pipe(duplex=False)
        self._answers_in, answers_out = ctx.Pipe(duplex=False)
        level = logging.getLogger().getEffectiveLevel()
        self._proc = ctx.Process(target=_serve, args=(tasks_in, answers_out, level),
                                 daemon=True, name="ecd-opt-helper")
        self._proc.start()
        tasks_in.close()
        answers_out.close()
        # tasks are written by a thread: a large task must not block this process while
        # the helper is busy (a pipe holds 64 kB)
        self._outbox: queue.SimpleQueue[bytes | None] = queue.SimpleQueue()
        self._sender = threading.Thread(target=self._send_loop, daemon=True,
                                        name="ecd-opt-helper-sender")
        self._sender.start()
        self._sent = 0
        self._read = 0
        self._answers: dict[int, tuple[bool, Any]] = {}
        self._closed = False
        self._lost: HelperLost | None = None
        self._warm: Pending[Any] | None = None
        if warm is not None:
            self.warm(warm, *args)

    def warm(self, fn: Callable[..., Any], /, *args: Any) -> None:
        """Queue the warm-up task (the one :meth:`ready` waits for), at the log level of now.

        The helper takes this process's root log level at start; a command
        configures its logging later, so the warm-up task carries it again.
        """
        self.submit(_set_level, logging.getLogger().getEffectiveLevel())
        self._warm = self.submit(fn, *args)

    def submit(self, fn: Callable[..., _R], /, *args: Any, **kwargs: Any) -> Pending[_R]:
        """Queue ``fn(*args, **kwargs)`` in the helper; returns at once."""
        if self._closed:
            raise HelperLost("the helper process is closed")
        message = bytes(ForkingPickler.dumps((fn, args, kwargs)))  # an error is raised here
        self._sent += 1
        self._outbox.put(message)
        return Pending(self, self._sent)

    def _send_loop(self) -> None:
        """The sender thread: write the queued tasks in order; ``None`` ends the helper."""
        while True:
            message = self._outbox.get()
            try:
                if message is None:
                    self._tasks.send(None)
                    return
                self._tasks.send_bytes(message)
            except (BrokenPipeError, ConnectionError, OSError, ValueError) as exc:
                self._lost = HelperLost(f"the helper process is gone ({exc})")
                return

    def ready(self) -> None:
        """Wait for the warm-up task (if any); its exception is raised here."""
        if self._warm is not None:
            self._warm.result()

    def _answer(self, ticket: int) -> Any:
        while self._read < ticket:
            if self._lost is not None:
                raise self._lost
            try:
                ok, value, records = self._answers_in.recv()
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
        if abort:
            self._proc.terminate()
        self._outbox.put(None)  # the sender's last message (it stops on a closed pipe too)
        self._proc.join(_JOIN_SECONDS)
        if self._proc.is_alive():  # pragma: no cover - a helper stuck in a solve
            self._proc.kill()
            self._proc.join()
        self._sender.join(_JOIN_SECONDS)  # it ends when the helper's pipe is gone
        self._tasks.close()
        self._answers_in.close()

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


def _set_level(level: int) -> None:
    logging.getLogger().setLevel(level)


def _serve(tasks: Connection, answers: Connection, level: int) -> None:
    """The helper's loop: run each task received, send ``(ok, value, records)`` back."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    collect = _Collect()
    root = logging.getLogger()
    root.handlers[:] = [collect]
    root.setLevel(level)
    warnings.showwarning = _show
    later: list[list[Any]] = []  # [answers still to send first, function]
    while True:
        try:
            task = tasks.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        fn, args, kwargs = task
        collect.records = []
        try:
            value = fn(*args, **kwargs)
            if isinstance(value, AfterNext):
                later.append([1, value.later])
                value = value.value
            out: tuple[bool, Any] = (True, value)
        except Exception as exc:  # noqa: BLE001 - every failure goes back to the parent
            out = (False, exc)
        try:
            answers.send((*out, collect.records))
        except Exception as exc:  # noqa: BLE001 - an answer that does not pickle
            answers.send((False, RuntimeError(f"helper answer not sendable: {exc}"), []))
        _run_due(later)


def _run_due(later: list[list[Any]]) -> None:
    """After an answer: the deferred work that is due now; the rest waits one answer less."""
    due = [fn for left, fn in later if left <= 0]
    for entry in later:
        entry[0] -= 1
    later[:] = [entry for entry in later if entry[0] >= 0]
    for fn in due:
        try:
            fn()
        except Exception:  # noqa: BLE001 - the task that needs it will fail on its own
            logging.getLogger(__name__).exception("deferred helper work failed")
