"""Joint states of a Fourier trajectory at the quadrature nodes, as CasADi SX (private).

Notation
--------
Nodes ``t_k = k T / N``, ``k = 0..N-1``, phases ``theta_k = 2 pi k / N``;
``w = 2 pi / T`` [rad/s]. The full coefficients are an affine function of
the symbols ``x``: ``c = c0 + G x`` (``G = I``, ``c0 = 0`` when ``x`` is
``c`` itself; ``G = N_s``, ``c0 = S qAB`` for the free coefficients ``z``
of a task). The Fourier basis at the nodes (:meth:`ecd_opt.fourier.FourierBasis.nodes`)
depends only on ``N`` and is a constant; time derivatives are the phase
derivatives scaled by ``w`` and ``w^2``. Each joint's row is ``B c_i``.

This is the one place where the node states are built; :mod:`ecd_opt.averages`,
:mod:`ecd_opt.gamma` and :mod:`ecd_opt.batch` use it.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from .fourier import FourierBasis

__all__ = ["node_states"]

#: relative size below which a basis product is a round-off of an exact zero (paired form)
_CHOP = 1e-13


def node_states(
    basis: FourierBasis,
    points: int,
    x: ca.SX,
    T: ca.SX,
    *,
    c0: NDArray[np.float64] | None = None,
    G: NDArray[np.float64] | None = None,
    paired: bool = False,
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """``(q, dq, ddq)`` at the ``points`` nodes, each ``n x N`` SX (``n`` joints).

    Parameters
    ----------
    basis : FourierBasis
        Layout of the coefficients (joint ``i`` owns rows ``i nj .. (i+1) nj - 1``).
    points : int
        Nodes ``N``.
    x : casadi.SX
        The symbols the coefficients depend on: ``c`` itself (default) or
        the free coefficients ``z`` with ``c0`` and ``G``.
    T : casadi.SX
        Period [s].
    c0, G : ndarray, optional
        ``c = c0 + G x``; default ``c0 = 0``, ``G = I``.
    paired : bool
        Build each entry as a scalar affine expression, pairing nodes ``k``
        and ``N - k`` (they share the even and odd parts of the basis,
        ``cos(j theta_{N-k}) = cos(j theta_k)``, ``sin(j theta_{N-k}) =
        -sin(j theta_k)``; halves the products) and dropping round-off of
        exact zeros; for compiled batch kernels. ``False`` builds the
        matrix products (the NLP graphs).
    """
    nj = basis.n_joint
    _, B0, B1, B2 = basis.nodes(points)
    w = 2 * np.pi / T
    if not paired and c0 is None and G is None:
        C = ca.reshape(x, nj, basis.joints)  # column i: coefficients of joint i
        q, dq, ddq = (ca.mtimes(ca.DM(B), C).T for B in (B0, B1, B2))
        return q, w * dq, w**2 * ddq
    Gm = np.eye(basis.n_coeffs) if G is None else np.asarray(G, dtype=float)
    c0v = np.zeros(basis.n_coeffs) if c0 is None else np.asarray(c0, dtype=float)
    if not paired:
        c = ca.DM(c0v) + ca.mtimes(ca.DM(Gm), x)
        return node_states(basis, points, c, T)
    q, dq, ddq = (_paired_rows(B, Gm, c0v, nj, x) for B in (B0, B1, B2))
    return q, w * dq, w**2 * ddq


def _paired_rows(
    B: NDArray[np.float64], G: NDArray[np.float64], c0: NDArray[np.float64], nj: int, x: ca.SX
) -> ca.SX:
    """``B c`` per joint (an ``n x N`` SX) with ``c = c0 + G x``, nodes paired ``k, N - k``."""
    N = B.shape[0]
    rows = []
    for i in range(G.shape[0] // nj):
        sl = slice(i * nj, (i + 1) * nj)
        Gi, g = B @ G[sl], B @ c0[sl]
        tiny = _CHOP * max(1.0, float(np.abs(Gi).max()), float(np.abs(g).max()))
        vals: list[ca.SX] = [ca.SX(0)] * N
        vals[0] = _affine(Gi[0], g[0], x, tiny)
        if N % 2 == 0:
            vals[N // 2] = _affine(Gi[N // 2], g[N // 2], x, tiny)
        for k in range(1, (N + 1) // 2):
            even = _affine(0.5 * (Gi[k] + Gi[N - k]), 0.5 * (g[k] + g[N - k]), x, tiny)
            odd = _affine(0.5 * (Gi[k] - Gi[N - k]), 0.5 * (g[k] - g[N - k]), x, tiny)
            vals[k], vals[N - k] = even + odd, even - odd
        rows.append(ca.horzcat(*vals))
    return ca.vertcat(*rows)


def _affine(coef: NDArray[np.float64], const: float, x: ca.SX, tiny: float) -> ca.SX:
    """``const + coef . x`` as SX, dropping entries below ``tiny`` (round-off of exact zeros)."""
    acc = ca.SX(const) if abs(const) > tiny else ca.SX(0)
    for j in np.flatnonzero(np.abs(coef) > tiny):
        acc = acc + float(coef[j]) * x[int(j)]
    return acc
