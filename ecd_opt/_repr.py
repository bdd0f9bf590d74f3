"""Short reprs: floats rounded to 6 significant digits, as the summaries print them (private).

Notation
--------
``rounded(x)`` is ``repr(x)`` with every float (also inside arrays, tuples,
lists and dicts) written ``f"{x:.6g}"``; arrays of more than 12 entries are
summarised by numpy. :class:`RoundedRepr` gives a dataclass that repr.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

__all__ = ["rounded", "RoundedRepr", "DIGITS"]

#: significant digits of a float in a repr
DIGITS = 6


def _float(x: float) -> str:
    return repr(float(f"{x:.{DIGITS}g}")) if math.isfinite(x) else repr(x)


def rounded(x: Any) -> str:
    """``repr(x)`` with floats rounded (see the module docstring)."""
    if isinstance(x, (bool, np.bool_)):
        return repr(bool(x))
    if isinstance(x, (float, np.floating)):
        return _float(float(x))
    if isinstance(x, np.ndarray):
        if x.dtype.kind != "f":
            return repr(x)
        body = np.array2string(x, separator=", ", threshold=12,
                               formatter={"float_kind": lambda v: _float(float(v))})
        return f"array({body})"
    if isinstance(x, tuple):
        inner = ", ".join(rounded(v) for v in x)
        return f"({inner},)" if len(x) == 1 else f"({inner})"
    if isinstance(x, list):
        return "[" + ", ".join(rounded(v) for v in x) + "]"
    if isinstance(x, dict):
        return "{" + ", ".join(f"{k!r}: {rounded(v)}" for k, v in x.items()) + "}"
    return repr(x)


class RoundedRepr:
    """Mixin for a ``@dataclass(repr=False)``: the dataclass repr with floats rounded."""

    def __repr__(self) -> str:
        parts = [f"{f.name}={rounded(getattr(self, f.name))}"
                 for f in dataclasses.fields(self) if f.repr]  # type: ignore[arg-type]
        return f"{type(self).__name__}({', '.join(parts)})"
