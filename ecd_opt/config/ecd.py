"""``[ecd]``: which link the energy stored in the drive's elements is booked to.

Notation
--------
``E_i = K_i + V_i`` [J] the rigid link energies; ``V_s,i = 1/2 k_i (q_i -
q0_i)^2`` [J] the energy of the parallel spring at joint ``i``; ``K_r`` [J]
the rotors' kinetic energy, ``K_r,1 = 1/2 J1 n1^2 dq1^2`` (rotor 1 on the
base) and ``K_r,2 = 1/2 J2 (dq1 + n2 dq2)^2`` (rotor 2 on link 1, driving
joint 2).

Motor ``i``'s power goes to link ``i`` (its reaction on link ``i - 1`` is
inside ``phi12``). With ``"drive"`` (default) the springs and rotors are
part of the drive: the links receive the rigid-body joint power ``tau_i
dq_i``, and ``E1``, ``E2`` are the rigid arm's. With ``"link"`` the element
at joint ``i`` is part of link ``i``, by the same rule: ``E_i`` gains
``V_s,i`` (``spring_energy``) and ``K_r,i`` (``rotor_energy``), and link
``i`` receives the power of the drive's torque without that element
(``docs/conventions.md``, "Booking the drive's stored energy").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .._repr import RoundedRepr
from ..errors import InputError

__all__ = ["EcdSettings", "BOOKINGS"]

#: the allowed values of ``ecd.spring_energy`` and ``ecd.rotor_energy``
BOOKINGS: tuple[str, ...] = ("drive", "link")


@dataclass(frozen=True, repr=False)
class EcdSettings(RoundedRepr):
    """``[ecd]``: the energy booking of the ECD quantities ``E1``, ``E2``, ``phi12``.

    Parameters
    ----------
    spring_energy : {"drive", "link"}
        Book the parallel spring of joint ``i`` (its potential energy
        ``1/2 k_i (q_i - q0_i)^2`` [J]) to the drive (default: ``E1``, ``E2``
        are the rigid arm's) or to link ``i``.
    rotor_energy : {"drive", "link"}
        Book rotor ``i``'s kinetic energy [J] to the drive (default) or to
        link ``i``.

    Raises
    ------
    InputError
        For any other value, naming the key and the allowed values.
    """

    spring_energy: str = "drive"
    rotor_energy: str = "drive"

    def __post_init__(self) -> None:
        for name in ("spring_energy", "rotor_energy"):
            value = getattr(self, name)
            if not isinstance(value, str) or value not in BOOKINGS:
                raise InputError(f"ecd.{name} must be one of "
                                 f"{', '.join(repr(b) for b in BOOKINGS)}, got {value!r}")

    @property
    def springs_to_links(self) -> bool:
        """``spring_energy == "link"``."""
        return self.spring_energy == "link"

    @property
    def rotors_to_links(self) -> bool:
        """``rotor_energy == "link"``."""
        return self.rotor_energy == "link"

    @property
    def default(self) -> bool:
        """Everything booked to the drive (the rigid arm's ``E1``, ``E2``)."""
        return not (self.springs_to_links or self.rotors_to_links)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of the fields."""
        return {"spring_energy": self.spring_energy, "rotor_energy": self.rotor_energy}
