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
:func:`start_postures`: for each point the posture ``(a, s_2 b, .., s_n b)``
(link 1 at ``a``, every joint after it bent by the same ``b > 0`` on its side
``s_i`` of ``task.elbow``) that reaches it, found by least squares; when no such
posture reaches the point, any posture on the joints' sides that does.

``[solve] keep_elbow`` keeps joint ``i >= 2`` on its side over the whole
cycle: ``s_i q_i >= elbow_margin`` (:func:`elbow_bounds`); free postures are
bounded by it too.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from ..config.core import Config
from ..config.solve import SolveSettings
from ..errors import InputError
from ..params import ChainParams
from ..task import chain_tip

__all__ = ["free_postures", "start_postures", "endpoints", "elbow_bounds", "TIP_TOL"]

#: largest tip miss [m] of a start posture
TIP_TOL = 1e-10
#: distance [rad] of a least-squares start inside its bounds
_INSIDE = 1e-6


def free_postures(config: Config) -> bool:
    """Whether ``config``'s postures at A and B are NLP unknowns: a chain of 3 or more
    links whose task gives neither ``qA``/``qB`` nor ``phi_A``/``phi_B``."""
    task = config.task
    return config.n_links > 2 and task.qA is None and task.phi_A is None


def elbow_bounds(config: Config) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bounds [rad] of ``q1 .. qn`` that ``solve.keep_elbow`` imposes at every time.

    Joint ``i = 2 .. n`` with side ``s_i`` (:meth:`ecd_opt.task.Task.elbow_signs`) gets
    ``s_i q_i >= solve.elbow_margin``; ``-inf``/``inf`` where nothing is imposed (every
    joint when ``keep_elbow`` is false). For the two-link arm: ``elbow * q2 >= margin``.
    """
    st = config.solve
    n = config.n_links
    lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
    if st.keep_elbow:
        for i, side in enumerate(config.task.elbow_signs(n), start=1):
            if side > 0:
                lo[i] = st.elbow_margin
            else:
                hi[i] = -st.elbow_margin
    return lo, hi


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
    signs = np.array(config.task.elbow_signs(lengths.size), float)
    out = []
    for name, point in (("A", config.task.A), ("B", config.task.B)):
        q = _reach(np.asarray(point, float), lengths, signs, config.solve)
        if q is None:
            on = (f" with its joints 2..{lengths.size} on the sides task.elbow = "
                  f"{list(config.task.elbow_signs(lengths.size))}" if np.any(signs != signs[0])
                  or config.solve.keep_elbow else "")
            raise InputError(f"task.{name} = {tuple(point)} is out of reach of the chain (links "
                             f"{', '.join(f'{x:g}' for x in lengths)} m){on}: no posture "
                             "reaches it")
        out.append(q)
    qA, qB = out
    qB[0] = qA[0] + (qB[0] - qA[0] + np.pi) % (2 * np.pi) - np.pi
    return qA, qB


def _reach(P: NDArray[np.float64], lengths: NDArray[np.float64], signs: NDArray[np.float64],
           st: SolveSettings) -> NDArray[np.float64] | None:
    """A posture that puts the tip at ``P`` (see the module notes), or ``None``."""
    side = signs[0]
    rel = signs * side  # 1 for a joint bent like joint 2, -1 for the other side
    # on the branch: each joint's side kept (from keep_elbow's margin) up to a half turn
    branch = bool(st.keep_elbow or np.any(rel < 0))
    margin = st.elbow_margin if st.keep_elbow else 0.0

    def posture(u: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.r_[u[0], rel * u[1]]

    def miss(u: NDArray[np.float64]) -> NDArray[np.float64]:
        return chain_tip(posture(u), lengths) - P

    a0 = float(np.arctan2(P[1], P[0]))
    b_lo, b_hi = (margin, np.pi) if side > 0 else (-np.pi, -margin)
    best = None
    for b0 in (0.3, 0.8, 1.5):
        if branch:
            b = side * min(max(b0, margin + _INSIDE), np.pi - _INSIDE)
            sol = least_squares(miss, np.array([a0 - b, b]), bounds=([-np.inf, b_lo],
                                [np.inf, b_hi]), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        else:
            sol = least_squares(miss, np.array([a0 - side * b0, side * b0]), xtol=1e-15,
                                ftol=1e-15, gtol=1e-15)
        if best is None or sol.cost < best.cost:
            best = sol
    assert best is not None
    if np.max(np.abs(miss(best.x))) <= TIP_TOL:
        return posture(best.x)
    if not branch:
        return None
    # any posture on the sides: every joint free within its side
    lo = np.r_[-np.inf, np.where(signs > 0, margin, -np.pi)]
    hi = np.r_[np.inf, np.where(signs > 0, np.pi, -margin)]
    q0 = np.clip(posture(best.x), lo + _INSIDE, hi - _INSIDE)
    sol = least_squares(lambda q: chain_tip(q, lengths) - P, q0, bounds=(lo, hi), xtol=1e-15,
                        ftol=1e-15, gtol=1e-15)
    if np.max(np.abs(chain_tip(sol.x, lengths) - P)) > TIP_TOL:
        return None
    return np.asarray(sol.x, float)


def endpoints(config: Config) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The postures at A and B: the task's, or the start of free ones (:func:`start_postures`)."""
    if free_postures(config):
        return start_postures(config)
    return config.task.joint_endpoints(config.arm)
