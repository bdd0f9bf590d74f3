"""A constructive witness that ``gamma_12 = sup avg(E2) / avg(E1)`` is unbounded.

Notation
--------
Link 1 is held at ``q1(t) = q1_hold`` [rad]; link 2 spins at a constant rate
``omega`` [rad/s], ``q2(t) = q2_0 + omega t``, a periodic motion of the arm
with period ``T = 2 pi / omega`` [s]. ``avg(V) = (1/T) oint V dt`` by the
periodic trapezoid rule on ``points`` nodes, the energies coming from
:attr:`ecd_opt.model.ArmModel.energies`.

Along the family ``K1 = 0`` and ``V1`` is constant, while ``avg(K2) =
1/2 (m2 lc2^2 + I2) omega^2`` grows without bound, so

``avg(E2) / avg(E1) = [1/2 (m2 lc2^2 + I2) omega^2 + m2 g (H + l1 sin q1_hold)]
/ [m1 g (H + lc1 sin q1_hold)] -> inf`` as ``omega -> inf``

(the mean of ``sin(q1_hold + q2)`` over a turn vanishes): no finite
``gamma_12`` exists (``docs/conventions.md`` section 6).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _validate as v
from .errors import InputError
from .model import ArmModel, build_arm_model
from .params import ArmParams, ChainParams, two_link_arm
from .result import ResultContract
from .status import SolveStatus

__all__ = ["Gamma12Witness", "gamma12_witness", "DEFAULT_SPIN_RATES"]

#: default spin rates omega [rad/s]
DEFAULT_SPIN_RATES: tuple[float, ...] = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)


@dataclass(frozen=True, repr=False)
class Gamma12Witness(ResultContract):
    """Ratios ``avg(E2)/avg(E1)`` along the spinning-link-2 family.

    Attributes
    ----------
    q1_hold : float
        Angle at which link 1 is held [rad].
    omega : ndarray
        Spin rates of link 2 [rad/s].
    T : ndarray
        Periods ``2 pi / omega`` [s].
    E1_avg, E2_avg : ndarray
        Average link energies [J].
    ratio : ndarray
        ``avg(E2) / avg(E1)`` [-], increasing without bound in ``omega``.
    points : int
        Quadrature nodes per period.

    ``success`` (``status`` ``SOLVED``) when the ratios increase strictly with
    the spin rate (:attr:`unbounded`).
    """

    q1_hold: float
    omega: NDArray[np.float64]
    T: NDArray[np.float64]
    E1_avg: NDArray[np.float64]
    E2_avg: NDArray[np.float64]
    ratio: NDArray[np.float64]
    points: int = field(default=64)

    _headline: ClassVar[tuple[str, ...]] = ("q1_hold", "omega", "ratio", "unbounded")
    _json_properties: ClassVar[tuple[str, ...]] = ("unbounded",)

    @property
    def success(self) -> bool:
        """The ratios grow with the spin rate."""
        return self.unbounded

    @property
    def status(self) -> SolveStatus:
        """``SOLVED`` when :attr:`unbounded`, else ``FAILED``."""
        return SolveStatus.SOLVED if self.unbounded else SolveStatus.FAILED

    @property
    def message(self) -> str:
        """In words."""
        if self.unbounded:
            return "avg(E2)/avg(E1) increases strictly with the spin rate: gamma_12 is unbounded"
        return "the ratios do not increase strictly with the spin rate"

    @property
    def stats(self) -> dict[str, Any]:
        """``points`` and the number of spin rates."""
        return {"points": self.points, "rates": int(self.omega.size)}

    @property
    def unbounded(self) -> bool:
        """Ratios strictly increase with the spin rate (sorted rates)."""
        order = np.argsort(self.omega)
        return bool(np.all(np.diff(self.ratio[order]) > 0))

    def summary(self) -> str:
        """Readable table."""
        lines = [f"gamma_12 witness: link 1 held at q1 = {self.q1_hold:.6g} rad, link 2 "
                 "spinning at omega",
                 "  omega [rad/s]   avg(E2)/avg(E1)"]
        lines += [f"  {w:12.6g}   {r:.9g}" for w, r in zip(self.omega, self.ratio)]
        lines.append("  -> grows without bound: gamma_12 is not finite")
        return "\n".join(lines)

    def plot(self, ax: Any = None) -> Any:
        """Ratio against spin rate; see :func:`ecd_opt.plotting.plot_witness`."""
        from .plotting import plot_witness

        return plot_witness(self.omega, self.ratio, self.q1_hold, ax=ax)


def gamma12_witness(
    arm: ArmParams | ChainParams | None = None,
    omegas: ArrayLike = DEFAULT_SPIN_RATES,
    *,
    q1_hold: float = -np.pi / 2,
    q2_0: float = 0.0,
    points: int = 64,
    model: ArmModel | None = None,
) -> Gamma12Witness:
    """Evaluate the witness family from the model's energy graph.

    Parameters
    ----------
    arm : ArmParams, optional
        Arm parameters (default: the paper's).
    omegas : array_like
        Spin rates [rad/s], each finite and > 0.
    q1_hold, q2_0 : float
        Held angle of link 1 and initial elbow angle [rad].
    points : int
        Trapezoid nodes per period (>= 3).
    model : ArmModel, optional
        Reuse a built model.

    Returns
    -------
    Gamma12Witness
        Ratios ``avg(E2)/avg(E1)`` per spin rate.
    """
    arm = two_link_arm(arm, "gamma12_witness")
    w = np.atleast_1d(np.asarray(omegas, dtype=float))
    if w.ndim != 1 or w.size == 0:
        raise InputError("omegas must be a non-empty list of spin rates [rad/s]")
    for i, x in enumerate(w):
        v.positive(f"omegas[{i}]", x)
    q1_hold = v.finite("q1_hold", q1_hold)
    q2_0 = v.finite("q2_0", q2_0)
    points = v.integer("points", points, 3, 1 << 16)
    model = build_arm_model() if model is None else model
    phase = 2 * np.pi * np.arange(points) / points  # omega t at the nodes
    f = model.energies.map(points)
    p = arm.to_vector()
    E1a, E2a = np.empty(w.size), np.empty(w.size)
    for k, om in enumerate(w):
        q = np.vstack([np.full(points, q1_hold), q2_0 + phase])
        dq = np.vstack([np.zeros(points), np.full(points, om)])
        out = f.call({"q": q, "dq": dq, "p": p})
        E1a[k] = float(np.mean(np.asarray(out["E1"])))
        E2a[k] = float(np.mean(np.asarray(out["E2"])))
    return Gamma12Witness(q1_hold=q1_hold, omega=w, T=2 * np.pi / w, E1_avg=E1a,
                          E2_avg=E2a, ratio=E2a / E1a, points=points)
