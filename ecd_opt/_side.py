"""The job's second process: one worker of the standard library's process pool (private).

Notation
--------
``ecd-opt solve`` on two or more CPUs hands two pieces of its work to a
second process: the solve without ECD (while this one solves the ECD
problem) and the cycle figures (while this one solves the ``eta_T``
periods). :class:`SideProcess` is that process: a
:class:`concurrent.futures.ProcessPoolExecutor` with one ``spawn`` worker
(:data:`ecd_opt.parallel.START_METHOD`), so its tasks run one after the
other in submission order. A *task* is a module-level function with plain,
picklable arguments (configs, arrays, results); no CasADi object crosses
the pipe: a task builds what it needs through :mod:`ecd_opt._cache`, and
the same code on the same config builds the same NLP, so its answers equal
this process's bit for bit.

The worker's initializer imports the modules named by ``preload`` (the
``ecd-opt`` script starts the process before its own heavy imports, so
both import side by side), ignores ``SIGINT`` (a Ctrl-C is this process's
to handle) and starts a watchdog thread that ends the worker when its
parent is gone (also after ``kill -9``). Each task's log records are
carried back with its answer and re-emitted here, where the command's
logging configuration applies; the worker's Python warnings become log
records of ``py.warnings`` (INFO).
"""

from __future__ import annotations

import importlib
import logging
import multiprocessing
import os
import signal
import threading
import time
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from types import TracebackType
from typing import Any, Generic, TypeVar

from .parallel import START_METHOD

__all__ = ["SideLost", "SideProcess", "SideTask", "side_process_pays"]

_R = TypeVar("_R")

#: seconds between two checks of the worker's watchdog that its parent still lives
_WATCH_SECONDS = 0.5


class SideLost(RuntimeError):
    """The second process ended (or could not run a task) before answering; the caller
    does the task itself."""


def side_process_pays(n_workers: int) -> bool:
    """Whether a second process pays: two or more CPUs, and the Ipopt starts run serially.

    With ``solve.workers > 1`` the starts already use worker processes.
    """
    return (os.cpu_count() or 1) >= 2 and n_workers == 1


@dataclass(frozen=True)
class _Answer:
    """A task's outcome in the worker: its value or exception, and its log records."""

    ok: bool
    value: Any
    records: tuple[logging.LogRecord, ...]


class _Collect(logging.Handler):
    """Keeps the records of the running task, to send them with its answer."""

    def __init__(self) -> None:
        super().__init__()
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        record.msg, record.args = record.getMessage(), None  # plain text pickles
        record.exc_info = record.exc_text = None
        self.records.append(record)


_COLLECT = _Collect()  # the worker's handler (set up by _init; unused in the parent)


def _show(message: Warning | str, category: type[Warning], filename: str, lineno: int,
          file: Any = None, line: str | None = None) -> None:
    logging.getLogger("py.warnings").info("%s: %s", category.__name__, message)


def _watch(parent: int) -> None:
    while True:
        time.sleep(_WATCH_SECONDS)
        if os.getppid() != parent:  # re-parented: the parent is gone
            os._exit(1)


def _init(level: int, preload: tuple[str, ...], parent: int) -> None:
    """The worker's initializer (see the module notes)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch, args=(parent,), daemon=True,
                     name="ecd-opt-side-watchdog").start()
    root = logging.getLogger()
    root.handlers[:] = [_COLLECT]
    root.setLevel(level)
    warnings.showwarning = _show
    for name in preload:
        importlib.import_module(name)


def _call(fn: Callable[..., Any], args: tuple[Any, ...], kwargs: dict[str, Any],
          level: int) -> _Answer:
    """Run one task in the worker, at the caller's log level, with its records."""
    logging.getLogger().setLevel(level)
    _COLLECT.records = []
    try:
        out = _Answer(True, fn(*args, **kwargs), ())
    except Exception as exc:  # noqa: BLE001 - every failure goes back to the caller
        out = _Answer(False, exc, ())
    return _Answer(out.ok, out.value, tuple(_COLLECT.records))


class SideTask(Generic[_R]):
    """The answer of one task of a :class:`SideProcess` (a thin view of its future)."""

    def __init__(self, future: Future[_Answer]) -> None:
        self._future = future

    def done(self) -> bool:
        """Whether the answer (or the loss of the process) is known."""
        return self._future.done()

    def result(self) -> _R:
        """The task's return value; its exception is raised here.

        Raises
        ------
        SideLost
            The process ended before answering (the task may not have run).
        """
        try:
            ans = self._future.result()
        except (BrokenProcessPool, RuntimeError) as exc:
            raise SideLost(f"the second process is gone ({exc})") from None
        for rec in ans.records:
            logging.getLogger(rec.name).handle(rec)
        if not ans.ok:
            raise ans.value
        out: _R = ans.value
        return out


class SideProcess:
    """One second process (see the module notes); use it as a context manager.

    Parameters
    ----------
    preload : sequence of str
        Modules the worker imports as soon as it starts.

    Raises
    ------
    OSError, RuntimeError, ValueError
        When no process can be started here.
    """

    def __init__(self, preload: Sequence[str] = ()) -> None:
        ctx = multiprocessing.get_context(START_METHOD)
        self._pool = ProcessPoolExecutor(
            max_workers=1, mp_context=ctx, initializer=_init,
            initargs=(logging.getLogger().getEffectiveLevel(), tuple(preload), os.getpid()))
        self._pending: list[SideTask[Any]] = []
        self._after: list[tuple[Callable[..., Any], tuple[Any, ...]]] = []
        self._closed = False
        self._pid: SideTask[int] = self.submit(os.getpid)  # starts the worker now

    @property
    def pid(self) -> int:
        """The worker's process id (waits until it has started).

        Raises
        ------
        SideLost
            When it could not start.
        """
        return self._pid.result()

    def submit(self, fn: Callable[..., _R], /, *args: Any, **kwargs: Any) -> SideTask[_R]:
        """Queue ``fn(*args, **kwargs)``; returns at once. Then queue the :meth:`after_next` work.

        A closed or lost process takes no task: the returned task's
        :meth:`SideTask.result` raises :class:`SideLost`.
        """
        level = logging.getLogger().getEffectiveLevel()
        try:
            if self._closed:
                raise RuntimeError("closed")
            fut = self._pool.submit(_call, fn, args, kwargs, level)
        except (BrokenProcessPool, RuntimeError) as exc:
            fut = Future()
            fut.set_exception(exc)
        task: SideTask[_R] = SideTask(fut)
        self._pending.append(task)
        after, self._after = self._after, []
        for f, a in after:
            self.submit(f, *a)
        return task

    def after_next(self, fn: Callable[..., Any], /, *args: Any) -> None:
        """Queue ``fn(*args)`` right behind the next submitted task (work that must not delay
        an answer the caller will wait for, e.g. imports needed only by a later task)."""
        self._after.append((fn, args))

    def close(self, abort: bool = False) -> None:
        """Stop the process: after its queued tasks, or at once with ``abort``.

        A process whose every task has been answered is ended at once too:
        it holds nothing but built problems, and an orderly interpreter exit
        that frees large CasADi graphs takes a noticeable fraction of a second.
        """
        if self._closed:
            return
        self._closed = True
        if abort or all(t.done() for t in self._pending):
            self._kill()
        self._pool.shutdown(wait=True, cancel_futures=True)

    def _kill(self) -> None:
        try:
            pid = self._pid.result() if self._pid.done() else None
        except (SideLost, OSError):
            pid = None
        if pid is None:  # still starting (or lost): end the pool's worker by its handle
            terminate = getattr(self._pool, "terminate_workers", None)  # Python >= 3.14
            if terminate is not None:
                terminate()
            for proc in list((getattr(self._pool, "_processes", None) or {}).values()):
                proc.kill()
            return
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass

    def __enter__(self) -> SideProcess:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close(abort=kind is not None)
