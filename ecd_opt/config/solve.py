"""Settings of the efficiency NLP: the ``[solve]`` table of a config.

Notation
--------
``T`` period [s]; ``z`` free Fourier coefficients [rad]; ``phi12_avg`` the
cycle-averaged inter-link power [W]; ``gamma`` the weight of the averaged
second-law inequality ``phi12_avg (E1_avg - gamma E2_avg) <= 0`` [-];
``tau_max_i`` torque limits [N m] and ``speed_max_i`` joint-speed limits
[rad/s], enforced at the quadrature nodes; ``q_min_i``, ``q_max_i`` joint
position limits [rad], enforced at the nodes; ``eta = W_out / E_in`` [-].

The global phase (``screen``) searches the box ``|z_j| <= screen_z`` (by
default the whole box of the NLP, ``screen_z = z_max``),
``T_min <= T <= T_max`` with the cheap node-level ``eta`` before any Ipopt
start (:mod:`ecd_opt.efficiency.screen`).

This module imports nothing from :mod:`ecd_opt.config.core` so that the config
can hold a :class:`SolveSettings` table.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _validate as v
from .._repr import RoundedRepr
from ..errors import InputError

__all__ = ["SolveSettings", "SCREENS", "FREE"]

#: global phases before Ipopt: differential evolution, random screening, none
SCREENS: tuple[str, ...] = ("de", "random", "none")


def _positions(name: str, value: Any) -> tuple[float, ...] | None:
    return None if value is None else v.per_joint(name, value)

#: the ``phi_min`` entry of an interface left unconstrained (chains of 3 links or more)
FREE = "free"


def _class_entry(name: str, value: Any) -> float | str:
    if isinstance(value, str):
        if value == FREE:
            return FREE
        raise InputError(f'{name} must be a number in [0, {LIMIT_MAX:g}] or "{FREE}", '
                         f"got {value!r}")
    return v.nonnegative(name, value, LIMIT_MAX)


def _class_bounds(value: Any) -> float | str | tuple[float | str, ...]:
    """``solve.phi_min`` validated: a number, ``"free"`` or a list of them (one per interface)."""
    if isinstance(value, (list, tuple)):
        if not 1 <= len(value) <= 5:
            raise InputError("solve.phi_min must be a number, \"free\" or a list of 1 to 5 "
                             f"entries (one per interface), got {len(value)} entries")
        return tuple(_class_entry(f"solve.phi_min[{i}]", x) for i, x in enumerate(value))
    return _class_entry("solve.phi_min", value)


def _class_bounds_for(value: float | str | tuple[float | str, ...], n: int
                      ) -> float | str | tuple[float | str, ...]:
    """``phi_min`` for ``n`` links: a number for two links (the two-link form), else as given,
    a list checked to have ``n - 1`` entries."""
    if isinstance(value, tuple) and len(value) != n - 1:
        raise InputError(f"solve.phi_min must have one entry per interface, n - 1 = {n - 1} "
                         f"for {n} links, got {len(value)}; or give one number for all")
    if n == 2:
        x = value[0] if isinstance(value, tuple) else value
        if x == FREE:
            raise InputError('solve.phi_min = "free" needs a chain of 3 to 6 links (the two-link '
                             "arm has one interface: solve without ECD to leave it free); "
                             f"allowed: a number in [0, {LIMIT_MAX:g}]")
        return float(x)
    return value


#: largest torque [N m] / speed [rad/s] limit, class bound [W] and gamma [-] accepted
LIMIT_MAX = 1e9


def _limits(name: str, value: Any) -> tuple[float, ...] | None:
    if value is None:
        return None
    out = v.per_joint(name, value, 0.0, LIMIT_MAX)
    for i, x in enumerate(out):
        if not x > 0.0:
            raise InputError(f"{name}[{i}] must be > 0 (allowed range (0, inf)), got {x!r}")
    return out


@dataclass(frozen=True, repr=False)
class SolveSettings(RoundedRepr):
    """``[solve]``: bounds, constraints, multi-start and verification of the NLP.

    Parameters
    ----------
    T_min, T_max : float
        Bounds of the period [s], ``1e-3 <= T_min < T_max <= 1e4``.
    z_max : float
        Bound of every free coefficient, ``|z_j| <= z_max`` [rad], in
        ``(0, 1e3]``.
    starts : int
        Local starts (near the straight line between ``A`` and ``B``; 1 to
        1000), next to the screen's candidates; the ``T`` starts are spread
        geometrically over ``[T_min, T_max]``.
    seed : int
        Seed of the random ``z`` starts (>= 0).
    phi_min : float, "free" or sequence of them
        ECD class bound ``phi12_avg >= phi_min`` [W], in ``[0, 1e9]``. A chain of ``n``
        links has ``n - 1`` interfaces and one row ``phi_{i,i+1}_avg >= phi_min_i``
        each: one number for all of them, or a list of ``n - 1`` entries, each a
        number in ``[0, 1e9]`` or ``"free"`` (that interface unconstrained; a chain
        only). See :meth:`interface_bounds`.
    gamma : float or None
        Second-law weight [-], in ``(0, 1e9]``; ``None`` (key absent) means
        the computed ``gamma_21``.
    tau_max, speed_max : pair of float or None
        Torque limits [N m] and joint-speed limits [rad/s] per joint, in
        ``(0, 1e9]`` (a scalar applies to both); ``None`` (absent) means no
        limit.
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
    screen : {"de", "random", "none"}
        Global phase before Ipopt: ``de`` differential evolution on the
        node-level ``eta`` (default), ``random`` uniform random candidates
        ranked by it, ``none`` only the local starts.
    screen_budget : int
        Evaluations of the node-level ``eta`` the screen may spend (100 to
        10,000,000).
    screen_z : float or None
        Half width of the screened box of every free coefficient [rad],
        ``0 < screen_z <= z_max``; ``None`` (default): ``z_max``, the whole
        box of the NLP. See :attr:`screen_half_width`.
    polish : int
        Best screened candidates that are far apart, sent to Ipopt next to
        the local starts (0 to 100).
    workers : int or None
        Worker processes of the Ipopt starts (1 to 256; 1 = serial in this
        process; ``None`` = the number of CPUs).
    q_min, q_max : pair of float or None
        Joint-position limits [rad] per joint (``None``: none), enforced at
        the nodes and verified on the fine grid; ``q_min < q_max``.
    keep_elbow : bool
        Keep ``q2`` on the task's elbow branch over the whole cycle
        (``elbow * q2 >= elbow_margin``); a chain keeps every joint ``i >= 2`` on its
        side ``s_i`` of ``task.elbow`` (``s_i q_i >= elbow_margin``).
    elbow_margin : float
        Margin of ``keep_elbow`` [rad], in ``[0, 1]``.
    """

    T_min: float = 0.5
    T_max: float = 10.0
    z_max: float = 1.5
    starts: int = 4
    seed: int = 0
    phi_min: float | str | tuple[float | str, ...] = 0.0
    gamma: float | None = None
    tau_max: tuple[float, ...] | None = None
    speed_max: tuple[float, ...] | None = None
    fine_factor: int = 16
    eta_rtol: float = 1e-3
    max_refinements: int = 2
    max_iter: int = 500
    tol: float = 1e-8
    screen: str = "de"
    screen_budget: int = 6000
    screen_z: float | None = None
    polish: int = 4
    workers: int | None = 1
    q_min: tuple[float, ...] | None = None
    q_max: tuple[float, ...] | None = None
    keep_elbow: bool = False
    elbow_margin: float = 0.05

    def __post_init__(self) -> None:
        t_min, t_max = v.pair("solve", (self.T_min, self.T_max), above=0.0, increasing=True,
                              ends=("T_min", "T_max"),
                              within=(v.PERIOD_MIN, v.PERIOD_MAX))
        object.__setattr__(self, "T_min", t_min)
        object.__setattr__(self, "T_max", t_max)
        object.__setattr__(self, "z_max", v.positive("solve.z_max", self.z_max,
                                                                  v.COEFFICIENT_MAX))
        object.__setattr__(self, "starts", v.integer("solve.starts", self.starts, 1, 1000))
        object.__setattr__(self, "seed", v.integer("solve.seed", self.seed, 0))
        object.__setattr__(self, "phi_min", _class_bounds(self.phi_min))
        if self.gamma is not None:
            object.__setattr__(self, "gamma", v.positive("solve.gamma", self.gamma, LIMIT_MAX))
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
        if self.screen not in SCREENS:
            raise InputError(f"solve.screen must be one of {', '.join(SCREENS)}, "
                             f"got {self.screen!r}")
        object.__setattr__(self, "screen_budget",
                           v.integer("solve.screen_budget", self.screen_budget, 100, 10**7))
        if self.screen_z is not None:
            sz = v.positive("solve.screen_z", self.screen_z)
            if sz > self.z_max:
                raise InputError(f"solve.screen_z must be in (0, z_max = {self.z_max}], "
                                 f"got {sz}")
            object.__setattr__(self, "screen_z", sz)
        object.__setattr__(self, "polish", v.integer("solve.polish", self.polish, 0, 100))
        if self.workers is not None:
            object.__setattr__(self, "workers",
                               v.integer("solve.workers", self.workers, 1, 256))
        q_lo = _positions("solve.q_min", self.q_min)
        q_hi = _positions("solve.q_max", self.q_max)
        if q_lo is not None and q_hi is not None:
            n = max(len(q_lo), len(q_hi))
            q_lo = v.fit_joints("solve.q_min", q_lo, n, f"solve.q_max has {n}")
            q_hi = v.fit_joints("solve.q_max", q_hi, n, f"solve.q_min has {n}")
            for i in range(n):
                if not q_hi[i] > q_lo[i]:
                    raise InputError(f"solve.q_max[{i}] must be > solve.q_min[{i}] = "
                                     f"{q_lo[i]}, got {q_hi[i]}")
        object.__setattr__(self, "q_min", q_lo)
        object.__setattr__(self, "q_max", q_hi)
        if not isinstance(self.keep_elbow, bool):
            raise InputError(f"solve.keep_elbow must be true or false, got {self.keep_elbow!r}")
        object.__setattr__(self, "elbow_margin",
                           v.in_closed("solve.elbow_margin", self.elbow_margin, 0.0, 1.0))

    def for_joints(self, n: int) -> SolveSettings:
        """These settings with the per-joint limits for ``n`` joints (one value for all joints,
        or one per joint)."""
        names = ("tau_max", "speed_max", "q_min", "q_max")
        phi = _class_bounds_for(self.phi_min, n)
        if phi != self.phi_min:
            return dataclasses.replace(self, phi_min=phi).for_joints(n)
        if all(getattr(self, k) is None or len(getattr(self, k)) == n for k in names):
            return self
        fitted: dict[str, Any] = {k: None if getattr(self, k) is None else
                                  v.fit_joints(f"solve.{k}", getattr(self, k), n)
                                  for k in names}
        return dataclasses.replace(self, **fitted)

    def interface_bounds(self, n_links: int) -> NDArray[np.float64]:
        """Lower bounds [W] of the ``n_links - 1`` interface averages (``-inf``: ``"free"``)."""
        phi = _class_bounds_for(self.phi_min, n_links)
        entries = phi if isinstance(phi, tuple) else (phi,) * (n_links - 1)
        return np.array([-np.inf if x == FREE else float(x) for x in entries])

    @property
    def screen_half_width(self) -> float:
        """Half width of the screened box [rad]: ``screen_z``, or ``z_max`` when unset."""
        return self.z_max if self.screen_z is None else self.screen_z

    @property
    def n_workers(self) -> int:
        """Worker processes actually used (``workers``, or the CPU count when ``None``)."""
        return self.workers if self.workers is not None else max(os.cpu_count() or 1, 1)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict; unset optional keys (``gamma``, limits) are left out."""
        out: dict[str, Any] = {}
        for name in self.__dataclass_fields__:
            x = getattr(self, name)
            if x is not None:
                out[name] = list(x) if isinstance(x, tuple) else x
        return out
