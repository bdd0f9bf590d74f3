"""The task: move the end effector A -> B -> A against a constant force.

Notation
--------
``A``, ``B``: end-effector points [m] relative to the shoulder (y up);
``force``: the constant external force ``F_ext = (Fx, Fy)`` [N] at the end
effector (default ``(0, -5)``, pushing down); ``elbow = +1`` selects the
branch with ``q2 > 0``, ``-1`` the one with ``q2 < 0``; ``tb_fraction`` is
``t_b / T``, the share of the period spent going from A to B.

A chain's ``elbow`` is one sign per joint ``2 .. n`` (``s_i = +1``: ``q_i > 0``),
a list of ``n - 1`` entries, or one sign for every joint (:meth:`Task.elbow_signs`).

A chain of ``n > 2`` links reaches a point in many postures. Its postures
at A and B come from ``qA``, ``qB`` (``n`` joint angles each [rad], checked by
forward kinematics) or, for three links, from the tip's orientation
``phi_A``, ``phi_B`` [rad] (the absolute angle ``q1 + q2 + q3`` of link 3:
the wrist ``P - l3 (cos phi, sin phi)`` is then a two-link problem on the
branch of joint 2's sign; ``q3`` follows from ``phi``). For the two-link arm
they are the inverse kinematics of ``elbow``; given postures are checked
against it.

Useful work per cycle [J]: ``W_out = -F_ext . (p_B - p_A)``, the work done
against the force while moving from A to B.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _validate as v
from ._repr import RoundedRepr
from .errors import InputError
from .params import ArmParams, ChainParams

__all__ = ["Task", "inverse_kinematics", "forward_kinematics", "chain_tip", "POSTURE_ATOL",
           "ELBOW_ALLOWED"]

#: largest distance [m], relative to the arm's reach, between a given posture's tip and its point
POSTURE_ATOL = 1e-9

#: relative margin from the workspace boundary and the inner singular radius
_SINGULAR_MARGIN = 1e-6
#: largest magnitude of each force component [N]
FORCE_MAX = 1e6
#: the allowed values of ``task.elbow`` (said by its input errors)
ELBOW_ALLOWED = ("+1 or -1 (the same sign for every joint after the first), or a list of one "
                 "sign +1 or -1 per joint 2..n")


def _is_sign(x: Any) -> bool:
    return v.is_number(x) and x in (1, -1)


def _elbow(value: Any) -> int | tuple[int, ...]:
    """``task.elbow`` checked: one sign, or a list of 1 to 5 signs (joints 2..n)."""
    if _is_sign(value):
        return int(value)
    if isinstance(value, (list, tuple, np.ndarray)) and not isinstance(value, (str, bytes)):
        if not 1 <= len(value) <= v.JOINTS_MAX - 1:
            raise InputError(f"task.elbow must be {ELBOW_ALLOWED} (1 to {v.JOINTS_MAX - 1} "
                             f"entries), got a list of {len(value)}")
        for i, x in enumerate(value):
            if not _is_sign(x):
                raise InputError(f"task.elbow[{i}] (joint {i + 2}) must be +1 or -1, got "
                                 f"{x!r}; task.elbow must be {ELBOW_ALLOWED}")
        return tuple(int(x) for x in value)
    raise InputError(f"task.elbow must be {ELBOW_ALLOWED}, got {value!r}")


def chain_tip(q: ArrayLike, lengths: ArrayLike) -> NDArray[np.float64]:
    """Tip position [m] of relative joint angles ``q`` (last axis n) of links ``lengths``."""
    th = np.cumsum(np.asarray(q, dtype=float), axis=-1)
    ls = np.asarray(lengths, dtype=float)
    return np.stack([(ls * np.cos(th)).sum(axis=-1), (ls * np.sin(th)).sum(axis=-1)], axis=-1)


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
    elbow : {+1, -1} or tuple of {+1, -1}
        Inverse-kinematics branch (``+1``: ``q2 > 0``). A chain of ``n`` links takes
        one sign per joint ``2 .. n`` (``n - 1`` entries; one sign: the same for every
        joint); it picks the start postures, the wrist branch of ``phi_A``/``phi_B``
        and, with ``[solve] keep_elbow``, the side each joint keeps
        (:meth:`elbow_signs`).
    tb_fraction : float
        ``t_b / T`` in ``(0, 1)``, time of arrival at B as a share of ``T``.
    qA, qB : tuple of float, optional
        Postures at A and B [rad], one angle per joint (2 to 6), each in
        ``[-1e3, 1e3]``; both or neither.
    phi_A, phi_B : float, optional
        Orientation of the tip at A and B [rad] (a chain of three links);
        both or neither, not with ``qA``/``qB``.
    """

    A: tuple[float, float] = (1.0, -0.8)
    B: tuple[float, float] = (1.0, 0.4)
    force: tuple[float, float] = (0.0, -5.0)
    elbow: int | tuple[int, ...] = 1
    tb_fraction: float = 0.5
    qA: tuple[float, ...] | None = None
    qB: tuple[float, ...] | None = None
    phi_A: float | None = None
    phi_B: float | None = None

    def __post_init__(self) -> None:
        A = v.vector("task.A", self.A, 2)
        B = v.vector("task.B", self.B, 2)
        if np.hypot(A[0] - B[0], A[1] - B[1]) < 1e-12:
            raise InputError(f"task.A and task.B must differ, both are {A}")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "force", v.vector("task.force", self.force, 2,
                                                         -FORCE_MAX, FORCE_MAX))
        object.__setattr__(self, "elbow", _elbow(self.elbow))
        object.__setattr__(
            self, "tb_fraction", v.in_open("task.tb_fraction", self.tb_fraction, 0.0, 1.0)
        )
        if (self.qA is None) != (self.qB is None):
            raise InputError("task.qA and task.qB go together: give both postures or neither")
        if (self.phi_A is None) != (self.phi_B is None):
            raise InputError("task.phi_A and task.phi_B go together: give both or neither")
        if self.qA is not None and self.phi_A is not None:
            raise InputError("task: give the postures qA, qB or the tip orientations phi_A, "
                             "phi_B, not both")
        if self.qA is not None:
            qA = v.per_joint("task.qA", self.qA, -1e3, 1e3)
            qB = v.per_joint("task.qB", self.qB, -1e3, 1e3)
            if len(qA) != len(qB):
                raise InputError(f"task.qA and task.qB must have one angle per joint, got "
                                 f"{len(qA)} and {len(qB)}")
            object.__setattr__(self, "qA", qA)
            object.__setattr__(self, "qB", qB)
        if self.phi_A is not None:
            object.__setattr__(self, "phi_A", v.number("task.phi_A", self.phi_A, -1e3, 1e3))
            object.__setattr__(self, "phi_B", v.number("task.phi_B", self.phi_B, -1e3, 1e3))

    def elbow_signs(self, n_links: int) -> tuple[int, ...]:
        """The branch sign of each joint ``2 .. n_links`` (``n_links - 1`` entries).

        Raises
        ------
        InputError
            When ``elbow`` is a list whose length is not ``n_links - 1``.
        """
        if isinstance(self.elbow, int):
            return (self.elbow,) * (n_links - 1)
        if len(self.elbow) != n_links - 1:
            raise InputError(f"task.elbow must be {ELBOW_ALLOWED}: {n_links - 1} "
                             f"{'entry' if n_links == 2 else 'entries'} for {n_links} links, "
                             f"got {len(self.elbow)}")
        return self.elbow

    def for_joints(self, n_links: int) -> Task:
        """This task for an arm of ``n_links`` links: ``elbow`` checked against it (the
        two-link arm's one-entry list is its sign)."""
        signs = self.elbow_signs(n_links)
        if n_links == 2 and isinstance(self.elbow, tuple):
            return dataclasses.replace(self, elbow=signs[0])
        return self

    def joint_endpoints(self, arm: ArmParams | ChainParams
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(qA, qB)`` [rad]: the given postures (checked), or by inverse kinematics.

        Raises
        ------
        InputError
            When the points are out of reach, a given posture's tip misses its
            point, or a chain of more than two links has neither postures nor
            (three links) tip orientations.
        """
        if isinstance(arm, ChainParams) and arm.n_links == 2:
            arm = arm.to_arm()
        if isinstance(arm, ChainParams):
            return self._chain_endpoints(arm)
        if self.qA is not None:
            return self._checked_postures([arm.l1, arm.l2])
        if self.phi_A is not None:
            raise InputError("task.phi_A / task.phi_B fix the tip orientation of a chain of "
                             "three links; the two-link arm's postures follow from A, B and "
                             "task.elbow")
        side = self.elbow_signs(2)[0]
        qA = inverse_kinematics(self.A, arm, side, name="task.A")
        qB = inverse_kinematics(self.B, arm, side, name="task.B")
        # take the shoulder angle of B nearest to A's: no needless full turn
        qB[0] = qA[0] + (qB[0] - qA[0] + np.pi) % (2 * np.pi) - np.pi
        return qA, qB

    def _checked_postures(self, lengths: list[float]
                          ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        n = len(lengths)
        postures = (self.qA or (), self.qB or ())
        if len(postures[0]) != n:
            raise InputError(f"task.qA and task.qB must have {n} angles (one per joint), got "
                             f"{len(postures[0])}")
        out = []
        for name, q, point in (("qA", postures[0], self.A), ("qB", postures[1], self.B)):
            tip = chain_tip(q, lengths)
            miss = float(np.hypot(*(tip - np.asarray(point))))
            if miss > POSTURE_ATOL * sum(lengths):
                raise InputError(
                    f"task.{name} puts the tip at ({tip[0]:.6g}, {tip[1]:.6g}) m, "
                    f"{miss:.3g} m from task.{name[1]} = ({point[0]:.6g}, {point[1]:.6g}) m")
            out.append(np.array(q, dtype=float))
        return out[0], out[1]

    def _chain_endpoints(self, arm: ChainParams
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        lengths = [link.l for link in arm.links]
        n = len(lengths)
        if self.qA is not None:
            return self._checked_postures(lengths)
        if self.phi_A is not None and n == 3:
            two = ArmParams(l1=lengths[0], l2=lengths[1])
            side = self.elbow_signs(n)[0]
            out = []
            for name, point, phi in (("A", self.A, float(self.phi_A)),
                                     ("B", self.B, float(self.phi_B or 0.0))):
                wrist = np.asarray(point) - lengths[2] * np.array([np.cos(phi), np.sin(phi)])
                q12 = inverse_kinematics(wrist, two, side, name=f"task.{name}'s wrist")
                out.append(np.array([q12[0], q12[1], phi - q12[0] - q12[1]]))
            qA, qB = out
            qB[0] = qA[0] + (qB[0] - qA[0] + np.pi) % (2 * np.pi) - np.pi
            for i in (1, 2):  # no needless full turn of any joint
                qB[i] = qA[i] + (qB[i] - qA[i] + np.pi) % (2 * np.pi) - np.pi
            return qA, qB
        what = "task.phi_A and task.phi_B (three links) or " if n == 3 else ""
        raise InputError(f"task: a chain of {n} links reaches A and B in many postures; give "
                         f"{what}task.qA and task.qB ({n} joint angles each)")

    def to_dict(self) -> dict[str, Any]:
        """The keys of ``[task]`` (the postures and orientations only when given)."""
        out: dict[str, Any] = {"A": list(self.A), "B": list(self.B), "force": list(self.force),
                               "elbow": (self.elbow if isinstance(self.elbow, int)
                                         else list(self.elbow)),
                               "tb_fraction": self.tb_fraction}
        for name in ("qA", "qB", "phi_A", "phi_B"):
            x = getattr(self, name)
            if x is not None:
                out[name] = list(x) if isinstance(x, tuple) else x
        return out

    @property
    def W_out(self) -> float:
        """Useful work per cycle [J]: ``-F_ext . (B - A)``."""
        return -float(np.dot(self.force, np.subtract(self.B, self.A)))
