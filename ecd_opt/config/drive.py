"""Drive (actuator) models that turn joint power into input energy.

Notation
--------
``tau_i`` joint torque [N m], ``dq_i`` joint speed [rad/s], joint power
``tau_i dq_i`` [W]. ``[x]^+ = max(x, 0)``, ``[x]^- = max(-x, 0)``.

- ``mechanical`` (default): ``E_in = oint sum_i [tau_i dq_i]^+ dt`` [J],
  motors deliver positive work and nothing is regenerated.
- ``electrical``: motor ``i`` with winding resistance ``R_i`` [ohm],
  torque constant ``k_i`` [N m/A] and gear ratio ``n_i`` draws
  ``P_i = tau_i dq_i + R_i (tau_i / (n_i k_i))^2`` [W];
  ``E_in = oint sum_i ([P_i]^+ - rho [P_i]^-) dt`` with the regeneration
  efficiency ``rho`` in ``[0, 1]``.

The drive vector used by the CasADi Functions is
``(R1, R2, k1, k2, n1, n2, rho)`` (:meth:`DriveParams.to_vector`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .. import _validate as v
from ..errors import InputError

__all__ = ["DriveParams", "DRIVE_MODELS"]

DRIVE_MODELS: tuple[str, ...] = ("mechanical", "electrical")


@dataclass(frozen=True)
class DriveParams:
    """Which input-energy model to use and its motor parameters.

    Parameters
    ----------
    model : {"mechanical", "electrical"}
        Efficiency model, see the module docstring.
    R : float or pair of float
        Winding resistance per motor [ohm], in ``[0, 1e6]`` (a scalar applies
        to both).
    k : float or pair of float
        Torque constant per motor [N m/A], in ``[1e-6, 1e3]``.
    gear : float or pair of float
        Gear ratio per joint (motor turns per joint turn), in ``[1e-3, 1e5]``.
    regen : float
        Regeneration efficiency ``rho`` in ``[0, 1]``.

    Raises
    ------
    InputError
        For an unknown model, a value out of range, or the degenerate
        electrical set-up ``R = 0`` with ``rho = 1`` (a conservative cycle
        would then cost nothing).
    """

    model: Literal["mechanical", "electrical"] = "mechanical"
    R: tuple[float, float] = (1.0, 1.0)
    k: tuple[float, float] = (0.1, 0.1)
    gear: tuple[float, float] = (50.0, 50.0)
    regen: float = 0.0

    def __post_init__(self) -> None:
        if self.model not in DRIVE_MODELS:
            raise InputError(
                f"drive.model must be one of {', '.join(DRIVE_MODELS)}, got {self.model!r}"
            )
        R = v.pair("drive.R", self.R, broadcast=True)
        k = v.pair("drive.k", self.k, broadcast=True)
        gear = v.pair("drive.gear", self.gear, broadcast=True)
        for i in range(2):
            v.nonnegative(f"drive.R[{i}]", R[i], 1e6)
            v.number(f"drive.k[{i}]", k[i], 1e-6, 1e3)
            v.number(f"drive.gear[{i}]", gear[i], 1e-3, 1e5)
        rho = v.in_closed("drive.regen", self.regen, 0.0, 1.0)
        if self.model == "electrical" and rho == 1.0 and min(R) == 0.0:
            raise InputError(
                "drive: R = 0 with regen = 1 is degenerate (a conservative cycle costs "
                "no energy); use R > 0 on both motors or regen < 1"
            )
        object.__setattr__(self, "R", R)
        object.__setattr__(self, "k", k)
        object.__setattr__(self, "gear", gear)
        object.__setattr__(self, "regen", rho)

    def to_vector(self) -> NDArray[np.float64]:
        """The drive vector ``(R1, R2, k1, k2, n1, n2, rho)``."""
        return np.array([*self.R, *self.k, *self.gear, self.regen], dtype=float)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the fields."""
        return {"model": self.model, "R": list(self.R), "k": list(self.k),
                "gear": list(self.gear), "regen": self.regen}
