"""The per-process cache of built CasADi objects (private).

Notation
--------
A *structural key* is the part of a config that decides what CasADi
builds: the harmonics ``m``, the quadrature nodes ``N`` and ``t_b / T``
(``tb_fraction``) for the NLPs (plus the build-time ``[solve]`` settings of
the efficiency NLP), and for the batch evaluator also the arm, the task and
the force, which it bakes in as constants. Everything else (arm, force,
drive, bounds, ``gamma``, seeds) enters a solve as NLP parameters or bounds.

Task functions that run in worker processes (a sweep point, a block of a
classification dataset, the job's second process) receive plain, picklable
tasks and build what they need through :func:`cached`, so a worker builds
each object once and reuses it for every task with the same key. This is
deliberately the one module-level cache of the package: in a worker process
it lives as long as the worker; in the parent (serial backend) it holds at
most :data:`MAX_ENTRIES` entries (least recently used dropped first) and
:func:`clear_cache` empties it. Only the task functions read it; the
builders they call (``shared_...`` functions next to each built type) name
their keys.
"""

from __future__ import annotations

import os
import socket
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Any, TypeVar

__all__ = ["MAX_ENTRIES", "build_count", "cached", "clear_cache", "worker_name"]

#: at most this many built objects are kept per process
MAX_ENTRIES = 16

_BUILT: OrderedDict[Hashable, Any] = OrderedDict()
_BUILDS: dict[str, int] = {}

_B = TypeVar("_B")


def cached(key: Hashable, build: Callable[[], _B]) -> _B:
    """The object built for ``key`` in this process, building it on first use."""
    if key in _BUILT:
        _BUILT.move_to_end(key)
        out: _B = _BUILT[key]
        return out
    obj = build()
    _BUILT[key] = obj
    kind = str(key[0]) if isinstance(key, tuple) and key else str(key)
    _BUILDS[kind] = _BUILDS.get(kind, 0) + 1
    while len(_BUILT) > MAX_ENTRIES:
        _BUILT.popitem(last=False)
    return obj


def clear_cache() -> None:
    """Forget everything built in this process (and the build counts)."""
    _BUILT.clear()
    _BUILDS.clear()


def build_count(kind: str) -> int:
    """How often objects of ``kind`` (``"efficiency"``, ``"gamma"``, ...) were built here."""
    return _BUILDS.get(kind, 0)


def worker_name() -> str:
    """``host:pid`` of this process."""
    return f"{socket.gethostname()}:{os.getpid()}"
