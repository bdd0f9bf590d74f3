"""Settings of a design sweep: the ``[sweep]`` table of a config.

Notation
--------
A *dotted key* ``"table.key"`` names one config value (``"arm.m2"``,
``"task.force"``, ``"drive.R"``, ``"fourier.harmonics"``); one field of one
link of a chain is ``"arm.links.<i>.<key>"`` (``i`` 0-based as in
``arm.links[i]``, ``key`` one of ``m I l lc``: ``"arm.links.0.m"``), and
``"arm.n_links"`` takes the first ``n`` tables of ``[arm] links``
(:mod:`ecd_opt.sweep.keys`); its *grid* is the list of values it takes.
The sweep solves the full product of the grids (the last key varies
fastest), each point a whole config.

In TOML, quote the dotted keys (``"arm.m2" = [0.5, 1.0]``) or write them
bare (``arm.m2 = [0.5, 1.0]``, which TOML reads as a nested table); both
mean the same. A value that is itself a list is one grid entry:
``"task.force" = [[0, -2], [0, -5]]`` is a grid of two forces.

This module only checks the shape of the table (keys of these forms, each
given once, quoted or bare; non-empty grids without repeats, ``1`` and
``1.0`` being one value; the product size); whether each key exists and each value
is accepted is checked by :func:`ecd_opt.sweep.grid.expand_grid` against
the rest of the config, before any work starts.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from .._repr import RoundedRepr
from ..errors import InputError

__all__ = ["MAX_POINTS", "SweepSettings", "canonical", "freeze", "identity", "thaw"]

#: largest accepted product of the grids
MAX_POINTS = 100_000


def _flatten(table: Mapping[str, Any], prefix: str = "",
             out: dict[str, Any] | None = None) -> dict[str, Any]:
    out = {} if out is None else out
    for key, val in table.items():
        name = f"{prefix}{key}"
        if isinstance(val, Mapping):
            _flatten(val, f"{name}.", out)
        elif name in out:  # "arm.m2" quoted and arm.m2 bare: TOML keeps both
            raise InputError(f"sweep: key \"{name}\" is given twice (quoted and as a bare "
                             "dotted key); give it once")
        else:
            out[name] = val
    return out


def _dotted(key: Any) -> bool:
    """Whether ``key`` is ``"table.key"`` or ``"arm.links.<i>.<key>"`` (``i`` a 0-based index)."""
    if not isinstance(key, str):
        return False
    parts = key.split(".")
    if len(parts) == 2:
        return all(parts)
    return (len(parts) == 4 and parts[:2] == ["arm", "links"] and parts[2].isdigit()
            and parts[2].isascii() and bool(parts[3]))


def canonical(value: Any) -> str:
    """The JSON text of a grid value (tuples as lists), as shown in messages."""
    return json.dumps(value, sort_keys=True)


def _same(value: Any) -> Any:
    """Numbers as floats (``1`` and ``1.0`` are one value), lists recursively."""
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float)):
        try:
            return float(value)
        except OverflowError:
            return value
    if isinstance(value, (list, tuple)):
        return [_same(x) for x in value]
    if isinstance(value, Mapping):
        return {str(k): _same(x) for k, x in value.items()}
    return value


def identity(value: Any) -> str:
    """The text that identifies a grid value: equal numbers (``1``, ``1.0``) give one text.

    Used to find repeated values and to match a point with its journal row.
    """
    try:
        return json.dumps(_same(value), sort_keys=True)
    except (TypeError, ValueError):
        return repr(value)


def freeze(value: Any) -> Any:
    """Lists to tuples, recursively (grid values are kept hashable)."""
    if isinstance(value, (list, tuple)):
        return tuple(freeze(x) for x in value)
    return value


def thaw(value: Any) -> Any:
    """Tuples to lists, recursively (the TOML / JSON form of a grid value)."""
    if isinstance(value, (list, tuple)):
        return [thaw(x) for x in value]
    return value


@dataclass(frozen=True, repr=False)
class SweepSettings(RoundedRepr):
    """``[sweep]``: a grid of values per dotted config key.

    Parameters
    ----------
    grid : tuple of (str, tuple)
        ``(dotted key, values)`` pairs in the order of the file; each key
        is ``"table.key"`` or ``"arm.links.<i>.<key>"`` (one field of one
        link of a chain), each grid a non-empty list without repeated
        values. Empty (the default) means no sweep.

    Raises
    ------
    InputError
        For a malformed key, a grid that is not a non-empty list, a
        repeated value, a repeated key, or more than :data:`MAX_POINTS`
        points.
    """

    grid: tuple[tuple[str, tuple[Any, ...]], ...] = ()

    def __post_init__(self) -> None:
        seen: set[str] = set()
        out = []
        for item in self.grid:
            try:
                key, values = item
            except (TypeError, ValueError):
                raise InputError(f"sweep: each entry must be (key, values), got {item!r}"
                                 ) from None
            if not _dotted(key):
                raise InputError(f"sweep: key {key!r} must be a dotted config key "
                                 "'table.key', e.g. \"arm.m2\", or 'arm.links.<i>.<key>' for "
                                 "one link of a chain, e.g. \"arm.links.0.m\"")
            if key in seen:
                raise InputError(f"sweep: key {key!r} is given twice")
            seen.add(key)
            if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, (list, tuple)):
                raise InputError(f"sweep: \"{key}\" must be a non-empty list of values, "
                                 f"got {values!r}")
            if len(values) == 0:
                raise InputError(f"sweep: \"{key}\" has an empty grid (give at least one value)")
            seen_values: dict[str, Any] = {}
            for x in values:
                same = seen_values.setdefault(identity(x), x)
                if same is not x:
                    shown = canonical(x) if canonical(x) == canonical(same) else \
                        f"{canonical(x)} (= {canonical(same)})"
                    raise InputError(f"sweep: \"{key}\" repeats the value {shown}")
            out.append((key, tuple(freeze(x) for x in values)))
        object.__setattr__(self, "grid", tuple(out))
        if self.size > MAX_POINTS:
            raise InputError(f"sweep: the grid has {self.size} points, more than the "
                             f"allowed {MAX_POINTS}")

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> SweepSettings:
        """From the parsed ``[sweep]`` TOML table (quoted or bare dotted keys)."""
        return cls(grid=tuple(_flatten(table).items()))

    @property
    def keys(self) -> tuple[str, ...]:
        """The swept dotted keys, in file order."""
        return tuple(k for k, _ in self.grid)

    @property
    def size(self) -> int:
        """Number of points of the full product (0 without a grid)."""
        return math.prod(len(vals) for _, vals in self.grid) if self.grid else 0

    def to_dict(self) -> dict[str, Any]:
        """``{dotted key: list of values}`` (round-trips through :meth:`from_table`)."""
        return {k: [thaw(x) for x in vals] for k, vals in self.grid}
