"""Memory available to this process, to check a request before allocating (private).

Notation
--------
Sizes are in bytes. :func:`available_bytes` reads ``MemAvailable`` of
``/proc/meminfo`` (Linux), else the physical memory; :func:`check_fits`
raises :class:`~ecd_opt.errors.InputError` naming the field when an
estimate exceeds it.
"""

from __future__ import annotations

import os

from .errors import InputError

__all__ = ["available_bytes", "check_fits"]


def available_bytes() -> int | None:
    """Bytes of memory available for a new allocation, or ``None`` when unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError, AttributeError):
        return None


def _gib(n: float) -> str:
    return f"{n / 2**30:.3g} GiB"


def check_fits(name: str, value: int, need: float) -> None:
    """Raise :class:`InputError` when ``need`` bytes (for ``name = value``) exceed the memory."""
    have = available_bytes()
    if have is not None and need > have:
        raise InputError(f"{name} = {value} needs about {_gib(need)} of memory, more than the "
                         f"{_gib(have)} available; use fewer")
