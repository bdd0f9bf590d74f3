"""Second variation of the ``1/J`` bound: ``P``, ``Q``, Euler-Lagrange residual.

Notation
--------
``q, dq, ddq`` joint angles [rad], velocities [rad/s], accelerations
[rad/s^2]; ``p`` the arm vector of :data:`ecd_opt.params.PARAM_NAMES`.
The functional is ``int F(q, dq) dt`` with the integrand ``F = E2 / E1`` [-]
(``docs/conventions.md`` section 6), the link energies coming from
:attr:`ecd_opt.model.ArmModel.energies` called on SX symbols (never re-typed).
Subscripts are partial derivatives, ``(F_q dq)_ik = d^2 F / dq_i d dq_k``.

- ``P = 1/2 F_dqdq``, ``Q0 = 1/2 F_qq``, ``R = 1/2 F_qdq`` [1/s^0 ...]: the
  second variation is ``int h'^T P h' + 2 h^T R h' + h^T Q0 h dt``.
- ``Q = 1/2 (F_qq - d/dt F_qdq)`` (the paper prints ``F_dqdq`` here, a typo;
  the ``d/dt`` by the chain rule ``d/dt M = M_q dq + M_dq ddq`` along the trajectory), with
  ``F_qdq`` symmetrised; ``S = R - R^T`` is the gyroscopic part left over
  when ``F_qdq`` is not symmetric (zero at every static point). The Jacobi
  equation is ``-(P h')' + S h' + (Q + 1/2 dS/dt) h = 0``, equivalently the
  canonical form ``(P h' + R^T h)' = R h' + Q0 h`` that :mod:`ecd_opt.variation.jacobi`
  integrates.
- Euler-Lagrange residual ``d/dt F_dq - F_q`` (2,): zero along an extremal.
- Static extremals: ``dq = 0`` and ``grad_q (V2 / V1) = 0``; their kind
  (``minimum``, ``maximum``, ``saddle`` of ``V2/V1``, i.e. maximum, minimum,
  saddle of ``E1/E2``) follows from the sign of ``Q = 1/2 (V2/V1)_qq``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from .. import _validate as v
from ..fourier import FourierTrajectory
from ..model import ArmModel, build_arm_model
from ..params import ArmParams

__all__ = ["SecondVariation", "StaticExtremal", "build_second_variation", "static_extremals"]

#: a static point counts as new when farther than this from the known ones [rad]
_DEDUP_TOL = 1e-6
#: |grad (V2/V1)| accepted as a root [1/rad]
_ROOT_TOL = 1e-10
#: relative eigenvalue size treated as zero when classifying
_ZERO_EIG = 1e-9


@dataclass(frozen=True)
class SecondVariation:
    """CasADi Functions of the second variation, built once.

    Attributes
    ----------
    integrand : casadi.Function
        ``(q, dq, p) -> F = E2 / E1`` [-].
    coefficients : casadi.Function
        ``(q, dq, ddq, p) -> (P, Q, R, Q0, S)``, each 2x2 (see the module
        docstring).
    euler_lagrange : casadi.Function
        ``(q, dq, ddq, p) -> d/dt F_dq - F_q`` (2,).
    static_gradient : casadi.Function
        ``(q, p) -> grad_q (V2 / V1)`` (2,) [1/rad].
    static_hessian : casadi.Function
        ``(q, p) -> (V2 / V1)_qq`` (2x2) [1/rad^2].
    energies : casadi.Function
        The model's ``(q, dq, p) -> (K1, K2, V1, V2, E1, E2)`` [J].
    """

    integrand: ca.Function
    coefficients: ca.Function
    euler_lagrange: ca.Function
    static_gradient: ca.Function
    static_hessian: ca.Function
    energies: ca.Function

    def at(self, q: ArrayLike, dq: ArrayLike = (0.0, 0.0), ddq: ArrayLike = (0.0, 0.0),
           arm: ArmParams | None = None) -> dict[str, NDArray[np.float64]]:
        """Numeric ``P, Q, R, Q0, S`` and ``el_residual`` at one state."""
        p = (ArmParams() if arm is None else arm).to_vector()
        args = (_vec("q", q), _vec("dq", dq), _vec("ddq", ddq), p)
        names = ("P", "Q", "R", "Q0", "S")
        out = {k: np.asarray(x) for k, x in zip(names, self.coefficients(*args))}
        out["el_residual"] = np.asarray(self.euler_lagrange(*args)).ravel()
        return out

    def along(self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike,
              arm: ArmParams | None = None) -> dict[str, NDArray[np.float64]]:
        """``P, Q, R, Q0, S`` (each ``(n, 2, 2)``) and ``el_residual`` ``(n, 2)``
        sampled along a trajectory given as ``(2, n)`` arrays."""
        p = (ArmParams() if arm is None else arm).to_vector()
        Qs, dQs, ddQs = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, dq, ddq))
        n = Qs.shape[1]
        f = self.coefficients.map(n)
        mats = [np.asarray(x).reshape(2, n, 2).transpose(1, 0, 2) for x in f(Qs, dQs, ddQs, p)]
        names = ("P", "Q", "R", "Q0", "S")
        out = dict(zip(names, mats))
        out["el_residual"] = np.asarray(self.euler_lagrange.map(n)(Qs, dQs, ddQs, p)).T
        return out

    def jacobi_coefficients(
        self, trajectory: FourierTrajectory, arm: ArmParams | None = None
    ) -> tuple[Callable[[float], NDArray[np.float64]], ...]:
        """Callables ``t -> P(t), Q0(t), R(t)`` along a periodic trajectory.

        Feed them to :func:`ecd_opt.variation.jacobi.jacobi_test` as ``P``, ``Q`` and
        ``R`` (the canonical form needs ``Q0 = 1/2 F_qq``, not ``Q``).
        """
        def coef(name: str) -> Callable[[float], NDArray[np.float64]]:
            def f(t: float) -> NDArray[np.float64]:
                q, dq, ddq = (x[:, 0] for x in trajectory.evaluate([t]))
                return self.at(q, dq, ddq, arm)[name]

            return f

        return coef("P"), coef("Q0"), coef("R")


def _vec(name: str, x: ArrayLike) -> NDArray[np.float64]:
    return np.asarray(v.vector(name, np.asarray(x, dtype=float), 2), dtype=float)


def _ddt(M: ca.SX, q: ca.SX, dq: ca.SX, ddq: ca.SX) -> ca.SX:
    """``d/dt M(q, dq) = M_q dq + M_dq ddq`` by the chain rule (any shape)."""
    flat = ca.vec(M)
    d = ca.jtimes(flat, q, dq) + ca.jtimes(flat, dq, ddq)
    return ca.reshape(d, M.size1(), M.size2())


def build_second_variation(model: ArmModel | None = None) -> SecondVariation:
    """Differentiate ``F = E2 / E1`` of the model's energy graph.

    Parameters
    ----------
    model : ArmModel, optional
        Reuse a built model.

    Returns
    -------
    SecondVariation
        CasADi Functions of ``F``, ``P``, ``Q`` and the Euler-Lagrange residual.
    """
    model = build_arm_model() if model is None else model
    q, dq, ddq = ca.SX.sym("q", 2), ca.SX.sym("dq", 2), ca.SX.sym("ddq", 2)
    p = ca.SX.sym("p", 10)
    en = model.energies.call({"q": q, "dq": dq, "p": p})
    return SecondVariation(**variation_functions(en["E2"] / en["E1"], en["V2"] / en["V1"],
                                                 (q, dq, ddq, p)),
                           energies=model.energies)


def variation_functions(F: ca.SX, potential_ratio: ca.SX,
                        qdp: tuple[ca.SX, ca.SX, ca.SX, ca.SX]) -> dict[str, ca.Function]:
    """The Functions of the second variation of ``int F dt`` (two links or a chain).

    Parameters
    ----------
    F : casadi.SX
        The integrand ``E_{i+1} / E_i`` of ``(q, dq, p)``.
    potential_ratio : casadi.SX
        ``V_{i+1} / V_i`` of ``(q, p)``, whose critical points are the static extremals.
    qdp : tuple of casadi.SX
        The symbols ``q``, ``dq``, ``ddq`` and ``p``.

    Returns
    -------
    dict
        ``integrand`` (``F``), ``coefficients`` (``P, Q, R, Q0, S``),
        ``euler_lagrange``, ``static_gradient`` and ``static_hessian``.
    """
    q, dq, ddq, p = qdp
    F_q = ca.gradient(F, q)
    F_dq = ca.gradient(F, dq)
    P = 0.5 * ca.jacobian(F_dq, dq)
    Q0 = 0.5 * ca.jacobian(F_q, q)
    R = 0.5 * ca.jacobian(F_q, dq)  # R_ik = 1/2 d^2F / dq_i d dq_k
    Rs = 0.5 * (R + R.T)
    Q = Q0 - _ddt(Rs, q, dq, ddq)
    S = R - R.T
    el = _ddt(F_dq, q, dq, ddq) - F_q
    grad = ca.gradient(potential_ratio, q)
    names = ["q", "dq", "ddq", "p"]
    return {
        "integrand": ca.Function("integrand", [q, dq, p], [F], ["q", "dq", "p"], ["F"]),
        "coefficients": ca.Function("second_variation", list(qdp), [P, Q, R, Q0, S], names,
                                    ["P", "Q", "R", "Q0", "S"]),
        "euler_lagrange": ca.Function("euler_lagrange", list(qdp), [el], names,
                                      ["residual"]),
        "static_gradient": ca.Function("static_gradient", [q, p], [grad], ["q", "p"],
                                       ["grad"]),
        "static_hessian": ca.Function("static_hessian", [q, p], [ca.jacobian(grad, q)],
                                      ["q", "p"], ["hess"]),
    }


@dataclass(frozen=True)
class StaticExtremal:
    """A static extremal ``dq = 0``, ``grad_q (V2/V1) = 0``.

    Attributes
    ----------
    q : ndarray (2,)
        Joint angles in ``[-pi, pi)`` [rad].
    E1, E2 : float
        Link energies there [J] (potential only).
    ratio : float
        ``E1 / E2`` [-].
    kind : {"minimum", "maximum", "saddle", "degenerate"}
        Kind of the point for ``V2 / V1`` (the integrand of ``1/J``): a
        ``minimum`` of ``V2/V1`` is a maximum of ``E1/E2``.
    P, Q : ndarray (2, 2)
        Second-variation coefficients at the point.
    hessian_eigenvalues : ndarray (2,)
        Eigenvalues of ``2 Q = (V2/V1)_qq`` [1/rad^2].
    gradient_norm : float
        ``|grad_q (V2/V1)|`` at the returned point (Newton residual).
    """

    q: NDArray[np.float64]
    E1: float
    E2: float
    ratio: float
    kind: str
    P: NDArray[np.float64]
    Q: NDArray[np.float64]
    hessian_eigenvalues: NDArray[np.float64]
    gradient_norm: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"q": self.q.tolist(), "E1": self.E1, "E2": self.E2, "ratio": self.ratio,
                "kind": self.kind, "P": self.P.tolist(),
                "Q": self.Q.tolist(), "hessian_eigenvalues": self.hessian_eigenvalues.tolist(),
                "gradient_norm": self.gradient_norm}


def _kind(eig: NDArray[np.float64]) -> str:
    scale = max(float(np.max(np.abs(eig))), 1e-300)
    if np.any(np.abs(eig) <= _ZERO_EIG * scale):
        return "degenerate"
    if np.all(eig > 0):
        return "minimum"
    if np.all(eig < 0):
        return "maximum"
    return "saddle"


def _wrap(q: NDArray[np.float64]) -> NDArray[np.float64]:
    w = (q + np.pi) % (2 * np.pi) - np.pi
    w[np.isclose(w, np.pi, atol=1e-12, rtol=0.0)] = -np.pi
    return w


def static_extremals(
    arm: ArmParams | None = None,
    *,
    variation: SecondVariation | None = None,
    model: ArmModel | None = None,
    grid: int = 12,
) -> list[StaticExtremal]:
    """All static points ``grad_q (V2/V1) = 0`` in one turn of both joints.

    Newton's method (``scipy.optimize.root`` with the exact CasADi Jacobian)
    from a ``grid x grid`` lattice of starts over ``[-pi, pi)^2``; roots are
    wrapped, de-duplicated and sorted by ``E1/E2`` (largest first).

    Parameters
    ----------
    arm : ArmParams, optional
        Arm parameters (default: the paper's).
    variation : SecondVariation, optional
        Reuse built Functions.
    model : ArmModel, optional
        Model to build them from (ignored when ``variation`` is given).
    grid : int
        Starts per joint (>= 2).

    Returns
    -------
    list of StaticExtremal
        Sorted by ``E1/E2``, largest first, each classified.
    """
    arm = ArmParams() if arm is None else arm
    sv = build_second_variation(model) if variation is None else variation
    grid = v.integer("grid", grid, 2, 200)
    p = arm.to_vector()

    def fun(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(sv.static_gradient(x, p)).ravel()

    def jac(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(sv.static_hessian(x, p))

    roots: list[NDArray[np.float64]] = []
    axis = -np.pi + 2 * np.pi * (np.arange(grid) + 0.5) / grid
    for a in axis:
        for b in axis:
            sol = scipy.optimize.root(fun, np.array([a, b]), jac=jac, method="hybr")
            if not sol.success or np.linalg.norm(fun(sol.x)) > _ROOT_TOL:
                continue
            r = _wrap(np.asarray(sol.x, dtype=float))
            if all(np.linalg.norm(_wrap(r - s)) > _DEDUP_TOL for s in roots):
                roots.append(r)
    zero = np.zeros(2)
    out: list[StaticExtremal] = []
    for r in roots:
        en = sv.energies.call({"q": r, "dq": zero, "p": p})
        E1, E2 = float(en["E1"]), float(en["E2"])
        pq = sv.at(r, zero, zero, arm)
        eig = np.linalg.eigvalsh(np.asarray(sv.static_hessian(r, p)))
        out.append(StaticExtremal(q=r, E1=E1, E2=E2, ratio=E1 / E2, kind=_kind(eig),
                                  P=pq["P"], Q=pq["Q"], hessian_eigenvalues=eig,
                                  gradient_norm=float(np.linalg.norm(fun(r)))))
    out.sort(key=lambda s: -s.ratio)
    return out

