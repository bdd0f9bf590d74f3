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

Drive terms (each optional, per joint, all zero by default; they change
only the motor torque and the input power, never the rigid-body torque
``tau`` of the ECD quantities; ``docs/drives.md``):

- ``rotor_inertia = [J1, J2]`` [kg m^2, motor side]: rotor ``i`` turns at
  ``n_i dq_i`` relative to its stator. Motor 1 sits on the base; motor 2 sits
  on link 1 at the elbow, so its rotor turns at ``dq1 + n2 dq2`` and adds
  ``K_r = 1/2 J1 n1^2 dq1^2 + 1/2 J2 (dq1 + n2 dq2)^2``, i.e. the constant
  mass matrix ``M_r = [[J1 n1^2 + J2, J2 n2], [J2 n2, J2 n2^2]]`` and the
  motor torque ``M_r ddq`` (no Coriolis terms: ``M_r`` is constant).
- ``viscous = [b1, b2]`` [N m s/rad] and ``coulomb = [c1, c2]`` [N m]:
  joint friction ``b_i dq_i + c_i tanh(dq_i / v_s)``, smoothed with
  ``v_s`` [rad/s] (default 0.05).
- ``bus = "per_axis" | "shared"``: regeneration per motor as above, or one
  DC bus, ``E_in = oint ([sum_i P_i]^+ - rho [sum_i P_i]^-) dt``.

The drive vector used by the CasADi Functions (:data:`DRIVE_VECTOR`,
:meth:`DriveParams.to_vector`) is ``(R1, R2, k1, k2, n1, n2, rho, J1, J2, b1,
b2, c1, c2, v_s, bus, ks1, ks2, kq1, kq2)`` with ``bus = 0`` per axis, ``1``
shared, and the parallel spring's stiffness ``ks_i`` [N m/rad] and
``kq_i = ks_i q0_i`` [N m] (:mod:`ecd_opt.config.springs`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .. import _validate as v
from .._repr import RoundedRepr
from ..errors import InputError

__all__ = ["DriveParams", "DRIVE_MODELS", "BUS_KINDS", "DRIVE_VECTOR", "DRIVE_INDEX", "COPPER_MIN",
           "drive_layout", "PER_JOINT",
           "DEFAULT_V_S", "DRIVE_SIZE"]

DRIVE_MODELS: tuple[str, ...] = ("mechanical", "electrical")
BUS_KINDS: tuple[str, ...] = ("per_axis", "shared")
#: default smoothing speed ``v_s`` [rad/s] of the Coulomb friction ``c tanh(dq / v_s)``
DEFAULT_V_S = 0.05
#: upper ends of the allowed ranges of the drive terms (lower ends: 0, v_s > 0)
TERM_MAX: dict[str, float] = {"rotor_inertia": 1e3, "viscous": 1e6, "coulomb": 1e6, "v_s": 1e3}
#: layout of the drive vector: (name, length)
DRIVE_VECTOR: tuple[tuple[str, int], ...] = (
    ("R", 2), ("k", 2), ("gear", 2), ("regen", 1), ("rotor_inertia", 2), ("viscous", 2),
    ("coulomb", 2), ("v_s", 1), ("bus", 1), ("spring_k", 2), ("spring_kq0", 2),
)


#: the per-joint fields of :class:`DriveParams`
_JOINT_FIELDS: tuple[str, ...] = ("R", "k", "gear", "rotor_inertia", "viscous", "coulomb")
#: the per-joint entries of the drive vector (the others are one number)
PER_JOINT: tuple[str, ...] = ("R", "k", "gear", "rotor_inertia", "viscous", "coulomb",
                              "spring_k", "spring_kq0")


def drive_layout(joints: int = 2) -> tuple[dict[str, slice], int]:
    """The drive vector of ``joints`` joints: name -> slice, and its length ``8 n + 3``.

    The order is that of :data:`DRIVE_VECTOR`, each per-joint entry with ``n`` numbers.
    """
    out, i = {}, 0
    for name, size in DRIVE_VECTOR:
        k = joints if name in PER_JOINT else size
        out[name] = slice(i, i + k)
        i += k
    return out, i


#: name -> slice into the drive vector (two joints)
DRIVE_INDEX: dict[str, slice] = drive_layout(2)[0]
#: length of the drive vector (two joints)
DRIVE_SIZE: int = drive_layout(2)[1]


#: smallest copper-loss coefficient ``R / (gear k)^2`` [W/(N m)^2] with ``regen = 1``: the
#: loss of a 1 N m torque must stay above the rounding of a cycle's joint work (1e-16 of
#: it) by six orders of magnitude at joint speeds up to 1e2 rad/s
COPPER_MIN = 1e-10


@dataclass(frozen=True, repr=False)
class DriveParams(RoundedRepr):
    """Which input-energy model to use and its motor parameters.

    Parameters
    ----------
    model : {"mechanical", "electrical"}
        Efficiency model, see the module docstring.
    R : float or list of float
        Winding resistance per motor [ohm], in ``[0, 1e6]``. Every per-joint
        setting takes one number for all joints or a list with one per
        joint (2 to 6; a list of equal entries counts as one number, so the
        defaults fit any chain: :meth:`for_joints`).
    k : float or list of float
        Torque constant per motor [N m/A], in ``[1e-6, 1e3]``.
    gear : float or list of float
        Gear ratio per joint (motor turns per joint turn), in ``[1e-3, 1e5]``.
    regen : float
        Regeneration efficiency ``rho`` in ``[0, 1]``.
    rotor_inertia : float or list of float
        Rotor inertia ``J_i`` per motor [kg m^2, motor side], in ``[0, 1e3]``.
    viscous : float or list of float
        Viscous friction ``b_i`` [N m s/rad], in ``[0, 1e6]``.
    coulomb : float or list of float
        Coulomb friction ``c_i`` [N m], in ``[0, 1e6]``.
    v_s : float
        Smoothing speed of the Coulomb term [rad/s], in ``(0, 1e3]``.
    bus : {"per_axis", "shared"}
        Regeneration per motor or through one shared DC bus.

    Raises
    ------
    InputError
        For an unknown model, a value out of range, or the degenerate
        electrical set-up ``rho = 1`` with a copper loss that vanishes
        (``R = 0``) or cannot be told from zero: a loss coefficient
        ``R_i / (gear_i k_i)^2`` below :data:`COPPER_MIN` W/(N m)^2 on a
        motor. With full regeneration a conservative cycle then costs only
        that loss, which drowns in the rounding of ``oint tau dq = 0``
        (relative 1e-16), so ``E_in`` and ``eta`` would be noise (even
        negative).
    """

    model: Literal["mechanical", "electrical"] = "mechanical"
    R: tuple[float, ...] = (1.0, 1.0)
    k: tuple[float, ...] = (0.1, 0.1)
    gear: tuple[float, ...] = (50.0, 50.0)
    regen: float = 0.0
    rotor_inertia: tuple[float, ...] = (0.0, 0.0)
    viscous: tuple[float, ...] = (0.0, 0.0)
    coulomb: tuple[float, ...] = (0.0, 0.0)
    v_s: float = DEFAULT_V_S
    bus: Literal["per_axis", "shared"] = "per_axis"

    def __post_init__(self) -> None:
        if self.model not in DRIVE_MODELS:
            raise InputError(
                f"drive.model must be one of {', '.join(DRIVE_MODELS)}, got {self.model!r}"
            )
        R = v.per_joint("drive.R", self.R, 0.0, 1e6)
        k = v.per_joint("drive.k", self.k, 1e-6, 1e3)
        gear = v.per_joint("drive.gear", self.gear, 1e-3, 1e5)
        n = max(len(R), len(k), len(gear))  # lists of one length; one value fits any
        R, k, gear = (v.fit_joints(f"drive.{name}", x, n, f"another per-joint value has {n}")
                      for name, x in (("R", R), ("k", k), ("gear", gear)))
        rho = v.in_closed("drive.regen", self.regen, 0.0, 1.0)
        if self.model == "electrical" and rho == 1.0:
            copper = [R[i] / (gear[i] * k[i]) ** 2 for i in range(len(R))]
            if min(R) == 0.0:
                raise InputError(
                    "drive: R = 0 with regen = 1 is degenerate (a conservative cycle costs "
                    "no energy); use R > 0 on both motors or regen < 1"
                )
            if min(copper) < COPPER_MIN:
                i = int(np.argmin(copper))
                raise InputError(
                    f"drive.R[{i}]: with regen = 1 the copper loss R/(gear k)^2 = "
                    f"{copper[i]:.3g} W/(N m)^2 cannot be told from zero (it must be >= "
                    f"{COPPER_MIN:g}; the cycle's input energy would be rounding error); "
                    "use a larger R or regen < 1"
                )
        if self.bus not in BUS_KINDS:
            raise InputError(
                f"drive.bus must be one of {', '.join(BUS_KINDS)}, got {self.bus!r}"
            )
        for name, hi in (("rotor_inertia", TERM_MAX["rotor_inertia"]),
                         ("viscous", TERM_MAX["viscous"]), ("coulomb", TERM_MAX["coulomb"])):
            object.__setattr__(self, name, v.per_joint(f"drive.{name}", getattr(self, name),
                                                       0.0, hi))
        object.__setattr__(self, "v_s", v.positive("drive.v_s", self.v_s, TERM_MAX["v_s"]))
        object.__setattr__(self, "R", R)
        object.__setattr__(self, "k", k)
        object.__setattr__(self, "gear", gear)
        object.__setattr__(self, "regen", rho)

    @property
    def joints(self) -> int:
        """Number of joints the per-joint values are given for (2 unless fitted to a chain)."""
        return len(self.R)

    def for_joints(self, n: int) -> DriveParams:
        """These settings for ``n`` joints (:func:`ecd_opt._validate.fit_joints` per key)."""
        if all(len(getattr(self, f)) == n for f in _JOINT_FIELDS):
            return self
        fitted: dict[str, Any] = {f: v.fit_joints(f"drive.{f}", getattr(self, f), n)
                                  for f in _JOINT_FIELDS}
        return dataclasses.replace(self, **fitted)

    @property
    def has_terms(self) -> bool:
        """True when any drive term (rotor inertia, friction, shared bus) is on."""
        return (any(self.rotor_inertia) or any(self.viscous) or any(self.coulomb)
                or self.bus == "shared")

    def to_vector(self, spring: Any = None) -> NDArray[np.float64]:
        """The drive vector of :data:`DRIVE_VECTOR`.

        ``spring`` is ``(ks1 .. ksn, kq1 .. kqn)`` [N m/rad, N m] of a parallel
        spring (default none: zeros); ``n`` = :attr:`joints`.
        """
        n = self.joints
        sp = np.zeros(2 * n) if spring is None else np.asarray(spring, dtype=float).ravel()
        if sp.shape != (2 * n,):
            raise InputError(f"spring must be (ks1..ks{n}, kq1..kq{n}), got shape {sp.shape}")
        return np.array([*self.R, *self.k, *self.gear, self.regen, *self.rotor_inertia,
                         *self.viscous, *self.coulomb, self.v_s,
                         float(self.bus == "shared"), *sp], dtype=float)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the fields."""
        return {"model": self.model, "R": list(self.R), "k": list(self.k),
                "gear": list(self.gear), "regen": self.regen,
                "rotor_inertia": list(self.rotor_inertia), "viscous": list(self.viscous),
                "coulomb": list(self.coulomb), "v_s": self.v_s, "bus": self.bus}
