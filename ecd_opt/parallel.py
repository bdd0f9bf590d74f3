"""Execution backends: serial, local processes, Dask, behind one Executor interface.

Notation
--------
A *task* is a plain, picklable value (a frozen dataclass of numbers,
strings and dicts, typically a config as :meth:`Config.to_dict`) handed to a
module-level function of :mod:`ecd_opt._worker`; a *backend* runs tasks
on a :class:`concurrent.futures.Executor`:

- ``serial``: :class:`SerialExecutor`, in this process, one task after the
  other (the reference).
- ``processes``: :class:`concurrent.futures.ProcessPoolExecutor` on this
  machine, by default one worker per core. Workers are started with the
  ``spawn`` method on every platform: the parent holds CasADi objects and
  may run threads (the batch evaluator's), and forking a multi-threaded
  process can deadlock; ``spawn`` is also what Dask's nanny uses, so both
  parallel backends run the same fresh-interpreter code path.
- ``local``: a Dask ``LocalCluster`` started here (``workers`` processes,
  one thread each) and closed afterwards.
- ``tcp://HOST:PORT``: a running Dask scheduler (``dask scheduler`` and
  ``dask worker`` on other machines). Dask is the optional extra
  ``ecd-opt[dask]``; asking for it without the extra is an
  :class:`~ecd_opt.errors.InputError`.

Dask tasks go through ``Client.get_executor(pure=False)``, so two equal
tasks are still run twice (each with its own ``worker`` and ``seconds``).

Reproducibility: a task carries everything that decides its result (its
config and seeds), and workers build what they need from it, so results do
not depend on the backend, the number of workers or the order in which
tasks finish. :func:`task_seeds` derives independent per-task seeds from
one seed with :meth:`numpy.random.SeedSequence.spawn`. :func:`run_tasks`
returns results in task order, whatever the completion order.

No compiled object crosses the wire: only tasks and plain results (numbers,
dicts, numpy arrays) are pickled. Each worker process builds its CasADi
Functions and Ipopt solvers once per structural key and reuses them
(:mod:`ecd_opt._worker`).
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any, Literal, TypeVar
from urllib.parse import urlsplit

import numpy as np

from . import _validate as v
from .errors import InputError

__all__ = ["MAX_WORKERS", "SCHEDULERS", "Backend", "SerialExecutor", "dask_available",
           "in_worker", "open_executor", "run_tasks", "task_seeds"]

logger = logging.getLogger(__name__)

#: the named schedulers (besides ``tcp://HOST:PORT``)
SCHEDULERS: tuple[str, ...] = ("serial", "processes", "local")

#: the start method of local worker processes (see the module docstring)
START_METHOD = "spawn"

#: set to "1" in the processes of the ``processes`` pool (see :func:`in_worker`)
_WORKER_ENV = "ECD_OPT_WORKER"
#: most worker processes of ``processes`` and ``local`` (``--workers``)
MAX_WORKERS = 256
#: seconds between two looks of a pool worker at its parent (it exits when the parent is gone)
PARENT_POLL = 0.2
#: the largest first message a Dask scheduler sends (its handshake is about 60 bytes)
_HANDSHAKE_MAX = 1 << 20

_T = TypeVar("_T")
_R = TypeVar("_R")


class SerialExecutor(Executor):
    """An :class:`~concurrent.futures.Executor` that runs each task at ``submit``.

    The reference backend: tasks run in this process, in submission order;
    an exception of a task is stored in its future (as with any executor).
    """

    def __init__(self) -> None:
        self._shutdown = False
        self._lock = threading.Lock()

    def submit(self, fn: Callable[..., _R], /, *args: Any, **kwargs: Any) -> Future[_R]:
        """Run ``fn(*args, **kwargs)`` now and return its completed future."""
        with self._lock:
            if self._shutdown:
                raise RuntimeError("cannot submit after shutdown")
        fut: Future[_R] = Future()
        fut.set_running_or_notify_cancel()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - stored like any executor does
            if isinstance(exc, (KeyboardInterrupt, SystemExit)):
                raise
            fut.set_exception(exc)
        return fut

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Refuse further tasks (nothing runs in the background)."""
        with self._lock:
            self._shutdown = True


def _mark_worker(parent: int | None = None) -> None:
    """Initializer of a pool worker: mark it, leave Ctrl-C to the parent, die with the parent.

    ``SIGINT`` is ignored (a Ctrl-C reaches the whole process group; the
    parent stops the workers itself), and a daemon thread ends the worker
    when its parent process is gone (killed, even by ``kill -9``), so no
    worker outlives the run holding the caller's terminal.
    """
    os.environ[_WORKER_ENV] = "1"
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if parent is None:
        return

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL)
        os._exit(1)

    threading.Thread(target=watch, name="ecd-opt-parent-watch", daemon=True).start()


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Terminate the pool's worker processes now (their tasks are abandoned)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.terminate()
    logger.debug("stopped %d worker processes", len(procs))


def in_worker() -> bool:
    """Whether this code runs inside a worker of a parallel backend.

    True in a process of the ``processes`` pool and in a Dask worker. Code
    that could itself fan out (e.g. the parallel starts of one solve) should
    then stay serial: the backend already keeps every core busy.
    """
    if os.environ.get(_WORKER_ENV) == "1":
        return True
    if "distributed" in sys.modules:
        try:
            from distributed import get_worker

            get_worker()
        except (ImportError, ValueError):
            return False
        return True
    return False


def dask_available() -> bool:
    """Whether ``dask.distributed`` can be imported (the ``[dask]`` extra)."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        return False
    return True


@dataclass(frozen=True)
class Backend:
    """Where tasks run: a validated ``--scheduler`` and ``--workers``.

    Parameters
    ----------
    scheduler : str
        ``"serial"``, ``"processes"``, ``"local"`` (a Dask ``LocalCluster``)
        or ``"tcp://HOST:PORT"`` (a running Dask scheduler).
    workers : int or None
        Worker processes (1 to :data:`MAX_WORKERS`) of ``processes`` and
        ``local``; ``None`` means one per core. A sweep starts at most one
        per point it solves. Must be ``None`` or 1 for ``serial``; ignored
        by ``tcp://`` (the cluster has its own workers).
    connect_timeout : float
        Seconds to wait for a ``tcp://`` scheduler (> 0).

    Raises
    ------
    InputError
        For an unknown scheduler, a malformed address, ``workers < 1``, or
        a Dask scheduler without the ``[dask]`` extra installed.
    """

    scheduler: str = "serial"
    workers: int | None = None
    connect_timeout: float = 10.0

    def __post_init__(self) -> None:
        s = self.scheduler
        if not isinstance(s, str) or not (s in SCHEDULERS or s.startswith("tcp://")):
            raise InputError(f"--scheduler must be one of {', '.join(SCHEDULERS)} or "
                             f"tcp://HOST:PORT, got {s!r}")
        if s.startswith("tcp://"):
            _host_port(s)
        if self.workers is not None:
            object.__setattr__(self, "workers",
                               v.integer("--workers", self.workers, 1, MAX_WORKERS))
            if s == "serial" and self.workers != 1:
                raise InputError(f"--workers must be 1 (or absent) with --scheduler serial, "
                                 f"got {self.workers}")
        object.__setattr__(self, "connect_timeout",
                           v.positive("connect_timeout", self.connect_timeout))
        if self.kind == "dask" and not dask_available():
            raise InputError(f"--scheduler {s} needs Dask: pip install 'ecd-opt[dask]' "
                             "(dask[distributed])")

    @property
    def kind(self) -> Literal["serial", "processes", "dask"]:
        """``serial``, ``processes`` or ``dask``."""
        if self.scheduler in ("serial", "processes"):
            return self.scheduler  # type: ignore[return-value]
        return "dask"

    @property
    def n_workers(self) -> int | None:
        """Worker processes this backend starts (``None``: a remote cluster decides)."""
        if self.scheduler == "serial":
            return 1
        if self.scheduler.startswith("tcp://"):
            return None
        return self.workers if self.workers is not None else (os.cpu_count() or 1)

    def check_reachable(self) -> None:
        """For ``tcp://``: raise :class:`InputError` unless a Dask scheduler answers there.

        A Dask scheduler sends its handshake as soon as a connection is
        accepted; a port that refuses, a peer that stays silent (or waits for
        a request, like an HTTP server) for ``min(connect_timeout, 5)``
        seconds, or one that sends anything else is refused in one line.
        """
        if not self.scheduler.startswith("tcp://"):
            return
        host, port = _host_port(self.scheduler)
        wait = min(self.connect_timeout, 5.0)
        try:
            with socket.create_connection((host, port), timeout=wait) as sock:
                sock.settimeout(wait)
                head = _recv_exactly(sock, 8)
                size = int.from_bytes(head, "little")
                if not 0 < size <= _HANDSHAKE_MAX:
                    raise _NotDask
                _recv_exactly(sock, size)
        except _NotDask:
            raise InputError(f"--scheduler {self.scheduler}: the peer there does not speak "
                             "Dask's protocol (is it a `dask scheduler`?)") from None
        except TimeoutError:
            raise InputError(f"--scheduler {self.scheduler}: no Dask scheduler answered within "
                             f"{wait:g} s (is `dask scheduler` running there?)") from None
        except OSError as exc:
            raise InputError(f"--scheduler {self.scheduler} is unreachable: "
                             f"{exc.strerror or exc} (is `dask scheduler` running there?)"
                             ) from None


class _NotDask(Exception):
    """The peer of a ``tcp://`` address sent something that is not a Dask handshake."""


def _recv_exactly(sock: socket.socket, n: int) -> bytes:
    buf = b""
    while len(buf) < n:
        part = sock.recv(n - len(buf))
        if not part:
            raise _NotDask
        buf += part
    return buf


def _host_port(address: str) -> tuple[str, int]:
    parts = urlsplit(address)
    try:
        port = parts.port
    except ValueError:
        port = None
    if parts.scheme != "tcp" or not parts.hostname or port is None or parts.path not in ("", "/"):
        raise InputError(f"--scheduler address must be tcp://HOST:PORT, got {address!r}")
    return parts.hostname, port


@contextlib.contextmanager
def open_executor(backend: Backend | str = "serial", workers: int | None = None
                  ) -> Iterator[Executor]:
    """Start the backend's executor, yield it, and shut everything down afterwards.

    Parameters
    ----------
    backend : Backend or str
        A :class:`Backend` or a scheduler name / address.
    workers : int, optional
        Worker count when ``backend`` is a string.

    Yields
    ------
    concurrent.futures.Executor
        On exit (also on an exception or Ctrl-C) pending tasks are
        cancelled, worker processes stopped and a ``LocalCluster`` closed.
    """
    be = backend if isinstance(backend, Backend) else Backend(backend, workers)
    if be.kind == "serial":
        ex = SerialExecutor()
        try:
            yield ex
        finally:
            ex.shutdown()
        return
    if be.kind == "processes":
        n = be.n_workers or 1
        logger.info("starting %d worker processes (%s)", n, START_METHOD)
        pool = ProcessPoolExecutor(max_workers=n, initializer=_mark_worker,
                                   initargs=(os.getpid(),),
                                   mp_context=multiprocessing.get_context(START_METHOD))
        try:
            yield pool
        except BaseException:  # Ctrl-C, SIGTERM or an error: do not wait for running tasks
            _stop_workers(pool)
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        else:
            pool.shutdown(wait=True)
        return
    with _dask_client(be) as client:
        yield client.get_executor(pure=False)


@contextlib.contextmanager
def _dask_client(be: Backend) -> Iterator[Any]:
    from distributed import Client, LocalCluster

    if be.scheduler == "local":
        n = be.n_workers or 1
        logger.info("starting a Dask LocalCluster with %d workers", n)
        with _quiet_dask():
            # no dashboard; its HTTP server on a free port (8787 may be taken)
            # the workers log errors only: their warnings when an interrupted run cancels
            # its tasks are not the user's business
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   dashboard_address=":0", scheduler_kwargs={"dashboard": False},
                                   silence_logs=logging.ERROR)
            try:
                with Client(cluster) as client:
                    client.run(_ignore_sigint)  # a Ctrl-C is the parent's to handle
                    yield client
            except BaseException:  # interrupted: close without Dask's complaints on stderr
                with _silent_dask():
                    cluster.close()
                raise
            else:
                cluster.close()
        return
    be.check_reachable()
    try:
        client = Client(be.scheduler, timeout=be.connect_timeout)
    except Exception as exc:  # noqa: BLE001 - whatever the peer did, one line
        raise InputError(f"--scheduler {be.scheduler} is unreachable: "
                         f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                         ) from None
    with client:
        yield client


def _ignore_sigint() -> None:
    """Run in each worker of a LocalCluster: ignore ``SIGINT`` (see :func:`_mark_worker`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def _silent_dask() -> Iterator[None]:
    """No log record of Dask's at all (its shutdown after a Ctrl-C logs errors)."""
    logs = [logging.getLogger(n) for n in ("distributed", "tornado", "asyncio")]
    old = [(lg.level, lg.propagate, lg.disabled) for lg in logs]
    for lg in logs:
        lg.disabled = True
    try:
        yield
    finally:
        for lg, (level, prop, disabled) in zip(logs, old):
            lg.setLevel(level)
            lg.propagate = prop
            lg.disabled = disabled


@contextlib.contextmanager
def _quiet_dask() -> Iterator[None]:
    """Dask's INFO chatter (scheduler start, each worker) only when this program logs INFO."""
    log = logging.getLogger("distributed")
    old = log.level
    if logging.getLogger().getEffectiveLevel() > logging.INFO:
        log.setLevel(max(old, logging.WARNING))
    try:
        yield
    finally:
        log.setLevel(old)


def run_tasks(
    executor: Executor,
    fn: Callable[[_T], _R],
    tasks: Sequence[_T],
    *,
    on_result: Callable[[int, _R], None] | None = None,
) -> list[_R]:
    """Run ``fn(task)`` for every task; return the results in task order.

    Parameters
    ----------
    executor : concurrent.futures.Executor
        From :func:`open_executor` (or any other).
    fn : callable
        A module-level (picklable) function of one task.
    tasks : sequence
        Plain picklable tasks.
    on_result : callable, optional
        Called as ``on_result(index, result)`` in this process as each task
        finishes (completion order), e.g. to append a row or show progress.

    Raises
    ------
    Exception
        The first exception raised by a task (or by a lost worker); the
        remaining tasks are cancelled.
    """
    results: list[Any] = [None] * len(tasks)
    if isinstance(executor, SerialExecutor):  # one by one, each reported as it finishes
        for i, t in enumerate(tasks):
            results[i] = executor.submit(fn, t).result()
            if on_result is not None:
                on_result(i, results[i])
        return results
    futures = {executor.submit(fn, t): i for i, t in enumerate(tasks)}
    try:
        for fut in as_completed(futures):
            i = futures[fut]
            results[i] = fut.result()
            if on_result is not None:
                on_result(i, results[i])
    except BaseException:
        for fut in futures:
            fut.cancel()
        raise
    return results


def task_seeds(seed: int, n: int) -> list[int]:
    """``n`` independent 64-bit seeds for ``n`` tasks from one ``seed``.

    Child ``i`` of ``numpy.random.SeedSequence(seed).spawn(n)``, as an int,
    so task ``i`` gets the same stream on every backend and worker count;
    ``numpy.random.default_rng(task_seeds(s, n)[i])`` is its generator.
    """
    seed = v.integer("seed", seed, 0)
    n = v.integer("n", n, 0)
    return [int(c.generate_state(1, np.uint64)[0]) for c in np.random.SeedSequence(seed).spawn(n)]
