"""The postures at A and B of an efficiency solve: given, or free (NLP unknowns).

Notation
--------
``qA``, ``qB`` [rad] the joint angles (relative, ``n`` each) at the task points ``A``,
``B`` [m]; ``tip(q)`` the tip position of the chain (:func:`ecd_opt.task.chain_tip`).

A chain of more than two links reaches a point with many postures. When the task
fixes them (``[task] qA``, ``qB``, or the tip orientations ``phi_A``, ``phi_B``)
they are data; when it gives neither, they are *free*: unknowns of the efficiency
NLP with the rows ``tip(qA) = A``, ``tip(qB) = B`` (the boundary map of the
Fourier coefficients stays linear in them). The solve then starts from
:func:`start_postures`: for each point the posture ``(a, b, .., b)`` (link 1 at
``a``, every joint after it bent by the same ``b``, on the task's elbow side)
that reaches it, found by least squares.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from ..config.core import Config
from ..errors import InputError
from ..params import ChainParams
from ..task import chain_tip

__all__ = ["free_postures", "start_postures", "endpoints", "TIP_TOL"]

#: largest tip miss [m] of a start posture
TIP_TOL = 1e-10


def free_postures(config: Config) -> bool:
    """Whether ``config``'s postures at A and B are NLP unknowns: a chain of 3 or more
    links whose task gives neither ``qA``/``qB`` nor ``phi_A``/``phi_B``."""
    task = config.task
    return config.n_links > 2 and task.qA is None and task.phi_A is None


def start_postures(config: Config) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Postures ``(qA, qB)`` [rad] that reach ``A`` and ``B`` (see the module notes).

    Raises
    ------
    InputError
        When ``A`` or ``B`` is out of the chain's reach (no posture found).
    """
    arm = config.arm
    if not isinstance(arm, ChainParams):
        raise InputError("start_postures: the postures of a chain of 3 or more links")
    lengths = np.array([link.l for link in arm.links], float)
    n = lengths.size
    side = float(config.task.elbow)
    out = []
    for name, point in (("A", config.task.A), ("B", config.task.B)):
        P = np.asarray(point, float)

        def posture(u: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.r_[u[0], np.full(n - 1, u[1])]

        def miss(u: NDArray[np.float64], P: NDArray[np.float64] = P) -> NDArray[np.float64]:
            return chain_tip(posture(u), lengths) - P

        a0 = float(np.arctan2(P[1], P[0]))
        best = None
        for b0 in (0.3, 0.8, 1.5):
            sol = least_squares(miss, np.array([a0 - side * b0, side * b0]), xtol=1e-15,
                                ftol=1e-15, gtol=1e-15)
            if best is None or sol.cost < best.cost:
                best = sol
        assert best is not None
        if np.max(np.abs(miss(best.x))) > TIP_TOL:
            raise InputError(f"task.{name} = {tuple(P)} is out of reach of the chain (links "
                             f"{', '.join(f'{x:g}' for x in lengths)} m): no posture reaches it")
        out.append(posture(best.x))
    qA, qB = out
    qB[0] = qA[0] + (qB[0] - qA[0] + np.pi) % (2 * np.pi) - np.pi
    return qA, qB


def endpoints(config: Config) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The postures at A and B: the task's, or the start of free ones (:func:`start_postures`)."""
    if free_postures(config):
        return start_postures(config)
    return config.task.joint_endpoints(config.arm)
