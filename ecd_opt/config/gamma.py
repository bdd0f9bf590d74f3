"""``[gamma]``: settings of the gamma NLP (:mod:`ecd_opt.gamma`).

Notation
--------
``T`` period [s]; ``c`` Fourier coefficients [rad]; ``z`` the free ones.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _validate as v
from .._repr import RoundedRepr

__all__ = ["GammaSettings", "t_bounds"]


@dataclass(frozen=True, repr=False)
class GammaSettings(RoundedRepr):
    """``[gamma]``: multi-start settings of the gamma NLP.

    Parameters
    ----------
    starts : int
        Number of Ipopt starts, >= 1.
    seed : int
        Seed of the start generator, >= 0.
    T_min, T_max : float
        Period bounds [s], ``1e-3 <= T_min < T_max <= 1e4`` (defaults 0.5
        and 10).
    amplitude : float
        Starting harmonic coefficients (and task ``z``) are uniform in
        ``[-amplitude, amplitude]`` [rad], in ``(0, 1e3]``.
    coefficient_bound : float
        Box bound ``|c_k| <= coefficient_bound`` [rad] on every coefficient
        (``|z_k|`` in the task case), in ``(0, 1e3]``.
    """

    starts: int = 8
    seed: int = 0
    T_min: float = 0.5
    T_max: float = 10.0
    amplitude: float = 0.5
    coefficient_bound: float = 2 * np.pi

    def __post_init__(self) -> None:
        object.__setattr__(self, "starts", v.integer("gamma.starts", self.starts, 1, 10_000))
        object.__setattr__(self, "seed", v.integer("gamma.seed", self.seed, 0))
        lo, hi = t_bounds("gamma", (self.T_min, self.T_max))
        object.__setattr__(self, "T_min", lo)
        object.__setattr__(self, "T_max", hi)
        object.__setattr__(self, "amplitude", v.positive("gamma.amplitude", self.amplitude,
                                                                      v.COEFFICIENT_MAX))
        object.__setattr__(self, "coefficient_bound",
                           v.positive("gamma.coefficient_bound", self.coefficient_bound,
                                      v.COEFFICIENT_MAX))

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of the fields."""
        return {"starts": self.starts, "seed": self.seed, "T_min": self.T_min,
                "T_max": self.T_max, "amplitude": self.amplitude,
                "coefficient_bound": self.coefficient_bound}


def t_bounds(prefix: str, bounds: Any) -> tuple[float, float]:
    """``(T_min, T_max)`` [s] with ``0 < T_min < T_max``; messages say ``prefix.T_min``."""
    return v.pair(prefix, bounds, above=0.0, increasing=True, ends=("T_min", "T_max"),
                  within=(v.PERIOD_MIN, v.PERIOD_MAX))
