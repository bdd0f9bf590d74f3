"""Physical parameters of the two-link planar arm.

Notation
--------
``m1, m2`` link masses [kg]; ``I1, I2`` link inertias about their centres of
mass [kg m^2]; ``l1, l2`` link lengths [m]; ``lc1, lc2`` distances from each
joint to its link's centre of mass [m]; ``H`` the reference level of the
potential energy [m] (``V_i`` is measured from ``H`` below the shoulder);
``g`` gravitational acceleration [m/s^2].

The parameter vector ``p`` used by every CasADi Function is
``(m1, m2, I1, I2, l1, l2, lc1, lc2, H, g)`` in that order
(:data:`PARAM_NAMES`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _validate as v
from ._repr import RoundedRepr
from .errors import InputError

__all__ = ["ArmParams", "PARAM_NAMES"]

PARAM_NAMES: tuple[str, ...] = ("m1", "m2", "I1", "I2", "l1", "l2", "lc1", "lc2", "H", "g")

#: allowed ranges ``(lo, hi]`` of the positive parameters: a gram to ten tonnes, a
#: millimetre to a hundred metres, gravity of a small moon to ten times Jupiter's;
#: wide enough for any arm, narrow enough that every energy and power stays finite
RANGES: dict[str, tuple[float, float]] = {
    "m1": (1e-3, 1e4), "m2": (1e-3, 1e4), "I1": (1e-9, 1e4), "I2": (1e-9, 1e4),
    "l1": (1e-3, 1e2), "l2": (1e-3, 1e2), "g": (1e-2, 250.0),
}
#: ``H`` may exceed its lower bound ``max(lc1, l1 + lc2)`` by at most this many ``l1 + l2``
H_SPAN = 100.0


@dataclass(frozen=True, repr=False)
class ArmParams(RoundedRepr):
    """Physical parameters of the arm; the default is the paper's arm.

    Parameters
    ----------
    m1, m2 : float
        Link masses [kg], in ``[1e-3, 1e4]``.
    I1, I2 : float
        Link moments of inertia about the centres of mass [kg m^2], in
        ``[1e-9, 1e4]``.
    l1, l2 : float
        Link lengths [m], in ``[1e-3, 100]``.
    lc1, lc2 : float or None
        Joint-to-centre-of-mass distances [m], in ``(0, l_i]``. ``None``
        gives the paper's ``0.2 l1`` and ``0.25 l2``.
    H : float or None
        Potential-energy reference level [m]. ``None`` gives ``l1 + l2``.
        Must satisfy ``H > lc1`` and ``H > l1 + lc2`` so that both link
        energies stay positive in every configuration (the paper's bound
        divides by them), and ``H <= max(lc1, l1 + lc2) + 100 (l1 + l2)``.
    g : float
        Gravitational acceleration [m/s^2], in ``[0.01, 250]``.

    Raises
    ------
    InputError
        When a value is non-finite or outside its range; the message names it.
    """

    m1: float = 1.0
    m2: float = 1.0
    I1: float = 1.0
    I2: float = 1.0
    l1: float = 0.8
    l2: float = 1.0
    lc1: float | None = None
    lc2: float | None = None
    H: float | None = None
    g: float = 9.81

    def __post_init__(self) -> None:
        for name, (lo, hi) in RANGES.items():
            object.__setattr__(self, name, v.number(f"arm.{name}", getattr(self, name), lo, hi))
        l1, l2 = self.l1, self.l2
        lc1 = 0.2 * l1 if self.lc1 is None else v.finite("arm.lc1", self.lc1)
        lc2 = 0.25 * l2 if self.lc2 is None else v.finite("arm.lc2", self.lc2)
        if not 0.0 < lc1 <= l1:
            raise InputError(f"arm.lc1 must be in (0, l1] = (0, {l1}], got {lc1!r}")
        if not 0.0 < lc2 <= l2:
            raise InputError(f"arm.lc2 must be in (0, l2] = (0, {l2}], got {lc2!r}")
        H = l1 + l2 if self.H is None else v.finite("arm.H", self.H)
        h_min = max(lc1, l1 + lc2)
        if not H > h_min:
            raise InputError(
                f"arm.H must be > max(lc1, l1 + lc2) = {h_min} so that both link "
                f"energies stay positive, got {H!r}"
            )
        if H > h_min + H_SPAN * (l1 + l2):
            raise InputError(
                f"arm.H must be in ({h_min:g}, {h_min + H_SPAN * (l1 + l2):g}] (at most "
                f"{H_SPAN:g} (l1 + l2) above max(lc1, l1 + lc2)), got {H!r}"
            )
        object.__setattr__(self, "lc1", lc1)
        object.__setattr__(self, "lc2", lc2)
        object.__setattr__(self, "H", H)

    def to_vector(self) -> NDArray[np.float64]:
        """Return ``p`` in the order of :data:`PARAM_NAMES`."""
        return np.array([float(getattr(self, n)) for n in PARAM_NAMES])

    @classmethod
    def from_vector(cls, p: Any) -> ArmParams:
        """Build from a vector in the order of :data:`PARAM_NAMES`."""
        arr = v.array("arm vector", p, (len(PARAM_NAMES),))
        return cls(**{n: float(x) for n, x in zip(PARAM_NAMES, arr)})

    def to_dict(self) -> dict[str, float]:
        """Return the parameters as a plain dict (all values resolved)."""
        return {k: float(x) for k, x in asdict(self).items()}

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names accepted by the constructor (and by the ``[arm]`` table)."""
        return tuple(f.name for f in fields(cls))
