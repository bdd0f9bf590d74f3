"""Settings of the efficiency NLP: the ``[solve]`` table of a config.

Notation
--------
``T`` period [s]; ``z`` free Fourier coefficients [rad]; ``phi12_avg`` the
cycle-averaged inter-link power [W]; ``gamma`` the weight of the averaged
second-law inequality ``phi12_avg (E1_avg - gamma E2_avg) <= 0`` [-];
``tau_max_i`` torque limits [N m] and ``speed_max_i`` joint-speed limits
[rad/s], enforced at the quadrature nodes; ``eta = W_out / E_in`` [-].

This module imports nothing from :mod:`ecd_opt.config.core` so that the config
can hold a :class:`SolveSettings` table.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .. import _validate as v
from ..errors import InputError

__all__ = ["SolveSettings"]


def _limits(name: str, value: Any) -> tuple[float, float] | None:
    if value is None:
        return None
    return v.pair(name, value, broadcast=True, above=0.0)


@dataclass(frozen=True)
class SolveSettings:
    """``[solve]``: bounds, constraints, multi-start and verification of the NLP.

    Parameters
    ----------
    T_min, T_max : float
        Bounds of the period [s], ``0 < T_min < T_max``.
    z_max : float
        Bound of every free coefficient, ``|z_j| <= z_max`` [rad], > 0.
    starts : int
        Multi-start count (1 to 1000); the ``T`` starts are spread
        geometrically over ``[T_min, T_max]``.
    seed : int
        Seed of the random ``z`` starts (>= 0).
    phi_min : float
        ECD class bound ``phi12_avg >= phi_min`` [W], >= 0.
    gamma : float or None
        Second-law weight [-], > 0; ``None`` (key absent) means the computed
        ``gamma_21``.
    tau_max, speed_max : pair of float or None
        Torque limits [N m] and joint-speed limits [rad/s] per joint, > 0
        (a scalar applies to both); ``None`` (absent) means no limit.
    fine_factor : int
        Fine verification grid has ``fine_factor * N`` nodes (2 to 256).
    eta_rtol : float
        Largest accepted relative difference of node and fine-grid ``eta``
        (and of fine-grid limit overshoot), in ``(0, 1)``.
    max_refinements : int
        How often the nodes may be doubled and the NLP re-solved when the
        fine-grid check fails (0 to 4).
    max_iter : int
        Ipopt iteration limit per start (1 to 100000).
    tol : float
        Ipopt convergence tolerance, in ``(0, 1e-2]``.
    """

    T_min: float = 0.5
    T_max: float = 10.0
    z_max: float = 1.5
    starts: int = 8
    seed: int = 0
    phi_min: float = 0.0
    gamma: float | None = None
    tau_max: tuple[float, float] | None = None
    speed_max: tuple[float, float] | None = None
    fine_factor: int = 16
    eta_rtol: float = 1e-3
    max_refinements: int = 2
    max_iter: int = 500
    tol: float = 1e-8

    def __post_init__(self) -> None:
        t_min, t_max = v.pair("solve", (self.T_min, self.T_max), above=0.0, increasing=True,
                              ends=("T_min", "T_max"))
        object.__setattr__(self, "T_min", t_min)
        object.__setattr__(self, "T_max", t_max)
        object.__setattr__(self, "z_max", v.positive("solve.z_max", self.z_max))
        object.__setattr__(self, "starts", v.integer("solve.starts", self.starts, 1, 1000))
        object.__setattr__(self, "seed", v.integer("solve.seed", self.seed, 0))
        object.__setattr__(self, "phi_min", v.nonnegative("solve.phi_min", self.phi_min))
        if self.gamma is not None:
            object.__setattr__(self, "gamma", v.positive("solve.gamma", self.gamma))
        object.__setattr__(self, "tau_max", _limits("solve.tau_max", self.tau_max))
        object.__setattr__(self, "speed_max", _limits("solve.speed_max", self.speed_max))
        object.__setattr__(self, "fine_factor",
                           v.integer("solve.fine_factor", self.fine_factor, 2, 256))
        object.__setattr__(self, "eta_rtol", v.in_open("solve.eta_rtol", self.eta_rtol, 0.0, 1.0))
        object.__setattr__(self, "max_refinements",
                           v.integer("solve.max_refinements", self.max_refinements, 0, 4))
        object.__setattr__(self, "max_iter", v.integer("solve.max_iter", self.max_iter, 1, 100000))
        tol = v.positive("solve.tol", self.tol)
        if tol > 1e-2:
            raise InputError(f"solve.tol must be in (0, 0.01], got {tol!r}")
        object.__setattr__(self, "tol", tol)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict; unset optional keys (``gamma``, limits) are left out."""
        out: dict[str, Any] = {}
        for name in self.__dataclass_fields__:
            x = getattr(self, name)
            if x is not None:
                out[name] = list(x) if isinstance(x, tuple) else x
        return out
