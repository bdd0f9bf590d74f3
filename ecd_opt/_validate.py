"""Small validation helpers shared by the parameter dataclasses (private)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .errors import InputError


def finite(name: str, value: Any) -> float:
    """Return ``value`` as a float, raising :class:`InputError` unless finite."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(x):
        raise InputError(f"{name} must be a finite number, got {value!r}")
    return x


def positive(name: str, value: Any) -> float:
    """Return ``value`` as a float, requiring ``0 < value < inf``."""
    x = finite(name, value)
    if x <= 0.0:
        raise InputError(f"{name} must be > 0 (allowed range (0, inf)), got {x!r}")
    return x


def nonnegative(name: str, value: Any) -> float:
    """Return ``value`` as a float, requiring ``0 <= value < inf``."""
    x = finite(name, value)
    if x < 0.0:
        raise InputError(f"{name} must be >= 0 (allowed range [0, inf)), got {x!r}")
    return x


def in_closed(name: str, value: Any, lo: float, hi: float) -> float:
    """Return ``value`` as a float in the closed interval ``[lo, hi]``."""
    x = finite(name, value)
    if not lo <= x <= hi:
        raise InputError(f"{name} must be in [{lo}, {hi}], got {x!r}")
    return x


def in_open(name: str, value: Any, lo: float, hi: float) -> float:
    """Return ``value`` as a float in the open interval ``(lo, hi)``."""
    x = finite(name, value)
    if not lo < x < hi:
        raise InputError(f"{name} must be in ({lo}, {hi}), got {x!r}")
    return x


def integer(name: str, value: Any, lo: int, hi: int | None = None) -> int:
    """Return ``value`` as an int with ``lo <= value (<= hi)``; bools are rejected."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise InputError(f"{name} must be an integer, got {value!r}")
    v = int(value)
    if v < lo or (hi is not None and v > hi):
        rng = f"in [{lo}, {hi}]" if hi is not None else f">= {lo}"
        raise InputError(f"{name} must be an integer {rng}, got {v}")
    return v


def vector(name: str, value: Any, size: int) -> tuple[float, ...]:
    """Return ``value`` as a tuple of ``size`` finite floats."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise InputError(f"{name} must be a list of {size} finite numbers, got {value!r}")
    if isinstance(value, np.ndarray):
        arr = list(value.ravel())
    else:
        arr = list(value)
    if len(arr) != size:
        raise InputError(f"{name} must have {size} entries, got {len(arr)}")
    return tuple(finite(f"{name}[{i}]", v) for i, v in enumerate(arr))


def array(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """Return ``value`` as a float array of exactly ``shape`` with finite entries."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a numeric array of shape {shape}") from None
    if arr.shape != shape:
        raise InputError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must contain only finite numbers")
    return arr


def pair(
    name: str,
    value: Any,
    *,
    broadcast: bool = False,
    above: float | None = None,
    increasing: bool = False,
    ends: tuple[str, str] | None = None,
) -> tuple[float, float]:
    """Return ``value`` as a pair ``(a, b)`` of finite floats: the one pair/interval check.

    Parameters
    ----------
    name : str
        Field name for messages (``"classify.T_range"``, ``"gamma"``...).
    value : pair of numbers (or a number when ``broadcast``)
        The value to check.
    broadcast : bool
        A single number applies to both entries (per-joint settings).
    above : float, optional
        Each entry must be ``> above``.
    increasing : bool
        Require ``a < b`` (an interval ``[lo, hi]``).
    ends : (str, str), optional
        Names of the two entries (``("T_min", "T_max")``): messages then say
        ``name.T_min`` instead of ``name[0]``.
    """
    if broadcast and np.isscalar(value) and not isinstance(value, (str, bytes)):
        value = (value, value)
    if ends is not None and isinstance(value, (Sequence, np.ndarray)) and len(value) != 2:
        raise InputError(f"{name} must be a pair ({ends[0]}, {ends[1]}), got {value!r}")
    a, b = vector(name, value, 2)
    labels = (f"{name}.{ends[0]}", f"{name}.{ends[1]}") if ends else (f"{name}[0]", f"{name}[1]")
    if above is not None:
        for label, x in zip(labels, (a, b)):
            if not x > above:
                rng = "(0, inf)" if above == 0 else f"({above}, inf)"
                raise InputError(f"{label} must be > {above:g} (allowed range {rng}), got {x!r}")
    if increasing and not a < b:
        if ends:
            raise InputError(f"{labels[0]} must be < {labels[1]}, got {ends[0]} = {a}, "
                             f"{ends[1]} = {b} (inverted or empty interval)")
        raise InputError(f"{name} must be [lo, hi] with lo < hi, got [{a}, {b}]")
    return a, b
