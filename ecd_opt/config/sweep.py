"""Settings of a design sweep: the ``[sweep]`` table of a config.

Notation
--------
A *dotted key* ``"table.key"`` names one config value (``"arm.m2"``,
``"task.force"``, ``"drive.R"``, ``"fourier.harmonics"``); its *grid*
is the list of values it takes. The sweep solves the full product of the
grids (the last key varies fastest), each point a whole config.

In TOML, quote the dotted keys (``"arm.m2" = [0.5, 1.0]``) or write them
bare (``arm.m2 = [0.5, 1.0]``, which TOML reads as a nested table); both
mean the same. A value that is itself a list is one grid entry:
``"task.force" = [[0, -2], [0, -5]]`` is a grid of two forces.

This module only checks the shape of the table (keys, non-empty grids
without repeats, the product size); whether each key exists and each value
is accepted is checked by :func:`ecd_opt.sweep.grid.expand_grid` against
the rest of the config, before any work starts.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..errors import InputError

__all__ = ["MAX_POINTS", "SweepSettings", "canonical", "freeze", "thaw"]

#: largest accepted product of the grids
MAX_POINTS = 100_000


def _flatten(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, val in table.items():
        name = f"{prefix}{key}"
        if isinstance(val, Mapping):
            out.update(_flatten(val, f"{name}."))
        else:
            out[name] = val
    return out


def canonical(value: Any) -> str:
    """The JSON text of a grid value (tuples as lists), used to compare values."""
    return json.dumps(value, sort_keys=True)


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


@dataclass(frozen=True)
class SweepSettings:
    """``[sweep]``: a grid of values per dotted config key.

    Parameters
    ----------
    grid : tuple of (str, tuple)
        ``(dotted key, values)`` pairs in the order of the file; each key
        is ``"table.key"``, each grid a non-empty list without repeated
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
            if not isinstance(key, str) or key.count(".") != 1 or not all(key.split(".")):
                raise InputError(f"sweep: key {key!r} must be a dotted config key "
                                 "'table.key', e.g. \"arm.m2\"")
            if key in seen:
                raise InputError(f"sweep: key {key!r} is given twice")
            seen.add(key)
            if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, (list, tuple)):
                raise InputError(f"sweep: \"{key}\" must be a non-empty list of values, "
                                 f"got {values!r}")
            if len(values) == 0:
                raise InputError(f"sweep: \"{key}\" has an empty grid (give at least one value)")
            texts = [canonical(x) for x in values]
            dup = next((t for i, t in enumerate(texts) if t in texts[:i]), None)
            if dup is not None:
                raise InputError(f"sweep: \"{key}\" repeats the value {dup}")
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
