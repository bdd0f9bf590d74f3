"""The drive's input power over one cycle and its running integral, the input energy.

Notation
--------
``P_i`` [W] the power of motor ``i``: ``tau_m,i dq_i`` for the mechanical
drive, ``tau_m,i dq_i + R_i (tau_m,i / (n_i k_i))^2`` for the electrical one
(:mod:`ecd_opt.actuator`: ``tau_m`` is the motor torque, with the rotor
inertia, friction and parallel spring). The *bus rows* are ``P_1 .. P_n``
per axis, or the one row ``P_1 + .. + P_n`` on a shared bus; ``rho`` [-] the
regeneration share (0 for the mechanical drive). The input power is::

    P_in(t) = sum over bus rows r of (1 - rho) [r(t)]^+ + rho r(t)    [W]

and ``E_in(t) = int_0^t P_in ds`` [J]; ``E_in(T)`` is the ``E_in`` the solve
reports (:meth:`ecd_opt.evaluate.Evaluator.evaluate`). The positive parts are
integrated exactly between the samples
(:func:`ecd_opt.quadrature.cycle_positive_integral_exact`, interval by
interval), the signed part ``rho r`` by the periodic trapezoid rule (as the
reported ``E_in``), so ``E_in(T)`` agrees with it to round-off, not only to
the grid's accuracy.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .fourier import FourierTrajectory
from .quadrature import cycle_positive_integral_exact

__all__ = ["InputEnergyCurve", "input_energy_curve"]


@dataclass(frozen=True)
class InputEnergyCurve:
    """The input power at the samples and its running integral.

    Attributes
    ----------
    t : ndarray (M,)
        Samples ``t_k = k T / M`` [s].
    power : ndarray (M,)
        ``P_in(t_k)`` [W].
    energy : ndarray (M + 1,)
        ``E_in(t_k)`` and, last, ``E_in(T)`` [J].
    """

    t: NDArray[np.float64]
    power: NDArray[np.float64]
    energy: NDArray[np.float64]


def input_energy_curve(state_node: ca.Function, traj: FourierTrajectory, F: ArrayLike,
                       p: ArrayLike, drive: ArrayLike, *, samples: int, electrical: bool,
                       shared_bus: bool, regen: float) -> InputEnergyCurve:
    """``P_in`` and ``E_in(t)`` of a cycle (module notes).

    Parameters
    ----------
    state_node : casadi.Function
        :attr:`ecd_opt.averages.CycleAverages.state_node` of the arm (``y = (q, q',
        q'', T)`` with derivatives in the phase, ``F``, ``p``, ``drive``).
    traj : FourierTrajectory
        The cycle.
    F, p, drive : array_like
        Task force [N], arm vector and drive vector (with the cycle's spring).
    samples : int
        ``M``.
    electrical : bool
        The electrical drive's power (else the mechanical motor power).
    shared_bus : bool
        One bus row (else one per motor).
    regen : float
        ``rho`` (used with ``electrical`` only).

    Returns
    -------
    InputEnergyCurve
    """
    T = float(traj.T)
    w = 2.0 * np.pi / T
    rho = float(regen) if electrical else 0.0
    F, p, drive = (np.asarray(x, dtype=float) for x in (F, p, drive))
    names = state_node.name_out()

    def rows(t: NDArray[Any]) -> NDArray[np.float64]:
        q, dq, ddq = traj.evaluate(t)
        y = np.vstack([q, dq / w, ddq / w**2, np.full((1, q.shape[1]), T)])
        out = dict(zip(names, (np.asarray(x, dtype=float) for x in state_node(y, F, p, drive))))
        P = out["electrical_power"] if electrical else out["motor_torque"] * out["dq"]
        return P.sum(axis=0, keepdims=True) if shared_bus else P

    M = int(samples)
    t = np.arange(M, dtype=float) * (T / M)
    R = rows(t)
    pos = cycle_positive_integral_exact(rows, T, M, intervals=True).sum(axis=0)
    signed = R.sum(axis=0)
    step = (1.0 - rho) * pos
    if rho:
        step = step + rho * (T / M) * 0.5 * (signed + np.roll(signed, -1))
    power = ((1.0 - rho) * np.maximum(R, 0.0) + rho * R).sum(axis=0)
    return InputEnergyCurve(t=t, power=power, energy=np.concatenate([[0.0], np.cumsum(step)]))
