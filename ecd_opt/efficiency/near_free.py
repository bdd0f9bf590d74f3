"""Near-free motions: the drive supplies almost nothing, and what bounds ``eta`` then.

Notation
--------
``E_in`` [J] input energy and ``W_out`` [J] useful work per cycle, ``eta =
W_out / E_in`` [-]. A motion is *near-free* when ``E_in < NEAR_FREE W_out``
(:data:`NEAR_FREE`): on the problem's energy scale, the useful work, the
drive supplies less than 1% of it, and the rest of the energy that moves the
arm is exchanged between conservative stores (gravity, the task force, the
springs, the rotors) over the cycle.

What bounds ``eta``. Gravity, the constant task force, the springs and the
rotors are conservative, so over one cycle the motors pay only their
losses. Two kinds of loss vanish with the motor torque ``tau_m``: the copper
loss ``R (tau_m / (n k))^2`` and the unregenerated share of negative power
(``[P]^+ - rho [P]^-`` with ``rho < 1``, or the mechanical drive's
``[tau_m dq]^+``). Springs that carry the arm make ``tau_m`` small, so
these losses do not bound ``eta``: it grows with more harmonics and a
wider spring range (the optimum is the best motion of the trajectory class,
not a bound). Joint friction ``b dq + c tanh(dq / v_s)`` does not vanish
with the torque the springs take over: the motors pay ``oint (b dq^2 + c dq
tanh(dq / v_s)) dt > 0`` whenever the arm moves, and that bounds ``eta``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config.drive import DriveParams

__all__ = ["NEAR_FREE", "NearFree", "is_near_free", "bounding_losses", "near_free"]

#: ``E_in < NEAR_FREE * W_out`` (the drive supplies less than 1% of the useful work,
#: ``eta > 100``) marks a near-free motion
NEAR_FREE = 1e-2


def is_near_free(E_in: float, W_out: float) -> bool:
    """``0 <= E_in < NEAR_FREE W_out`` (both finite) [J]."""
    return bool(np.isfinite(E_in) and np.isfinite(W_out) and 0.0 <= E_in < NEAR_FREE * W_out)


def bounding_losses(drive: DriveParams) -> tuple[str, ...]:
    """The drive's settings of losses that do not vanish with the motor torque.

    Joint friction (``drive.viscous``, ``drive.coulomb``) when any entry is
    positive; an empty tuple means nothing in the drive bounds ``eta`` of a
    spring-carried motion.
    """
    return tuple(f"drive.{name}" for name in ("viscous", "coulomb")
                 if any(x > 0.0 for x in getattr(drive, name)))


@dataclass(frozen=True)
class NearFree:
    """A near-free optimum, as the job reports it.

    Attributes
    ----------
    E_in, W_out : float
        Input energy and useful work per cycle [J].
    eta : float
        ``W_out / E_in`` [-].
    bounded_by : tuple of str
        :func:`bounding_losses` of the drive (empty: ``eta`` has no bound
        from the drive's losses).
    """

    E_in: float
    W_out: float
    eta: float
    bounded_by: tuple[str, ...]

    @property
    def share(self) -> float:
        """``E_in / W_out`` [-]."""
        return self.E_in / self.W_out

    @property
    def eta_bounded(self) -> bool:
        """A loss of the drive (friction) bounds ``eta``."""
        return bool(self.bounded_by)

    def note(self) -> str:
        """The plain-language note of ``ecd-opt solve``."""
        head = (f"near-free motion: the optimum needs E_in = {self.E_in:.3g} J, "
                f"{100 * self.share:.2g}% of W_out = {self.W_out:.3g} J (eta = {self.eta:.3g}); "
                "gravity, the task force, the springs and the rotors are conservative, so the "
                "motors pay only their losses, and copper loss and unregenerated power vanish "
                "with the motor torque that the springs take over")
        tail = ("; E_in is verified on the energy scale (node and fine-grid E_in agree to "
                "solve.eta_rtol W_out)")
        if self.eta_bounded:
            return (f"{head}: here eta is bounded by the joint friction "
                    f"({', '.join(self.bounded_by)}), which the motors pay whenever the arm "
                    f"moves{tail}")
        return (f"{head}: nothing in this drive bounds eta (unbounded: it grows with more "
                "harmonics and a wider spring range, and this optimum is the best motion of "
                "the trajectory class, not a bound); only a loss that does not vanish with "
                "the torque bounds it: joint friction (drive.viscous, drive.coulomb)"
                f"{tail}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"E_in": self.E_in, "W_out": self.W_out, "eta": self.eta, "share": self.share,
                "bounded_by": list(self.bounded_by), "eta_bounded": self.eta_bounded}


def near_free(E_in: float, W_out: float, drive: DriveParams | None) -> NearFree | None:
    """The :class:`NearFree` report of an optimum, or ``None`` when it is not near-free.

    Parameters
    ----------
    E_in, W_out : float
        Input energy and useful work per cycle [J].
    drive : DriveParams or None
        The drive (``None`` reads as a drive without friction).

    Returns
    -------
    NearFree or None
    """
    if not is_near_free(E_in, W_out):
        return None
    bounded = () if drive is None else bounding_losses(drive)
    return NearFree(E_in=float(E_in), W_out=float(W_out), eta=float(W_out / E_in)
                    if E_in > 0 else float("inf"), bounded_by=bounded)
