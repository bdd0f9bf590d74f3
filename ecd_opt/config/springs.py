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
from .._repr import RoundedRepr
from ..errors import InputError

__all__ = ["SpringSettings", "SPRING_MODES", "rest_angles"]

SPRING_MODES: tuple[str, ...] = ("off", "fixed", "codesign")
_DEFAULT_RANGE = ((-math.pi, math.pi), (-math.pi, math.pi))


#: largest stiffness [N m/rad] and largest magnitude of a rest angle [rad]
STIFFNESS_MAX, ANGLE_MAX = 1e6, 1e3


def _stiffness(name: str, value: Any) -> tuple[float, ...]:
    return v.per_joint(name, value, 0.0, STIFFNESS_MAX)


def _ranges(value: Any) -> tuple[tuple[float, float], ...]:
    name = "springs.rest_range"
    if (isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray))
            or not 2 <= len(value) <= v.JOINTS_MAX):
        raise InputError(f"{name} must be [[lo1, hi1], [lo2, hi2], ...] [rad], one pair per "
                         f"joint (2 to {v.JOINTS_MAX}), got {value!r}")
    out = []
    for i, r in enumerate(value):
        if isinstance(r, (Sequence, np.ndarray)) and len(r) == 0:
            raise InputError(f"{name}[{i}] is empty; give [lo, hi] with lo < hi [rad]")
        lo, hi = v.vector(f"{name}[{i}]", r, 2, -ANGLE_MAX, ANGLE_MAX)
        if not lo < hi:
            raise InputError(f"{name}[{i}] = [{lo}, {hi}] is empty or inverted; "
                             "need lo < hi [rad]")
        out.append((lo, hi))
    return tuple(out)


@dataclass(frozen=True, repr=False)
class SpringSettings(RoundedRepr):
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

    stiffness: tuple[float, ...] | None = None
    rest: tuple[float, ...] | None = None
    stiffness_max: tuple[float, ...] | None = None
    rest_range: tuple[tuple[float, float], ...] | None = None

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
            k = _stiffness("springs.stiffness", self.stiffness)
            rest = ((0.0,) * len(k) if self.rest is None
                    else v.per_joint("springs.rest", self.rest, -ANGLE_MAX, ANGLE_MAX))
            if len(rest) != len(k):
                raise InputError(f"springs.rest must have as many entries as "
                                 f"springs.stiffness ({len(k)}), got {len(rest)}")
            object.__setattr__(self, "stiffness", k)
            object.__setattr__(self, "rest", rest)
        if self.stiffness_max is not None:
            k_max = _stiffness("springs.stiffness_max", self.stiffness_max)
            rr = ((_DEFAULT_RANGE[0],) * len(k_max) if self.rest_range is None
                  else _ranges(self.rest_range))
            if len(rr) != len(k_max) and len(set(k_max)) > 1 and len(set(rr)) > 1:
                raise InputError(f"springs.rest_range must have one pair per joint, as "
                                 f"springs.stiffness_max ({len(k_max)}), got {len(rr)}")
            object.__setattr__(self, "stiffness_max", k_max)
            object.__setattr__(self, "rest_range", rr)

    def for_joints(self, n: int) -> SpringSettings:
        """These settings for ``n`` joints (one value for all, or one per joint)."""
        fields = ("stiffness", "rest", "stiffness_max", "rest_range")
        if all(getattr(self, f) is None or len(getattr(self, f)) == n for f in fields):
            return self
        return SpringSettings(**{f: None if getattr(self, f) is None else
                                 v.fit_joints(f"springs.{f}", getattr(self, f), n)
                                 for f in fields})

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

    def fixed_vector(self, joints: int = 2) -> NDArray[np.float64]:
        """``(k1..kn, k1 q01..kn q0n)`` of a fixed spring, zeros otherwise."""
        if self.stiffness is None or self.rest is None:
            return np.zeros(2 * joints)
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
    """``q0_i = kq_i / k_i`` [rad] (NaN where ``k_i = 0``: no spring, no rest angle).

    ``spring`` is ``(k1..kn, kq1..kqn)``.
    """
    sp = np.asarray(spring, float)
    n = sp.size // 2
    k, kq = sp[:n], sp[n:2 * n]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(k > 0, kq / np.where(k > 0, k, 1.0), np.nan)
