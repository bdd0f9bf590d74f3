"""Ctrl-C that no CasADi call can swallow (private).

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

The record is process-wide because a signal is; it is cleared when
:func:`watching` starts and ends, and it is only installed from the main
thread (``signal.signal`` refuses others).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType

__all__ = ["watching", "check", "requested"]

_HIT = threading.Event()


def requested() -> bool:
    """Whether a ``SIGINT`` arrived while :func:`watching` was active."""
    return _HIT.is_set()


def check() -> None:
    """Raise ``KeyboardInterrupt`` if a ``SIGINT`` arrived (and was perhaps swallowed)."""
    if _HIT.is_set():
        raise KeyboardInterrupt


@contextlib.contextmanager
def watching() -> Iterator[None]:
    """Record every ``SIGINT`` (and raise ``KeyboardInterrupt`` as usual) inside the block."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        _HIT.set()
        raise KeyboardInterrupt

    _HIT.clear()
    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        _HIT.clear()
