"""Hand-typed energies of a planar chain in numpy, the independent reference of the chain
gamma and second-variation tests (never the CasADi graph).

Link ``k`` has the absolute angle ``theta_k = q_1 + ... + q_k`` and the rate ``w_k``; its
proximal joint ``J_k`` (``J_1 = 0``) moves with ``dJ_k``; its centre of mass is
``c_k = J_k + lc_k e(theta_k)`` with ``e = (cos, sin)``, ``n = (-sin, cos)``, velocity
``dJ_k + lc_k w_k n(theta_k)``; ``K_k = 1/2 m_k |v_ck|^2 + 1/2 I_k w_k^2``,
``V_k = m_k g (H + y_ck)``; ``J_{k+1} = J_k + l_k e(theta_k)``.
"""

from __future__ import annotations

import numpy as np

from ecd_opt.params import ChainParams


def energies(q, dq, arm: ChainParams):
    """``(K, V, E)`` (each ``(n,)``) of one state [J]."""
    theta, w = np.cumsum(q), np.cumsum(dq)
    J, dJ = np.zeros(2), np.zeros(2)
    K, V = [], []
    for k, link in enumerate(arm.links):
        e = np.array([np.cos(theta[k]), np.sin(theta[k])])
        nn = np.array([-np.sin(theta[k]), np.cos(theta[k])])
        c, vc = J + link.lc * e, dJ + link.lc * w[k] * nn
        K.append(0.5 * link.m * vc @ vc + 0.5 * link.I * w[k] ** 2)
        V.append(link.m * arm.g * (arm.H + c[1]))
        J, dJ = J + link.l * e, dJ + link.l * w[k] * nn
    K, V = np.array(K), np.array(V)
    return K, V, K + V


def joint_positions(q, arm: ChainParams):
    """Positions of joints ``1..n+1`` (the last is the tip), ``(n + 1, 2)`` [m]."""
    theta = np.cumsum(q)
    pts = [np.zeros(2)]
    for k, link in enumerate(arm.links):
        pts.append(pts[-1] + link.l * np.array([np.cos(theta[k]), np.sin(theta[k])]))
    return np.array(pts)


def ratio_F(q, dq, arm: ChainParams, interface: int) -> float:
    """``F = E_{i+1} / E_i``."""
    _, _, E = energies(q, dq, arm)
    return float(E[interface] / E[interface - 1])


def static_ratio(q, arm: ChainParams, interface: int) -> float:
    """``V_{i+1} / V_i``."""
    _, V, _ = energies(q, np.zeros(len(q)), arm)
    return float(V[interface] / V[interface - 1])


def fd_gradient(f, x, h=1e-6):
    """Central differences."""
    return np.array([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(x.size)])


def fd_hessian(f, x, h=1e-4):
    """Central second differences."""
    n = x.size
    H = np.zeros((n, n))
    E = np.eye(n) * h
    for i in range(n):
        for j in range(n):
            H[i, j] = (f(x + E[i] + E[j]) - f(x + E[i] - E[j]) - f(x - E[i] + E[j])
                       + f(x - E[i] - E[j])) / (4 * h * h)
    return H
