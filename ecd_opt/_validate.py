"""Validation helpers shared by the parameter dataclasses and readers (private).

Only ``int`` and ``float`` (and numpy integer/floating scalars) are numbers:
``bool`` and ``str`` are rejected even though ``float()`` would accept them,
because TOML and JSON have real number types. Integers too large for a
float (a 400-digit literal) are rejected with the field's name, never an
``OverflowError``. Every check takes optional bounds ``lo``/``hi`` so that a
field can carry its physically meaningful range.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .errors import InputError

#: allowed period range [s] of every trajectory, bound and sample: a millisecond to
#: almost three hours (outside it the cycle averages under- or overflow)
PERIOD_MIN, PERIOD_MAX = 1e-3, 1e4
#: largest magnitude of a Fourier coefficient [rad] (a thousand radians is 160 turns)
COEFFICIENT_MAX = 1e3


def is_number(value: Any) -> bool:
    """True for ``int``/``float`` and numpy integer/floating scalars, never ``bool``."""
    if isinstance(value, (bool, np.bool_)):
        return False
    return isinstance(value, (int, float, np.integer, np.floating))


def _range(lo: float | None, hi: float | None) -> str:
    if lo is None and hi is None:
        return ""
    return f" (allowed range [{'-inf' if lo is None else lo:g}, {'inf' if hi is None else hi:g}])"


def number(name: str, value: Any, lo: float | None = None, hi: float | None = None) -> float:
    """Return ``value`` as a finite float in ``[lo, hi]`` (either end optional).

    Raises :class:`InputError` naming ``name`` for a non-number (``bool``,
    ``str``...), an integer too large for a float, a non-finite value or a
    value out of range.
    """
    if not is_number(value):
        raise InputError(f"{name} must be a finite number{_range(lo, hi)}, got {_show(value)}")
    try:
        x = float(value)
    except OverflowError:
        raise InputError(f"{name} is too large{_range(lo, hi)}, got an integer of "
                         f"{_digits(value)} digits") from None
    if not math.isfinite(x):
        raise InputError(f"{name} must be a finite number{_range(lo, hi)}, got {x!r}")
    if (lo is not None and x < lo) or (hi is not None and x > hi):
        raise InputError(f"{name} must be in [{'-inf' if lo is None else f'{lo:g}'}, "
                         f"{'inf' if hi is None else f'{hi:g}'}], got {x!r}")
    return x


def _digits(value: Any) -> int:
    return int(abs(int(value)).bit_length() * math.log10(2)) + 1


def show(value: Any) -> str:
    """``repr(value)`` cut to 60 characters, for messages."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


_show = show


def period(name: str, value: Any) -> float:
    """Return ``value`` as a period [s]: ``> 0`` and in ``[PERIOD_MIN, PERIOD_MAX]``."""
    return number(name, positive(name, value), PERIOD_MIN, PERIOD_MAX)


def finite(name: str, value: Any) -> float:
    """Return ``value`` as a float, raising :class:`InputError` unless a finite number."""
    return number(name, value)


def positive(name: str, value: Any, hi: float | None = None, *, lo: float = 0.0) -> float:
    """Return ``value`` as a float, requiring ``lo < value (<= hi)`` (``lo`` = 0 by default)."""
    x = number(name, value)
    if x <= lo or (hi is not None and x > hi):
        if hi is None:
            raise InputError(f"{name} must be > {lo:g} (allowed range ({lo:g}, inf)), got {x!r}")
        raise InputError(f"{name} must be in ({lo:g}, {hi:g}], got {x!r}")
    return x


def nonnegative(name: str, value: Any, hi: float | None = None) -> float:
    """Return ``value`` as a float, requiring ``0 <= value (<= hi)``."""
    x = number(name, value)
    if x < 0.0 or (hi is not None and x > hi):
        if hi is None:
            raise InputError(f"{name} must be >= 0 (allowed range [0, inf)), got {x!r}")
        raise InputError(f"{name} must be in [0, {hi:g}], got {x!r}")
    return x


def in_closed(name: str, value: Any, lo: float, hi: float) -> float:
    """Return ``value`` as a float in the closed interval ``[lo, hi]``."""
    x = number(name, value)
    if not lo <= x <= hi:
        raise InputError(f"{name} must be in [{lo}, {hi}], got {x!r}")
    return x


def in_open(name: str, value: Any, lo: float, hi: float) -> float:
    """Return ``value`` as a float in the open interval ``(lo, hi)``."""
    x = number(name, value)
    if not lo < x < hi:
        raise InputError(f"{name} must be in ({lo}, {hi}), got {x!r}")
    return x


def integer(name: str, value: Any, lo: int, hi: int | None = None) -> int:
    """Return ``value`` as an int with ``lo <= value (<= hi)``; bools and strings are rejected."""
    if not is_number(value):
        raise InputError(f"{name} must be an integer, got {_show(value)}")
    if isinstance(value, (float, np.floating)):
        if not (math.isfinite(value) and float(value).is_integer()):
            raise InputError(f"{name} must be an integer, got {value!r}")
    v = int(value)
    if v < lo or (hi is not None and v > hi):
        rng = f"in [{lo}, {hi}]" if hi is not None else f">= {lo}"
        shown = str(v) if abs(v) < 10**30 else f"an integer of {_digits(v)} digits"
        raise InputError(f"{name} must be an integer {rng}, got {shown}")
    return v


def vector(name: str, value: Any, size: int, lo: float | None = None,
           hi: float | None = None) -> tuple[float, ...]:
    """Return ``value`` as a tuple of ``size`` finite floats (each in ``[lo, hi]``)."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise InputError(f"{name} must be a list of {size} finite numbers, got {_show(value)}")
    if isinstance(value, np.ndarray):
        arr = list(value.ravel())
    else:
        arr = list(value)
    if len(arr) != size:
        raise InputError(f"{name} must have {size} entries, got {len(arr)}")
    return tuple(number(f"{name}[{i}]", x, lo, hi) for i, x in enumerate(arr))


def array(name: str, value: Any, shape: tuple[int, ...], bound: float | None = None
          ) -> np.ndarray:
    """Return ``value`` as a float array of exactly ``shape``, finite (``|x| <= bound``).

    Nested lists are checked entry by entry: strings, booleans and integers
    too large for a float are rejected with the entry's index.
    """
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "iuf":
            raise InputError(f"{name} must be a numeric array of shape {shape}, "
                             f"got dtype {value.dtype}")
        arr = np.asarray(value, dtype=float)
    else:
        arr = np.asarray(_nested(name, value), dtype=float)
    if arr.shape != shape:
        raise InputError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must contain only finite numbers")
    if bound is not None and arr.size and float(np.max(np.abs(arr))) > bound:
        raise InputError(f"{name} entries must be in [-{bound:g}, {bound:g}], "
                         f"got {float(np.max(np.abs(arr)))!r}")
    return arr


def _nested(name: str, value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        return [_nested(f"{name}[{i}]", x) for i, x in enumerate(value)]
    if isinstance(value, np.ndarray):
        return array(name, value, value.shape)
    return number(name, value)


def pair(
    name: str,
    value: Any,
    *,
    broadcast: bool = False,
    above: float | None = None,
    increasing: bool = False,
    ends: tuple[str, str] | None = None,
    within: tuple[float | None, float | None] = (None, None),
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
    within : (float or None, float or None)
        Both entries must lie in ``[lo, hi]`` (either end optional): the
        field's physical range.
    """
    if broadcast and np.isscalar(value) and not isinstance(value, (str, bytes)):
        value = (value, value)
    if ends is not None and isinstance(value, (Sequence, np.ndarray)) and len(value) != 2:
        raise InputError(f"{name} must be a pair ({ends[0]}, {ends[1]}), got {value!r}")
    lo, hi = within
    labels = (f"{name}.{ends[0]}", f"{name}.{ends[1]}") if ends else (f"{name}[0]", f"{name}[1]")
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise InputError(f"{name} must be a list of 2 finite numbers, got {_show(value)}")
    if len(value) != 2:
        raise InputError(f"{name} must have 2 entries, got {len(value)}")
    a, b = (number(label, x) for label, x in zip(labels, value))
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
    for label, x in zip(labels, (a, b)):
        number(label, x, lo, hi)
    return a, b


#: joints of a chain: 2 to this many (a per-joint setting has one entry per joint)
JOINTS_MAX = 6


def per_joint(name: str, value: Any, lo: float | None = None,
              hi: float | None = None) -> tuple[float, ...]:
    """A per-joint setting: one number for every joint, or a list of 2 to 6 numbers.

    One number is returned as a pair (the two-link arm's); :func:`fit_joints`
    spreads it over a chain. Each entry must lie in ``[lo, hi]``.
    """
    if np.isscalar(value) and not isinstance(value, (str, bytes)):
        value = (value, value)
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise InputError(f"{name} must be a number or a list of 2 to {JOINTS_MAX} finite "
                         f"numbers (one per joint), got {_show(value)}")
    if not 2 <= len(value) <= JOINTS_MAX:
        raise InputError(f"{name} must have 2 to {JOINTS_MAX} entries (one per joint), "
                         f"got {len(value)}")
    return tuple(number(f"{name}[{i}]", x, lo, hi) for i, x in enumerate(value))


def fit_joints(name: str, values: Sequence[Any], n: int, against: str = "") -> tuple[Any, ...]:
    """``values`` for ``n`` joints: as given when there are ``n``; one value for all when
    every entry is the same (one number, or a default); else an error naming the field
    (``against`` says where ``n`` comes from; default: the arm)."""
    vals = tuple(values)
    if len(vals) == n:
        return vals
    if vals and all(x == vals[0] for x in vals):
        return (vals[0],) * n
    where = against or f"the arm has {n} joints"
    raise InputError(f"{name} has {len(vals)} entries but {where}: give one value per joint, "
                     f"or one value for all")
