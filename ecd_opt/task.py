"""The task: move the end effector A -> B -> A against a constant force.

Notation
--------
``A``, ``B``: end-effector points [m] relative to the shoulder (y up);
``force``: the constant external force ``F_ext = (Fx, Fy)`` [N] at the end
effector (default ``(0, -5)``, pushing down); ``elbow = +1`` selects the
branch with ``q2 > 0``, ``-1`` the one with ``q2 < 0``; ``tb_fraction`` is
``t_b / T``, the share of the period spent going from A to B.

Useful work per cycle [J]: ``W_out = -F_ext . (p_B - p_A)``, the work done
against the force while moving from A to B.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _validate as v
from ._repr import RoundedRepr
from .errors import InputError
from .params import ArmParams, ChainParams, two_link_arm

__all__ = ["Task", "inverse_kinematics", "forward_kinematics"]

#: relative margin from the workspace boundary and the inner singular radius
_SINGULAR_MARGIN = 1e-6
#: largest magnitude of each force component [N]
FORCE_MAX = 1e6


def forward_kinematics(q: ArrayLike, arm: ArmParams) -> NDArray[np.float64]:
    """End-effector position [m] of joint angles ``q`` (last axis 2)."""
    q = np.asarray(q, dtype=float)
    q1, q2 = q[..., 0], q[..., 1]
    x = arm.l1 * np.cos(q1) + arm.l2 * np.cos(q1 + q2)
    y = arm.l1 * np.sin(q1) + arm.l2 * np.sin(q1 + q2)
    return np.stack([x, y], axis=-1)


def inverse_kinematics(
    point: ArrayLike, arm: ArmParams, elbow: int = 1, *, name: str = "point"
) -> NDArray[np.float64]:
    """Joint angles ``(q1, q2)`` [rad] that put the end effector at ``point``.

    Parameters
    ----------
    point : array_like, shape (2,)
        Target ``(x, y)`` [m].
    arm : ArmParams
        Link lengths come from here.
    elbow : {+1, -1}
        ``+1`` for ``q2 > 0``, ``-1`` for ``q2 < 0``.
    name : str
        Field name used in error messages (``"task.A"``...).

    Raises
    ------
    InputError
        When the point is outside the annulus ``|l1 - l2| < r < l1 + l2``
        or on (within a relative ``1e-6`` of) its boundary, where the arm is
        singular.
    """
    x, y = v.vector(name, point, 2)
    if elbow not in (1, -1):
        raise InputError(f"task.elbow must be +1 or -1, got {elbow!r}")
    l1, l2 = arm.l1, arm.l2
    r = float(np.hypot(x, y))
    r_in, r_out = abs(l1 - l2), l1 + l2
    margin = _SINGULAR_MARGIN * r_out
    if r > r_out - margin:
        raise InputError(
            f"{name} = ({x}, {y}) is at distance {r:.6g} m from the shoulder: "
            f"unreachable or singular, must be in ({r_in:.6g}, {r_out:.6g}) m"
        )
    if r < r_in + margin:
        raise InputError(
            f"{name} = ({x}, {y}) is at distance {r:.6g} m from the shoulder: inside or on "
            f"the inner singular radius, must be in ({r_in:.6g}, {r_out:.6g}) m"
        )
    c2 = (r**2 - l1**2 - l2**2) / (2 * l1 * l2)
    q2 = elbow * float(np.arccos(np.clip(c2, -1.0, 1.0)))
    q1 = float(np.arctan2(y, x) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2)))
    q1 = (q1 + np.pi) % (2 * np.pi) - np.pi  # wrap into [-pi, pi)
    return np.array([q1, q2])


@dataclass(frozen=True, repr=False)
class Task(RoundedRepr):
    """A cyclic point-to-point task A -> B -> A against a constant force.

    Parameters
    ----------
    A, B : tuple of float
        End-effector points [m]; must differ and be reachable.
    force : tuple of float
        ``F_ext = (Fx, Fy)`` [N], constant, at the end effector; each
        component in ``[-1e6, 1e6]``.
    elbow : {+1, -1}
        Inverse-kinematics branch (``+1``: ``q2 > 0``).
    tb_fraction : float
        ``t_b / T`` in ``(0, 1)``, time of arrival at B as a share of ``T``.
    """

    A: tuple[float, float] = (1.0, -0.8)
    B: tuple[float, float] = (1.0, 0.4)
    force: tuple[float, float] = (0.0, -5.0)
    elbow: int = 1
    tb_fraction: float = 0.5

    def __post_init__(self) -> None:
        A = v.vector("task.A", self.A, 2)
        B = v.vector("task.B", self.B, 2)
        if np.hypot(A[0] - B[0], A[1] - B[1]) < 1e-12:
            raise InputError(f"task.A and task.B must differ, both are {A}")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "force", v.vector("task.force", self.force, 2,
                                                         -FORCE_MAX, FORCE_MAX))
        if not v.is_number(self.elbow) or self.elbow not in (1, -1):
            raise InputError(f"task.elbow must be +1 or -1, got {self.elbow!r}")
        object.__setattr__(self, "elbow", int(self.elbow))
        object.__setattr__(
            self, "tb_fraction", v.in_open("task.tb_fraction", self.tb_fraction, 0.0, 1.0)
        )

    def joint_endpoints(self, arm: ArmParams | ChainParams
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(qA, qB)`` [rad] by inverse kinematics on the chosen elbow branch."""
        arm = two_link_arm(arm, "the task's inverse kinematics")
        qA = inverse_kinematics(self.A, arm, self.elbow, name="task.A")
        qB = inverse_kinematics(self.B, arm, self.elbow, name="task.B")
        # take the shoulder angle of B nearest to A's: no needless full turn
        qB[0] = qA[0] + (qB[0] - qA[0] + np.pi) % (2 * np.pi) - np.pi
        return qA, qB

    @property
    def W_out(self) -> float:
        """Useful work per cycle [J]: ``-F_ext . (B - A)``."""
        return -float(np.dot(self.force, np.subtract(self.B, self.A)))
