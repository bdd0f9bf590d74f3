"""``[springs]``: a parallel torsion spring at each joint, fixed or co-designed.

Notation
--------
Spring ``i`` acts beside motor ``i`` with the torque ``tau_s,i = -k_i (q_i -
q0_i)`` [N m]: stiffness ``k_i`` [N m/rad], rest angle ``q0_i`` [rad]. The
CasADi graphs carry it as ``(k_i, kq_i = k_i q0_i)``, in which the motor torque
is affine.

Three modes (:attr:`SpringSettings.mode`):

- ``off`` (default, no key given): the rigid arm;
- ``fixed``: ``stiffness = [k1, k2]`` (>= 0) and ``rest = [q01, q02]``;
- ``codesign``: ``stiffness_max = [k1max, k2max]`` (>= 0; 0 keeps joint
  ``i`` rigid) and ``rest_range = [[lo1, hi1], [lo2, hi2]]`` (``lo < hi``,
  default ``[-pi, pi]`` each): ``k`` and ``q0`` become decision variables of
  the efficiency NLP with ``0 <= k <= k_max`` and ``lo k <= k q0 <= hi k``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _validate as v
from ..errors import InputError

__all__ = ["SpringSettings", "SPRING_MODES", "rest_angles"]

SPRING_MODES: tuple[str, ...] = ("off", "fixed", "codesign")
_DEFAULT_RANGE = ((-math.pi, math.pi), (-math.pi, math.pi))


#: largest stiffness [N m/rad] and largest magnitude of a rest angle [rad]
STIFFNESS_MAX, ANGLE_MAX = 1e6, 1e3


def _pair(name: str, value: Any) -> tuple[float, float]:
    a, b = v.pair(name, value, broadcast=True)
    return (v.nonnegative(f"{name}[0]", a, STIFFNESS_MAX),
            v.nonnegative(f"{name}[1]", b, STIFFNESS_MAX))


def _ranges(value: Any) -> tuple[tuple[float, float], tuple[float, float]]:
    name = "springs.rest_range"
    if (isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray))
            or len(value) != 2):
        raise InputError(f"{name} must be [[lo1, hi1], [lo2, hi2]] [rad], got {value!r}")
    out = []
    for i, r in enumerate(value):
        if isinstance(r, (Sequence, np.ndarray)) and len(r) == 0:
            raise InputError(f"{name}[{i}] is empty; give [lo, hi] with lo < hi [rad]")
        lo, hi = v.vector(f"{name}[{i}]", r, 2, -ANGLE_MAX, ANGLE_MAX)
        if not lo < hi:
            raise InputError(f"{name}[{i}] = [{lo}, {hi}] is empty or inverted; "
                             "need lo < hi [rad]")
        out.append((lo, hi))
    return out[0], out[1]


@dataclass(frozen=True)
class SpringSettings:
    """Parallel joint springs (see the module docstring for the modes).

    Parameters
    ----------
    stiffness : pair of float, optional
        Fixed stiffness ``k_i`` [N m/rad], >= 0.
    rest : pair of float, optional
        Fixed rest angle ``q0_i`` [rad] (default ``(0, 0)``).
    stiffness_max : pair of float, optional
        Upper bound of the co-designed stiffness [N m/rad], >= 0.
    rest_range : pair of [lo, hi], optional
        Bounds of the co-designed rest angle [rad], ``lo < hi``.

    Raises
    ------
    InputError
        Negative stiffness, an empty or inverted ``rest_range``, or fixed and
        co-design keys mixed.
    """

    stiffness: tuple[float, float] | None = None
    rest: tuple[float, float] | None = None
    stiffness_max: tuple[float, float] | None = None
    rest_range: tuple[tuple[float, float], tuple[float, float]] | None = None

    def __post_init__(self) -> None:
        fixed = self.stiffness is not None or self.rest is not None
        design = self.stiffness_max is not None or self.rest_range is not None
        if fixed and design:
            raise InputError("springs: give either stiffness/rest (a fixed spring) or "
                             "stiffness_max/rest_range (co-design), not both")
        if self.rest is not None and self.stiffness is None:
            raise InputError("springs.rest needs springs.stiffness")
        if self.rest_range is not None and self.stiffness_max is None:
            raise InputError("springs.rest_range needs springs.stiffness_max")
        if self.stiffness is not None:
            object.__setattr__(self, "stiffness", _pair("springs.stiffness", self.stiffness))
            rest = ((0.0, 0.0) if self.rest is None
                    else v.vector("springs.rest", self.rest, 2, -ANGLE_MAX, ANGLE_MAX))
            object.__setattr__(self, "rest", tuple(rest))
        if self.stiffness_max is not None:
            object.__setattr__(self, "stiffness_max",
                               _pair("springs.stiffness_max", self.stiffness_max))
            rr = _DEFAULT_RANGE if self.rest_range is None else _ranges(self.rest_range)
            object.__setattr__(self, "rest_range", rr)

    @property
    def mode(self) -> str:
        """``"off"``, ``"fixed"`` or ``"codesign"``."""
        if self.stiffness is not None:
            return "fixed"
        if self.stiffness_max is not None:
            return "codesign"
        return "off"

    @property
    def enabled(self) -> bool:
        """True unless :attr:`mode` is ``"off"``."""
        return self.mode != "off"

    def fixed_vector(self) -> NDArray[np.float64]:
        """``(k1, k2, k1 q01, k2 q02)`` of a fixed spring, zeros otherwise."""
        if self.stiffness is None or self.rest is None:
            return np.zeros(4)
        k, q0 = np.asarray(self.stiffness), np.asarray(self.rest)
        return np.concatenate([k, k * q0])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the given keys (round-trips through the config)."""
        out: dict[str, Any] = {}
        for name in ("stiffness", "rest", "stiffness_max"):
            x = getattr(self, name)
            if x is not None:
                out[name] = list(x)
        if self.rest_range is not None:
            out["rest_range"] = [list(r) for r in self.rest_range]
        return out


def rest_angles(spring: ArrayLike) -> NDArray[np.float64]:
    """``q0_i = kq_i / k_i`` [rad] (NaN where ``k_i = 0``: no spring, no rest angle)."""
    sp = np.asarray(spring, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(sp[0:2] > 0, sp[2:4] / np.where(sp[0:2] > 0, sp[0:2], 1.0), np.nan)
