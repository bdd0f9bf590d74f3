"""Ctrl-C and SIGTERM that no CasADi call can swallow (private).

A ``SIGINT`` raises ``KeyboardInterrupt`` where Python happens to be; when
that is inside a CasADi call (an Ipopt callback, an SX evaluation, a numpy
conversion of a ``DM``) CasADi may turn it into a failed Ipopt start, a
``RuntimeError`` or a ``SystemError``, and the run would go on as if nothing
had happened. While :func:`watching` is active (the ``ecd-opt`` command
installs it around each sub-command), the handler also records the
interrupt; :func:`check` raises ``KeyboardInterrupt`` again at the next
checkpoint (after every Ipopt solve, before a result folder is committed),
and :func:`requested` tells the command that an exception it sees is an
interrupt in disguise.

``SIGTERM`` is handled like ``SIGINT`` (the same clean-up of staging folders
and locks), but raises :class:`Terminated`, a ``KeyboardInterrupt``, and
:func:`terminated` tells it from a Ctrl-C (the command then exits 143).

:func:`deferred` holds both signals back for a short critical section (the
swap of a finished run into its folder): a signal that arrives inside it is
raised when the section ends, so the swap is never cut in half.

The record is process-wide because a signal is; it is cleared when the
outermost :func:`watching` starts and ends (an inner one is a no-op), and
it is only installed from the main thread (``signal.signal`` refuses others).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType

__all__ = ["Terminated", "watching", "check", "requested", "terminated", "deferred"]

_HIT = threading.Event()
_TERM = threading.Event()
_ACTIVE = threading.Event()


class Terminated(KeyboardInterrupt):
    """Raised for a ``SIGTERM`` while :func:`watching` is active (clean up like Ctrl-C)."""


def requested() -> bool:
    """Whether a ``SIGINT`` or ``SIGTERM`` arrived while :func:`watching` was active."""
    return _HIT.is_set()


def terminated() -> bool:
    """Whether the recorded interrupt was a ``SIGTERM``."""
    return _TERM.is_set()


def check() -> None:
    """Raise ``KeyboardInterrupt`` (:class:`Terminated` for a ``SIGTERM``) if one arrived."""
    if _TERM.is_set():
        raise Terminated
    if _HIT.is_set():
        raise KeyboardInterrupt


def _record(signum: int) -> None:
    _HIT.set()
    if signum == signal.SIGTERM:
        _TERM.set()


def _handler(signum: int, frame: FrameType | None) -> None:
    _record(signum)
    if signum == signal.SIGTERM:
        raise Terminated
    raise KeyboardInterrupt


@contextlib.contextmanager
def watching(*, sigterm: bool = True) -> Iterator[None]:
    """Record every ``SIGINT`` (and ``SIGTERM`` with ``sigterm``) inside the block.

    Each raises as usual (``KeyboardInterrupt``, :class:`Terminated`). The
    command line watches both; a library call (a sweep) only ``SIGINT``, and
    leaves what a ``SIGTERM`` does to the program that called it.
    """
    if threading.current_thread() is not threading.main_thread() or _ACTIVE.is_set():
        yield
        return
    _HIT.clear()
    _TERM.clear()
    watched = (signal.SIGINT, signal.SIGTERM) if sigterm else (signal.SIGINT,)
    previous = {s: signal.signal(s, _handler) for s in watched}
    _ACTIVE.set()
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        _ACTIVE.clear()
        _HIT.clear()
        _TERM.clear()


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold ``SIGINT`` and ``SIGTERM`` back inside the block; raise one that came at its end.

    Outside the main thread (where handlers cannot be installed) the block
    runs unprotected.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got: list[int] = []

    def hold(signum: int, frame: FrameType | None) -> None:
        got.append(signum)
        if _ACTIVE.is_set():
            _record(signum)

    previous = {s: signal.signal(s, hold) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
    if signal.SIGTERM in got:
        raise Terminated
    if got:
        raise KeyboardInterrupt
