"""Second variation of an interface's energy ratio in ``n`` joints; its static extremals.

Notation
--------
A chain of ``n`` links (:class:`ecd_opt.model.ChainModel`, or the two-link
:class:`~ecd_opt.model.ArmModel` for ``n = 2``); ``q, dq, ddq`` the ``n`` joint
angles [rad], velocities [rad/s] and accelerations [rad/s^2]; ``p`` the chain
vector. Interface ``i`` (``1 <= i <= n - 1``) joins links ``i`` and ``i + 1``; its
functional is ``int F dt`` with ``F = E_{i+1} / E_i`` [-] (for two links ``F =
E2 / E1``, :mod:`ecd_opt.variation.second_variation`), the link energies from
the model's ``energies`` called on SX symbols.

- ``P = 1/2 F_dqdq``, ``Q0 = 1/2 F_qq``, ``R = 1/2 F_qdq``,
  ``Q = 1/2 (F_qq - d/dt F_qdq)`` (of the symmetric part of ``F_qdq``),
  ``S = R - R^T``: each ``n x n``;
- the Euler-Lagrange residual ``d/dt F_dq - F_q`` (``n``);
- ``E_i`` and ``E_{i+1}`` depend only on the *active* joints ``1..i+1``: the rows
  and columns of the joints ``i + 2..n`` of ``P``, ``Q`` are zero and ``F`` does
  not change along them (every point is degenerate in those directions);
- static extremals: ``dq = 0`` and ``grad_q (V_{i+1} / V_i) = 0``. In absolute
  angles ``theta_k = q_1 + ... + q_k`` the gradient is zero when ``cos theta_k =
  0`` for every active link, ``2^(i+1)`` points (unless ``|l_i - lc_i| =
  lc_{i+1}``, when more exist); they are found by Newton's method from these
  and from seeded random starts, the inactive joints set to 0. Their kind
  (``minimum``, ``maximum``, ``saddle`` of ``V_{i+1} / V_i`` on the active
  joints, i.e. maximum, minimum, saddle of ``E_i / E_{i+1}``) follows from the
  eigenvalues of its Hessian there.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from .. import _validate as v
from .._links import as_chain
from ..errors import InputError
from ..model import Model
from ..params import ArmParams, ChainParams
from .second_variation import _kind, _wrap, variation_functions

__all__ = ["ChainSecondVariation", "ChainStaticExtremal", "build_chain_second_variation",
           "chain_static_extremals"]

#: a static point counts as new when farther than this from the known ones [rad]
_DEDUP_TOL = 1e-6
#: |grad (V_{i+1}/V_i)| accepted as a root [1/rad]
_ROOT_TOL = 1e-10


@dataclass(frozen=True)
class ChainSecondVariation:
    """CasADi Functions of the second variation of ``F = E_{i+1} / E_i``, built once.

    Attributes
    ----------
    n_links : int
        Joints ``n``.
    interface : int
        Interface ``i``.
    integrand : casadi.Function
        ``(q, dq, p) -> F`` [-].
    coefficients : casadi.Function
        ``(q, dq, ddq, p) -> (P, Q, R, Q0, S)``, each ``n x n``.
    euler_lagrange : casadi.Function
        ``(q, dq, ddq, p) -> d/dt F_dq - F_q`` (``n``).
    static_gradient : casadi.Function
        ``(q, p) -> grad_q (V_{i+1} / V_i)`` (``n``) [1/rad].
    static_hessian : casadi.Function
        ``(q, p) -> (V_{i+1} / V_i)_qq`` (``n x n``) [1/rad^2].
    energies : casadi.Function
        The model's ``energies``.
    """

    n_links: int
    interface: int
    integrand: ca.Function
    coefficients: ca.Function
    euler_lagrange: ca.Function
    static_gradient: ca.Function
    static_hessian: ca.Function
    energies: ca.Function

    @property
    def active_joints(self) -> int:
        """Joints ``1..i+1`` on which ``E_i`` and ``E_{i+1}`` depend."""
        return self.interface + 1

    def vector(self, name: str, x: ArrayLike | None) -> NDArray[np.float64]:
        """``x`` as an ``n``-vector named ``name`` (zeros for ``None``)."""
        if x is None:
            return np.zeros(self.n_links)
        return np.asarray(v.vector(name, np.asarray(x, dtype=float), self.n_links), dtype=float)

    def parameters(self, arm: ArmParams | ChainParams | None) -> NDArray[np.float64]:
        """The chain vector of ``arm`` (default: the paper's arm), checked against ``n``."""
        chain = as_chain(arm)
        if chain.n_links != self.n_links:
            raise InputError(f"arm: a chain of {chain.n_links} links, the functions were "
                             f"built for {self.n_links}")
        return chain.to_vector()

    def at(self, q: ArrayLike, dq: ArrayLike | None = None, ddq: ArrayLike | None = None,
           arm: ArmParams | ChainParams | None = None) -> dict[str, NDArray[np.float64]]:
        """Numeric ``P, Q, R, Q0, S`` (``n x n``) and ``el_residual`` (``n``) at one state."""
        args = (self.vector("q", q), self.vector("dq", dq), self.vector("ddq", ddq),
                self.parameters(arm))
        out = {k: np.asarray(x) for k, x in zip(("P", "Q", "R", "Q0", "S"),
                                                 self.coefficients(*args))}
        out["el_residual"] = np.asarray(self.euler_lagrange(*args)).ravel()
        return out


def build_chain_second_variation(model: Model, interface: int = 1) -> ChainSecondVariation:
    """Differentiate ``F = E_{i+1} / E_i`` of the model's energy graph.

    Parameters
    ----------
    model : ChainModel or ArmModel
        The chain's model (:func:`ecd_opt.model.build_chain_model`).
    interface : int
        Interface ``i`` in ``1..n-1``.

    Returns
    -------
    ChainSecondVariation
    """
    n = model.n_links
    i = v.integer("interface", interface, 1, n - 1)
    q, dq, ddq = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ddq", n)
    p = ca.SX.sym("p", 4 * n + 2)
    en = model.energies.call({"q": q, "dq": dq, "p": p})
    return ChainSecondVariation(
        n_links=n, interface=i, energies=model.energies,
        **variation_functions(en[f"E{i + 1}"] / en[f"E{i}"], en[f"V{i + 1}"] / en[f"V{i}"],
                              (q, dq, ddq, p)))


@dataclass(frozen=True)
class ChainStaticExtremal:
    """A static extremal of interface ``i``: ``dq = 0``, ``grad_q (V_{i+1} / V_i) = 0``.

    Attributes
    ----------
    interface : int
        Interface ``i``.
    q : ndarray (n,)
        Joint angles in ``[-pi, pi)`` [rad]; the inactive joints ``i + 2..n`` (which
        do not enter) are 0.
    active_joints : int
        ``i + 1``.
    E_proximal, E_distal : float
        ``E_i`` and ``E_{i+1}`` there [J] (potential only).
    ratio : float
        ``E_i / E_{i+1}`` [-].
    kind : {"minimum", "maximum", "saddle", "degenerate"}
        Of ``V_{i+1} / V_i`` on the active joints (a ``minimum`` is a maximum
        of ``E_i / E_{i+1}``).
    P, Q : ndarray (n, n)
        Second-variation coefficients of ``F = E_{i+1} / E_i`` there.
    hessian_eigenvalues : ndarray (i + 1,)
        Eigenvalues of ``(V_{i+1} / V_i)_qq`` on the active joints [1/rad^2].
    gradient_norm : float
        ``|grad_q (V_{i+1} / V_i)|`` (Newton residual) [1/rad].
    """

    interface: int
    q: NDArray[np.float64]
    active_joints: int
    E_proximal: float
    E_distal: float
    ratio: float
    kind: str
    P: NDArray[np.float64]
    Q: NDArray[np.float64]
    hessian_eigenvalues: NDArray[np.float64]
    gradient_norm: float

    @property
    def theta(self) -> NDArray[np.float64]:
        """Absolute link angles ``theta_k = q_1 + ... + q_k`` [rad]."""
        return np.cumsum(self.q)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"interface": self.interface, "q": self.q.tolist(),
                "active_joints": self.active_joints, "E_proximal": self.E_proximal,
                "E_distal": self.E_distal, "ratio": self.ratio, "kind": self.kind,
                "P": self.P.tolist(), "Q": self.Q.tolist(),
                "hessian_eigenvalues": self.hessian_eigenvalues.tolist(),
                "gradient_norm": self.gradient_norm}


def _candidates(k: int, starts: int, seed: int) -> list[NDArray[np.float64]]:
    """Joint angles of the active joints: every ``theta_j = +-pi/2``, then random points."""
    out = [np.diff(np.array(signs) * np.pi / 2, prepend=0.0)
           for signs in itertools.product((-1.0, 1.0), repeat=k)]
    rng = np.random.default_rng(seed)
    out += list(rng.uniform(-np.pi, np.pi, (starts, k)))
    return out


def chain_static_extremals(
    arm: ArmParams | ChainParams | None,
    variation: ChainSecondVariation,
    *,
    starts: int = 32,
    seed: int = 0,
) -> list[ChainStaticExtremal]:
    """The static extremals of interface ``i`` in one turn of the active joints.

    Newton's method (``scipy.optimize.root`` with the exact CasADi Jacobian) on
    the active joints from every ``theta_j = +-pi/2`` and ``starts`` seeded random
    points; roots are wrapped, de-duplicated and sorted by ``E_i / E_{i+1}``
    (largest first).

    Parameters
    ----------
    arm : ArmParams or ChainParams
        The arm (``n`` links, as ``variation``).
    variation : ChainSecondVariation
        Built Functions of the interface.
    starts : int
        Random starts besides the ``2^(i+1)`` closed-form points (>= 0).
    seed : int
        Seed of the random starts (>= 0).

    Returns
    -------
    list of ChainStaticExtremal
    """
    p = variation.parameters(arm)
    starts = v.integer("starts", starts, 0, 10_000)
    seed = v.integer("seed", seed, 0)
    n, k = variation.n_links, variation.active_joints

    def full(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.concatenate([x, np.zeros(n - k)])

    def fun(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(variation.static_gradient(full(x), p)).ravel()[:k]

    def jac(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(variation.static_hessian(full(x), p))[:k, :k]

    roots: list[NDArray[np.float64]] = []
    for x0 in _candidates(k, starts, seed):
        sol = scipy.optimize.root(fun, x0, jac=jac, method="hybr")
        if not sol.success or np.linalg.norm(fun(sol.x)) > _ROOT_TOL:
            continue
        r = _wrap(np.asarray(sol.x, dtype=float))
        if all(np.linalg.norm(_wrap(r - s)) > _DEDUP_TOL for s in roots):
            roots.append(r)
    out = [_extremal(variation, p, r, float(np.linalg.norm(fun(r)))) for r in roots]
    out.sort(key=lambda s: -s.ratio)
    return out


def _extremal(variation: ChainSecondVariation, p: NDArray[np.float64],
              x: NDArray[np.float64], residual: float) -> ChainStaticExtremal:
    n, k, i = variation.n_links, variation.active_joints, variation.interface
    q = np.concatenate([x, np.zeros(n - k)])
    zero = np.zeros(n)
    en = variation.energies.call({"q": q, "dq": zero, "p": p})
    Ei, Ej = float(en[f"E{i}"]), float(en[f"E{i + 1}"])
    P, Q, *_ = (np.asarray(m) for m in variation.coefficients(q, zero, zero, p))
    eig = np.linalg.eigvalsh(np.asarray(variation.static_hessian(q, p))[:k, :k])
    return ChainStaticExtremal(interface=i, q=q, active_joints=k, E_proximal=Ei, E_distal=Ej,
                               ratio=Ei / Ej, kind=_kind(eig), P=P, Q=Q,
                               hessian_eigenvalues=eig, gradient_norm=residual)
