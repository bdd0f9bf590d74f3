"""Second-variation analysis of one static point of a chain: ``P``, ``Q``, Jacobi verdict.

Notation
--------
A chain of ``n`` links, interface ``i`` and its functional ``int F dt``, ``F =
E_{i+1} / E_i`` (:mod:`ecd_opt.variation.chain_variation`); a static state ``q``
[rad] with ``dq = ddq = 0``; ``P = 1/2 F_dqdq``, ``Q = 1/2 (F_qq - d/dt F_qdq)``
(``n x n``, constant along the static extremal). ``F`` depends only on the
active joints ``1..k``, ``k = i + 1``: the rows and columns of the others are
zero, ``F`` is constant along them, and Jacobi's test runs on the ``k x k``
block of the active joints on ``[0, horizon]`` [s]
(:func:`ecd_opt.variation.jacobi.jacobi_test`). A point whose Euler-Lagrange
residual ``-F_q`` exceeds :data:`~ecd_opt.variation.static_point.EL_ATOL`
[1/rad] in a component is not an extremal: its analysis has the status
``not_applicable`` and no verdict. On a chain ``P`` is indefinite at every
static extremal of an interface ``i >= 2`` (links ``i - 1`` and ``i`` are
straight or folded there, and the velocities that keep link ``i + 1`` at rest
to first order make ``h'^T P h' < 0``): Legendre's condition fails, the verdict
is ``neither``, as the unbounded ``gamma_{i+1,i}`` requires. For ``i >= 3`` the
active block of ``P`` is moreover singular there (links ``1..i-1`` can move with
links ``i`` and ``i + 1`` at rest to first order): the Jacobi system is then not
integrated and the verdict follows from Legendre's condition alone (``neither``
when ``P`` has eigenvalues of both signs, else ``inconclusive``).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _validate as v
from .._links import as_chain
from ..errors import InputError
from ..model import build_chain_model
from ..params import ArmParams, ChainParams
from ..result import ResultContract
from .chain_variation import (
    ChainSecondVariation,
    ChainStaticExtremal,
    build_chain_second_variation,
    chain_static_extremals,
)
from .jacobi import JacobiResult, jacobi_test
from .static_point import (
    DEFAULT_HORIZON,
    EL_ATOL,
    HORIZON_MAX,
    HORIZON_WARN,
    SECONDS_PER_HORIZON_SECOND,
    JacobiAtPoint,
)

__all__ = ["ChainPointAnalysis", "analyse_chain_static_point"]

_log = logging.getLogger(__name__)
#: relative eigenvalue size of ``P`` that counts as a sign
_SIGN_TOL = 1e-9


#: condition number of ``P`` above which the Jacobi system is not integrated
SINGULAR_COND = 1e12


def _legendre_only(P: NDArray[np.float64], horizon: float) -> JacobiResult:
    """The verdict of a singular ``P`` without integration: Legendre's condition.

    ``P`` with eigenvalues of both signs is neither a minimum nor a maximum (Legendre's
    necessary condition fails for both); a semidefinite singular ``P`` is inconclusive.
    """
    eig = np.linalg.eigvalsh(P)
    lo, hi = float(eig[0]), float(eig[-1])
    tol = _SIGN_TOL * max(abs(lo), abs(hi), 1e-300)
    indefinite = lo < -tol and hi > tol
    return JacobiResult(
        success=True, a=0.0, b=float(horizon), conjugate_point=None,
        message=("P is singular: the Jacobi system was not integrated; P has eigenvalues of "
                 "both signs, so Legendre's necessary condition fails" if indefinite else
                 "P is singular and semidefinite: the Jacobi system was not integrated"),
        P_definiteness="indefinite" if indefinite else "singular", P_min_eigenvalue=lo,
        P_max_eigenvalue=hi, verdict="neither" if indefinite else "inconclusive",
        t=np.array([0.0, float(horizon)]), det_sign=np.zeros(2),
        log_abs_det=np.full(2, -np.inf))


def _vec(x: NDArray[Any]) -> str:
    return "(" + ", ".join(f"{float(a):.6f}" for a in np.real(x)) + ")"


@dataclass(frozen=True, repr=False)
class ChainPointAnalysis(JacobiAtPoint, ResultContract):
    """``P``, ``Q``, the Euler-Lagrange residual and Jacobi's test at one static point.

    Attributes
    ----------
    interface : int
        Interface ``i``; the functional's integrand is ``F = E_{i+1} / E_i``.
    q : ndarray (n,)
        The analysed static state [rad].
    E_proximal, E_distal : float
        ``E_i``, ``E_{i+1}`` there [J]; ``ratio = E_i / E_{i+1}`` [-].
    P, Q : ndarray (n, n)
        Second-variation coefficients.
    active_joints : int
        ``k = i + 1``: the joints ``F`` depends on.
    P_eigenvalues, Q_eigenvalues : ndarray (k,)
        Eigenvalues of the active ``k x k`` blocks of ``P``, ``Q``.
    PinvQ_eigenvalues : ndarray (k,)
        Eigenvalues of ``P^-1 Q`` on the active block [1/s^2].
    el_residual : ndarray (n,)
        ``d/dt F_dq - F_q`` at the point (zero iff it is a static extremal).
    jacobi : JacobiResult
        Jacobi's test of the active block on ``[0, horizon]``.
    extremals : tuple of ChainStaticExtremal
        The interface's static extremals (when requested).
    arm : ChainParams
        The arm analysed.
    integrated : bool
        False when ``P`` is singular: the Jacobi system was not integrated and the
        verdict is Legendre's (``PinvQ_eigenvalues`` are NaN).
    """

    interface: int
    q: NDArray[np.float64]
    E_proximal: float
    E_distal: float
    ratio: float
    P: NDArray[np.float64]
    Q: NDArray[np.float64]
    active_joints: int
    P_eigenvalues: NDArray[np.float64]
    Q_eigenvalues: NDArray[np.float64]
    PinvQ_eigenvalues: NDArray[Any]
    el_residual: NDArray[np.float64]
    jacobi: JacobiResult
    extremals: tuple[ChainStaticExtremal, ...] = field(default=())
    arm: ChainParams | None = None
    integrated: bool = True

    _headline: ClassVar[tuple[str, ...]] = ("interface", "q", "ratio", "conjugate_point",
                                            "verdict")
    _json_properties: ClassVar[tuple[str, ...]] = ("conjugate_point", "verdict", "horizon",
                                                   "is_extremal", "n_links")

    @property
    def n_links(self) -> int:
        """Joints ``n``."""
        return int(self.q.size)

    @property
    def message(self) -> str:
        """Of the Jacobi integration, or why the test does not apply."""
        if self.is_extremal:
            return self.jacobi.message
        r = float(np.max(np.abs(self.el_residual)))
        return (f"the Jacobi test does not apply at q = {_vec(self.q)} rad: it is not a static "
                f"extremal of E{self.interface + 1}/E{self.interface} (Euler-Lagrange "
                f"residual {r:.3g} > {EL_ATOL:g} 1/rad)")

    def summary(self) -> str:
        """Readable report."""
        i, k, n = self.interface, self.active_joints, self.n_links

        def mat(M: NDArray[np.float64]) -> str:
            return "[" + ", ".join("[" + ", ".join(f"{x:.6f}" for x in row) + "]"
                                   for row in M) + "]"

        lines = [
            f"static point q = {_vec(self.q)} rad, interface {i} (F = E{i + 1}/E{i}): "
            f"E{i} = {self.E_proximal:.6g} J, E{i + 1} = {self.E_distal:.6g} J, "
            f"E{i}/E{i + 1} = {self.ratio:.9g}",
            f"P = {mat(self.P)}",
            f"Q = {mat(self.Q)}",
            *([f"joints {k + 1}..{n} do not enter E{i}, E{i + 1}: their rows of P, Q are zero "
               f"and the test runs on joints 1..{k}"] if k < n else []),
            f"eigenvalues of P: {_vec(self.P_eigenvalues)}; of Q: {_vec(self.Q_eigenvalues)}",
            f"eigenvalues of P^-1 Q: {_vec(self.PinvQ_eigenvalues)}" if self.integrated
            else "eigenvalues of P^-1 Q: not defined (P singular)",
            f"Euler-Lagrange residual {np.array2string(self.el_residual, precision=3)}",
        ]
        if not self.is_extremal:
            lines.append(f"verdict: {self.message}")
        elif self.integrated:
            lines.append(self.jacobi.summary())
        else:
            lines += [f"Jacobi test: {self.jacobi.message}", f"verdict: {self.verdict}"]
        if self.extremals:
            lines.append(f"static extremals of interface {i} (grad (V{i + 1}/V{i}) = 0):")
            for e in self.extremals:
                lines.append(f"  q = {_vec(e.q[:k])}  E{i}/E{i + 1} = {e.ratio:.9g}  "
                             f"{e.kind} of V{i + 1}/V{i}")
        return "\n".join(lines)

    def plot(self, ax: Any = None) -> Any:
        """``det h(t)`` of its Jacobi test (:meth:`JacobiResult.plot`)."""
        return self.jacobi.plot(ax=ax)


def analyse_chain_static_point(
    q: ArrayLike | None = None,
    arm: ArmParams | ChainParams | None = None,
    *,
    interface: int = 1,
    horizon: float = DEFAULT_HORIZON,
    with_extremals: bool = False,
    variation: ChainSecondVariation | None = None,
    strict: bool = False,
) -> ChainPointAnalysis:
    """Second variation of ``F = E_{i+1} / E_i`` and Jacobi's test at a static state.

    Parameters
    ----------
    q : array_like (n,), optional
        Joint angles [rad]; default the static extremal of largest ``E_i / E_{i+1}``.
    arm : ArmParams or ChainParams, optional
        The arm (default: the paper's two-link arm).
    interface : int
        Interface ``i`` in ``1..n-1``.
    horizon : float
        Jacobi interval ``[0, horizon]`` [s], in ``(0, 1000]``.
    with_extremals : bool
        Also list the interface's static extremals (always when ``q`` is ``None``).
    variation : ChainSecondVariation, optional
        Reuse built Functions (of this arm's ``n`` and ``interface``; default: built
        from :func:`ecd_opt.model.build_chain_model`).
    strict : bool
        Raise :class:`~ecd_opt.errors.SolverError` when the Jacobi integration fails.

    Returns
    -------
    ChainPointAnalysis
    """
    chain = as_chain(arm)
    n = chain.n_links
    i = v.integer("interface", interface, 1, n - 1)
    horizon = v.positive("horizon", horizon, HORIZON_MAX)
    if horizon > HORIZON_WARN:
        _log.warning("a Jacobi horizon of %g s takes roughly %.0f s to integrate",
                     horizon, horizon * SECONDS_PER_HORIZON_SECOND)
    if variation is None:
        variation = build_chain_second_variation(build_chain_model(n), i)
    if (variation.n_links, variation.interface) != (n, i):
        raise InputError(f"variation: built for {variation.n_links} links and interface "
                         f"{variation.interface}, not {n} and {i}")
    extremals: tuple[ChainStaticExtremal, ...] = ()
    if q is None or with_extremals:
        extremals = tuple(chain_static_extremals(chain, variation))
    qv = extremals[0].q if q is None else variation.vector("q", q)
    d = variation.at(qv, arm=chain)
    zero = np.zeros(n)
    en = variation.energies.call({"q": qv, "dq": zero, "p": chain.to_vector()})
    Ei, Ej = float(en[f"E{i}"]), float(en[f"E{i + 1}"])
    k = variation.active_joints
    P, Q = d["P"][:k, :k], d["Q"][:k, :k]
    singular = bool(np.linalg.cond(P) > SINGULAR_COND)
    jac = _legendre_only(P, horizon) if singular else jacobi_test(P, Q, (0.0, horizon),
                                                                    strict=strict)
    return ChainPointAnalysis(
        interface=i, q=qv, E_proximal=Ei, E_distal=Ej, ratio=Ei / Ej, P=d["P"], Q=d["Q"],
        active_joints=k, P_eigenvalues=np.asarray(np.linalg.eigvalsh(P), dtype=float),
        Q_eigenvalues=np.asarray(np.linalg.eigvalsh(Q), dtype=float),
        PinvQ_eigenvalues=(np.full(k, np.nan) if singular
                           else np.linalg.eigvals(np.linalg.solve(P, Q))),
        el_residual=d["el_residual"], jacobi=jac, extremals=extremals, arm=chain,
        integrated=not singular,
    )
