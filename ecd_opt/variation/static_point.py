"""Second-variation analysis of one static point: ``P``, ``Q``, Jacobi verdict.

Notation
--------
A static state ``q`` [rad] with ``dq = ddq = 0``; ``F = E2 / E1`` the
integrand of the ``1/J`` bound; ``P = 1/2 F_dqdq``, ``Q = 1/2 (F_qq - d/dt
F_qdq)`` (:mod:`ecd_opt.variation.second_variation`), constant along the static extremal;
the Jacobi test on ``[0, horizon]`` [s] (:mod:`ecd_opt.variation.jacobi`). Jacobi's
condition speaks of an extremal only: a point whose Euler-Lagrange residual
``d/dt F_dq - F_q = -F_q`` exceeds :data:`EL_ATOL` [1/rad] in a component is
not one, and its analysis has the status ``not_applicable`` and no verdict. The
paper's printed values at ``q = (-pi/2, 0)`` are :data:`PAPER_P` and
:data:`PAPER_Q` (``docs/conventions.md`` section 6; its ``P12 = 0.040`` is a rounding
slip of the exact ``1.2625 / (2 * 16.0884) = 0.0392``).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _validate as v
from ..errors import InputError
from ..model import ArmModel
from ..params import ArmParams, ChainParams, two_link_arm
from ..result import ResultContract
from ..status import SolveStatus
from .jacobi import JacobiResult, jacobi_test
from .second_variation import (
    SecondVariation,
    StaticExtremal,
    build_second_variation,
    static_extremals,
)

__all__ = ["StaticPointAnalysis", "JacobiAtPoint", "analyse_static_point", "PAPER_P", "PAPER_Q",
           "DEFAULT_HORIZON", "EL_ATOL", "NOT_APPLICABLE"]

#: the paper's printed P and Q at q = (-pi/2, 0) (three decimals)
PAPER_P: tuple[tuple[float, float], ...] = ((0.051, 0.040), (0.040, 0.033))
PAPER_Q: tuple[tuple[float, float], ...] = ((0.298, 0.076), (0.076, 0.076))
#: distance [rad] within which ``q`` counts as the paper's point ``(-pi/2, 0)``
PAPER_POINT_ATOL = 1e-6
_log = logging.getLogger(__name__)

#: largest Euler-Lagrange residual [1/rad] of a static extremal: on the paper's arm a point
#: within about 2e-5 rad of one (its residual grows like Q times the distance); a point a
#: user rounds to 4 decimals, e.g. q1 = -1.5708, has 2.2e-6
EL_ATOL = 1e-5
#: the verdict of a point that is not an extremal
NOT_APPLICABLE = "not applicable (not an extremal)"

#: default Jacobi horizon [s] (the default upper period bound)
DEFAULT_HORIZON = 10.0
#: largest Jacobi horizon [s]: a hundred times the longest period of a cycle
HORIZON_MAX = 1000.0
#: above this horizon [s] a warning estimates the run time
HORIZON_WARN = 100.0
#: integration cost [s] per second of horizon, roughly (7 to 34 ms measured on 2 cores)
SECONDS_PER_HORIZON_SECOND = 1e-2


class JacobiAtPoint:
    """What a static point's analysis reads off its Jacobi test (``jacobi``), gated by
    whether the point is an extremal (``el_residual`` within :data:`EL_ATOL`).

    A mixin of :class:`StaticPointAnalysis` and the chain's point analysis: both
    hold ``el_residual`` and ``jacobi``.
    """

    el_residual: NDArray[np.float64]
    jacobi: JacobiResult

    @property
    def is_extremal(self) -> bool:
        """Whether ``q`` is a static extremal: every Euler-Lagrange residual <= :data:`EL_ATOL`."""
        return bool(np.max(np.abs(self.el_residual)) <= EL_ATOL)

    @property
    def success(self) -> bool:
        """The Jacobi integration succeeded at an extremal."""
        return self.is_extremal and self.jacobi.success

    @property
    def status(self) -> SolveStatus:
        """Of the Jacobi integration (``not_applicable`` off an extremal)."""
        return self.jacobi.status if self.is_extremal else SolveStatus.NOT_APPLICABLE

    @property
    def stats(self) -> dict[str, Any]:
        """Of the Jacobi integration."""
        return self.jacobi.stats

    @property
    def horizon(self) -> float:
        """End of the Jacobi interval [s]."""
        return self.jacobi.b

    @property
    def conjugate_point(self) -> float | None:
        """First conjugate point in ``(0, horizon]`` [s], or ``None``."""
        return self.jacobi.conjugate_point

    @property
    def verdict(self) -> str:
        """Jacobi's verdict (``weak minimum`` ...), :data:`NOT_APPLICABLE` off an extremal."""
        return self.jacobi.verdict if self.is_extremal else NOT_APPLICABLE


@dataclass(frozen=True, repr=False)
class StaticPointAnalysis(JacobiAtPoint, ResultContract):
    """``P``, ``Q``, the Euler-Lagrange residual and the Jacobi test at one point.

    Attributes
    ----------
    q : ndarray (2,)
        The analysed static state [rad].
    E1, E2 : float
        Link energies there [J]; ``ratio = E1 / E2`` [-].
    P, Q : ndarray (2, 2)
        Second-variation coefficients.
    P_eigenvalues, Q_eigenvalues : ndarray (2,)
        Their eigenvalues.
    PinvQ_eigenvalues : ndarray (2,)
        Eigenvalues of ``P^-1 Q`` [1/s^2] (sinh-like solutions when positive).
    el_residual : ndarray (2,)
        ``d/dt F_dq - F_q`` at the point (zero iff it is a static extremal).
    jacobi : JacobiResult
        The integrated Jacobi test on ``[0, horizon]``.
    extremals : tuple of StaticExtremal
        All static extremals in one turn of both joints (may be empty when
        not requested).
    arm : ArmParams
        The arm analysed.

    ``success``, ``status``, ``message`` and ``stats`` are those of the
    Jacobi integration, except at a point that is not an extremal
    (:attr:`is_extremal`): then ``success`` is False, ``status`` is
    ``not_applicable`` and ``verdict`` says so.
    """

    q: NDArray[np.float64]
    E1: float
    E2: float
    ratio: float
    P: NDArray[np.float64]
    Q: NDArray[np.float64]
    P_eigenvalues: NDArray[np.float64]
    Q_eigenvalues: NDArray[np.float64]
    PinvQ_eigenvalues: NDArray[Any]
    el_residual: NDArray[np.float64]
    jacobi: JacobiResult
    extremals: tuple[StaticExtremal, ...] = field(default=())
    arm: ArmParams = field(default_factory=ArmParams)

    _headline: ClassVar[tuple[str, ...]] = ("q", "ratio", "P", "Q", "conjugate_point",
                                            "verdict")
    _json_properties: ClassVar[tuple[str, ...]] = ("conjugate_point", "verdict", "horizon",
                                                   "paper_P", "paper_Q", "is_extremal")

    @property
    def message(self) -> str:
        """Of the Jacobi integration, or why the test does not apply."""
        if self.is_extremal:
            return self.jacobi.message
        r = float(np.max(np.abs(self.el_residual)))
        return (f"the Jacobi test does not apply at q = ({self.q[0]:.6g}, {self.q[1]:.6g}) "
                f"rad: it is not a static extremal (Euler-Lagrange residual {r:.3g} > "
                f"{EL_ATOL:g} 1/rad)")

    @property
    def paper_P(self) -> list[list[float]] | None:
        """The paper's printed ``P`` at ``(-pi/2, 0)`` (``None`` elsewhere)."""
        return [list(r) for r in PAPER_P] if self.at_paper_point else None

    @property
    def paper_Q(self) -> list[list[float]] | None:
        """The paper's printed ``Q`` at ``(-pi/2, 0)`` (``None`` elsewhere)."""
        return [list(r) for r in PAPER_Q] if self.at_paper_point else None

    @property
    def at_paper_point(self) -> bool:
        """The paper's arm at its static point ``q = (-pi/2, 0)`` (where its table applies)."""
        return bool(self.arm == ArmParams()
                    and np.allclose(self.q, (-np.pi / 2, 0.0), rtol=0.0, atol=PAPER_POINT_ATOL))

    def summary(self) -> str:
        """Readable report."""
        def mat(M: NDArray[np.float64]) -> str:
            return f"[[{M[0, 0]:.6f}, {M[0, 1]:.6f}], [{M[1, 0]:.6f}, {M[1, 1]:.6f}]]"

        lines = [
            f"static point q = ({self.q[0]:.6f}, {self.q[1]:.6f}) rad: E1 = {self.E1:.6g} J, "
            f"E2 = {self.E2:.6g} J, E1/E2 = {self.ratio:.9g}",
            f"P = {mat(self.P)}   eigenvalues {np.array2string(self.P_eigenvalues, precision=6)}",
            f"Q = {mat(self.Q)}   eigenvalues {np.array2string(self.Q_eigenvalues, precision=6)}",
            *([f"paper's table (its arm at (-pi/2, 0)): P = {[list(r) for r in PAPER_P]}, "
               f"Q = {[list(r) for r in PAPER_Q]}; its P12 = 0.040 is a rounding slip of "
               f"1.2625 / (2 * 16.0884) = 0.0392"] if self.at_paper_point else []),
            f"eigenvalues of P^-1 Q: {_real_or_pairs(self.PinvQ_eigenvalues)}",
            f"Euler-Lagrange residual {np.array2string(self.el_residual, precision=3)}",
            self.jacobi.summary() if self.is_extremal else f"verdict: {self.message}",
        ]
        if self.extremals:
            lines.append("static extremals (grad (V2/V1) = 0):")
            for e in self.extremals:
                lines.append(f"  q = ({e.q[0]: .6f}, {e.q[1]: .6f})  E1/E2 = {e.ratio:.9g}  "
                             f"{e.kind} of V2/V1")
        return "\n".join(lines)

    def plot(self, ax: Any = None) -> Any:
        """``det h(t)`` of its Jacobi test (:meth:`JacobiResult.plot`)."""
        return self.jacobi.plot(ax=ax)


def _real_or_pairs(eig: NDArray[Any]) -> list[Any]:
    if np.all(np.abs(np.imag(eig)) <= 1e-12 * max(1.0, float(np.max(np.abs(eig))))):
        return [float(x) for x in np.real(eig)]
    return [[float(np.real(x)), float(np.imag(x))] for x in eig]


def analyse_static_point(
    q: ArrayLike | None = None,
    arm: ArmParams | ChainParams | None = None,
    *,
    horizon: float = DEFAULT_HORIZON,
    with_extremals: bool = False,
    variation: SecondVariation | None = None,
    model: ArmModel | None = None,
    strict: bool = False,
) -> StaticPointAnalysis:
    """Second variation and Jacobi test at a static state.

    Parameters
    ----------
    q : array_like (2,), optional
        Joint angles [rad]; default the static extremal of largest ``E1/E2``
        (the hanging point ``(-pi/2, 0)`` for the paper's arm).
    arm : ArmParams, optional
        Arm parameters (default: the paper's).
    horizon : float
        Jacobi interval ``[0, horizon]`` [s], in ``(0, 1000]`` (the run time
        grows linearly, roughly 10 ms per second of horizon; above 100 s a
        warning gives the estimate).
    with_extremals : bool
        Also list all static extremals (always done when ``q`` is ``None``).
    variation : SecondVariation, optional
        Reuse built Functions.
    strict : bool
        Raise :class:`~ecd_opt.errors.SolverError` when the Jacobi
        integration fails (default: warn).
    model : ArmModel, optional
        Model to build them from (ignored when ``variation`` is given).

    Returns
    -------
    StaticPointAnalysis
        ``P``, ``Q``, their eigenvalues, the residual and the Jacobi verdict.
    """
    arm = two_link_arm(arm, "analyse_static_point")
    horizon = v.positive("horizon", horizon, HORIZON_MAX)
    if horizon > HORIZON_WARN:
        _log.warning("a Jacobi horizon of %g s takes roughly %.0f s to integrate",
                     horizon, horizon * SECONDS_PER_HORIZON_SECOND)
    sv = build_second_variation(model) if variation is None else variation
    extremals: tuple[StaticExtremal, ...] = ()
    if q is None or with_extremals:
        extremals = tuple(static_extremals(arm, variation=sv))
    if q is None:
        qv = extremals[0].q
    else:
        qv = np.asarray(v.vector("q", np.asarray(q, dtype=float), 2), dtype=float)
    zero = np.zeros(2)
    d = sv.at(qv, zero, zero, arm)
    en = sv.energies.call({"q": qv, "dq": zero, "p": arm.to_vector()})
    E1, E2 = float(en["E1"]), float(en["E2"])
    P, Q = d["P"], d["Q"]
    if np.linalg.cond(P) > 1e12:
        raise InputError(f"P is singular at q = ({qv[0]}, {qv[1]}): the Jacobi system is "
                         "not defined there (choose another --at point)")
    jac = jacobi_test(P, Q, (0.0, horizon), strict=strict)
    return StaticPointAnalysis(
        q=qv, E1=E1, E2=E2, ratio=E1 / E2, P=P, Q=Q,
        P_eigenvalues=np.asarray(np.linalg.eigvalsh(P), dtype=float),
        Q_eigenvalues=np.asarray(np.linalg.eigvalsh(Q), dtype=float),
        PinvQ_eigenvalues=np.linalg.eigvals(np.linalg.solve(P, Q)),
        el_residual=d["el_residual"], jacobi=jac, extremals=extremals, arm=arm,
    )
