"""The constraint Jacobian and the Lagrangian's Hessian of the efficiency NLP, from one node.

(private)

Notation
--------
As in :mod:`ecd_opt.efficiency._epigraph`: decision vector ``x = (z, T, s)``
(with co-designed springs ``x = (z, T, s, sp)``), ``v = (z, T)`` (or
``(z, T, sp)``) its nonlinear part, ``N`` nodes, ``W`` the useful work
``W_scale``, ``rho`` the regeneration efficiency, ``beta`` the bus flag.
The Lagrangian is ``L = sigma f + lambda . g``.

Node ``k``'s *states* are ``y_k = (q, q', q'', T)`` (with springs ``(q, q',
q'', T, sp)``): the joint angles and their first two derivatives in the
phase ``theta = 2 pi t / T`` (:attr:`ecd_opt.averages.CycleAverages.state_node`).
They are affine in ``v``: ``q_i' = B1_k c_i`` and so on, with ``c = S qAB +
N_s z``, so ``d y_k / d v`` is a constant, ``E[a, i]`` the rows ``k`` of
``B_a N_s,i`` for joint ``i``'s derivative of order ``a`` (``N_s`` is block
diagonal by joint), and ``T`` and ``sp`` enter ``y_k`` as themselves.

Every nonlinear term of ``L`` is a sum over the nodes of one node's
quantities (``P_k``, ``phi_k``, ``E1_k``, ``E2_k``, the motor torque and
speed), except the second-law row ``Phi D`` with ``Phi = avg(phi)``,
``D = avg(E1) - gamma avg(E2)``, whose Hessian is
``lambda_2 (Phi H_D + D H_Phi + g_Phi g_D' + g_D g_Phi')``. So

``H_vv = sum_k J_k' (hess_y l_k) J_k + lambda_2 (g_Phi g_D' + g_D g_Phi')``,
``J_k = d y_k / d v``, with
``l_k = sigma T rho / (N W) (P_k1 + P_k2) - lambda_epi_k . bus(P_k)
+ (lambda_ecd + lambda_2 D) / N phi_k + lambda_2 Phi / N D_k
+ lambda_tau_k . tau_m_k + lambda_speed_k . dq_k``

(the position rows and the spring-rest rows are linear in ``x``), and the
only other entries are ``d^2 L / dT ds = sigma (1 - rho) / (N W)``. One
node's ``hess_y l_k`` (7 x 7, against 11 x 11 in ``v``: a third of the
instructions) is differentiated once, symbolically, and mapped over the
nodes; the sum over the nodes is a few products with the constant ``E``.
Building does not grow with ``N``, and at 256 nodes the Hessian evaluates
2.1x faster than CasADi's derivative of the unrolled graph, the same values
to rounding (``benchmarks/bench_derivatives.py``).

The constraint Jacobian is assembled the same way: each node row family
(``epigraph``, ``torque``, ``speed``, ``position``) is one node's ``2 x
n_y`` Jacobian in ``y``, mapped over the nodes and pulled back by ``E``
(the ``epigraph`` rows add the identity in ``s``); the ``ecd_class`` row is
``g_Phi``, the ``second_law`` row ``D g_Phi + Phi g_D``; the ``spring_rest``
rows are linear in ``sp``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..averages import STATE_NAMES, CycleAverages
from ..config.core import BASE_HARMONICS
from ..config.drive import DRIVE_INDEX

__all__ = ["lagrangian_hessian", "constraint_jacobian"]


def lagrangian_hessian(averages: CycleAverages, layout: tuple[tuple[str, int], ...],
                       rows: Mapping[str, slice], nx: int, ng: int, springs: bool,
                       n_spring: int) -> ca.Function:
    """``(x, p, lam_f, lam_g) -> hess`` (upper triangle) of the epigraph NLP's Lagrangian.

    Each node's ``l_k`` is differentiated in its states ``y_k`` (see the
    module notes), then mapped back to ``v`` by the basis.

    Parameters
    ----------
    averages : CycleAverages
        The NLP's nodes (its :attr:`~ecd_opt.averages.CycleAverages.state_node` Function).
    layout : tuple of (name, size)
        The parameter vector's layout (``PARAM_LAYOUT``).
    rows : mapping
        Row family -> slice of ``g``, as built.
    nx, ng : int
        Sizes of ``x`` and ``g``.
    springs : bool
        Whether ``x`` ends with the ``n_spring`` spring variables.
    n_spring : int
        Their number.

    Returns
    -------
    casadi.Function
        For ``nlpsol``'s ``hess_lag`` option.
    """
    N = averages.points
    nf = averages.bmap.n_free
    n_par = sum(n for _, n in layout)
    nd = _node(averages, layout, springs, n_spring)
    y, par, part, P, phi, D, bus = nd.y, nd.par, nd.part, nd.P, nd.phi, nd.D, nd.bus
    tau_m, dq = nd.tau_m, nd.dq
    ny = int(y.numel())
    lam_e, lam_t, lam_s = (ca.SX.sym(s, 2) for s in ("lam_e", "lam_t", "lam_s"))
    wt = ca.SX.sym("wt", 3)  # sigma, weight of phi_k, weight of D_k
    rho = part["drive"][DRIVE_INDEX["regen"]][0]
    ell = (wt[0] * y[_STATES] * rho / (N * part["W_scale"]) * ca.sum1(P)
           - ca.dot(lam_e, bus) + wt[1] * phi + wt[2] * D + ca.dot(lam_t, tau_m)
           + ca.dot(lam_s, dq))
    H, _ = ca.hessian(ell, y)
    node_hess = ca.Function("node_hessian", [y, lam_e, lam_t, lam_s, wt, par],
                            [ca.reshape(H, ny * ny, 1), ca.gradient(phi, y),
                             ca.gradient(D, y)])
    node_value = ca.Function("node_phi_D", [y, par], [phi, D])
    shared, mapped = True, False
    hess_map = node_hess.map(N, [mapped, mapped, mapped, mapped, shared, shared],
                             [False, False, False])
    value_map = node_value.map(N, [mapped, shared], [True, True])

    x = ca.MX.sym("x", nx)
    p = ca.MX.sym("p", n_par)
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", ng)
    mp = _parts(p, layout)
    V = ca.vertcat(x[:nf + 1], x[nx - n_spring:]) if springs else x[:nf + 1]
    Y = _node_states(averages, V, mp["qAB"])

    def per_node(name: str) -> Any:
        sl = rows.get(name)
        return ca.reshape(lam_g[sl], 2, N) if sl is not None else ca.DM.zeros(2, N)

    phi_sum, D_sum = value_map(Y, p)
    lam_ecd, lam_2 = lam_g[rows["ecd_class"]], lam_g[rows["second_law"]]
    weights = ca.vertcat(lam_f, (lam_ecd + lam_2 * D_sum / N) / N, lam_2 * phi_sum / N**2)
    H_y, gy_phi, gy_D = hess_map(Y, per_node("epigraph"), per_node("torque"),
                                 per_node("speed"), weights, p)
    E = _state_maps(averages)
    g_phi, g_D = _pull_gradient(E, gy_phi) / N, _pull_gradient(E, gy_D) / N
    pull = _pull_hessian_stacked if averages.basis.harmonics > BASE_HARMONICS else _pull_hessian
    H_v = pull(E, H_y, ny) + lam_2 * (ca.mtimes(g_phi, g_D.T)
                                               + ca.mtimes(g_D, g_phi.T))
    S = _selection(nf, nx, springs, n_spring)  # ascending: triu stays triu
    T_s = np.zeros((nx, nx))  # d^2 L / dT ds: the objective's T (1 - rho) / (N W) sum(s)
    T_s[nf, nf + 1:nf + 1 + 2 * N] = 1.0
    rho_p = mp["drive"][DRIVE_INDEX["regen"]][0]
    hess = (ca.mtimes(S.T, ca.mtimes(ca.triu(H_v), S))
            + lam_f * (1 - rho_p) / (N * mp["W_scale"]) * ca.DM(ca.sparsify(ca.DM(T_s))))
    return ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [hess],
                       ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])


def constraint_jacobian(averages: CycleAverages, layout: tuple[tuple[str, int], ...],
                        rows: Mapping[str, slice], nx: int, springs: bool,
                        n_spring: int) -> ca.Function:
    """``(x, p) -> (g, jac_g_x)`` of the epigraph NLP (for ``nlpsol``'s ``jac_g`` option).

    Parameters
    ----------
    averages, layout, rows, nx, springs, n_spring
        As in :func:`lagrangian_hessian`.

    Returns
    -------
    casadi.Function
        ``g`` and its Jacobian in ``x``.
    """
    N = averages.points
    nf = averages.bmap.n_free
    n_par = sum(n for _, n in layout)
    nd = _node(averages, layout, springs, n_spring)
    y, par = nd.y, nd.par
    phi, D, bus, tau_m, dq, q = nd.phi, nd.D, nd.bus, nd.tau_m, nd.dq, nd.q
    node_jac = ca.Function("node_jacobian", [y, par],  # transposed: mapped, they sit
                           [ca.jacobian(bus, y).T, ca.jacobian(tau_m, y).T,  # side by side
                            ca.jacobian(dq, y).T, ca.jacobian(q, y).T,
                            phi, D, ca.gradient(phi, y), ca.gradient(D, y),
                            bus, tau_m, dq, q])
    jac_map = node_jac.map(N, [False, True], [False] * 4 + [True] * 2 + [False] * 6)

    x = ca.MX.sym("x", nx)
    p = ca.MX.sym("p", n_par)
    mp = _parts(p, layout)
    V = ca.vertcat(x[:nf + 1], x[nx - n_spring:]) if springs else x[:nf + 1]
    (J_bus, J_tau, J_dq, J_q, phi_sum, D_sum, gy_phi, gy_D,
     bus_v, tau_v, dq_v, q_v) = jac_map(_node_states(averages, V, mp["qAB"]), p)
    E = _state_maps(averages)
    E2 = {key: ca.DM(np.repeat(np.asarray(M), 2, axis=0)) for key, M in E.items()}
    g_phi, g_D = _pull_gradient(E, gy_phi).T, _pull_gradient(E, gy_D).T
    S = _selection(nf, nx, springs, n_spring)

    def stacked(M: Any) -> Any:
        """The node-major rows (``2 N x n_v``) of ``[J_0', ..., J_{N-1}']`` (``n_y x 2 N``)."""
        z = [sum(E2[a, i] * ca.repmat(M[2 * a + i, :].T, 1, E2[a, i].size2())
                 for a in range(3)) for i in range(2)]
        return ca.horzcat(*z, M[_STATES:, :].T)

    Phi, Dm = phi_sum / N, D_sum / N
    blocks: dict[str, Any] = {
        "epigraph": -stacked(J_bus),
        "ecd_class": g_phi / N,
        "second_law": Dm * g_phi / N + Phi * g_D / N,
        "torque": stacked(J_tau),
        "speed": stacked(J_dq),
        "position": stacked(J_q),
    }
    ng = max(sl.stop for sl in rows.values())

    def flat(M: Any) -> Any:  # 2 x N -> node-major 2 N
        return ca.reshape(M, 2 * N, 1)

    sp = x[nx - n_spring:]
    values: dict[str, Any] = {
        "epigraph": x[nf + 1:nf + 1 + 2 * N] - flat(bus_v),
        "ecd_class": Phi,
        "second_law": Phi * Dm,
        "torque": flat(tau_v),
        "speed": flat(dq_v),
        "position": flat(q_v),
        "spring_rest": ca.vertcat(sp[2:4] - mp["rest_lo"] * sp[0:2],
                                  mp["rest_hi"] * sp[0:2] - sp[2:4]) if springs else None,
    }
    parts_out = []
    g_out = []
    for name in sorted(rows, key=lambda n: rows[n].start):
        g_out.append(values[name])
        if name == "spring_rest":
            lo, hi = mp["rest_lo"], mp["rest_hi"]
            J = ca.MX(4, nx)
            k0 = nx - n_spring
            for i in range(2):  # rows kq_i - lo_i k_i, then hi_i k_i - kq_i
                J[i, k0 + i] = -lo[i]
                J[i, k0 + 2 + i] = 1.0
                J[2 + i, k0 + i] = hi[i]
                J[2 + i, k0 + 2 + i] = -1.0
            parts_out.append(J)
            continue
        J = ca.mtimes(blocks[name], S)
        if name == "epigraph":
            eye = np.zeros((2 * N, nx))
            eye[np.arange(2 * N), nf + 1 + np.arange(2 * N)] = 1.0
            J = J + ca.DM(ca.sparsify(ca.DM(eye)))
        parts_out.append(J)
    jac = ca.vertcat(*parts_out)
    assert jac.size1() == ng
    return ca.Function("nlp_jac_g", [x, p], [ca.vertcat(*g_out), jac], ["x", "p"],
                       ["g", "jac_g_x"])


#: node states ``(q1, q2, q1', q2', q1'', q2'')`` ahead of ``T`` in ``y``: row ``2 a + i`` is
#: joint ``i``'s derivative of order ``a`` in the phase
_STATES = STATE_NAMES.index("T")


def _node_states(averages: CycleAverages, V: Any, qAB: Any) -> Any:
    """``Y``, ``n_y x N``: column ``k`` is ``y_k = (q, q', q'', T[, sp])`` at node ``k`` (MX)."""
    N = averages.points
    nf, nj = averages.bmap.n_free, averages.basis.n_joint
    C = ca.reshape(averages.coefficients_expr(V[:nf], qAB), nj, 2)
    _, B0, B1, B2 = averages.basis.nodes(N)
    states = [ca.mtimes(ca.DM(B), C).T for B in (B0, B1, B2)]
    return ca.vertcat(*states, ca.repmat(V[nf:], 1, N))


def _state_maps(averages: CycleAverages) -> dict[tuple[int, int], ca.DM]:
    """``E[a, i]`` (``N x n_z,i``): ``d y_k[2 a + i] / d z_i`` over the nodes, ``z_i`` joint
    ``i``'s free coefficients (the states are affine in ``z``; ``T`` and ``sp`` enter ``y``
    as themselves)."""
    bmap = averages.bmap
    nj = averages.basis.n_joint
    _, *B = averages.basis.nodes(averages.points)
    cols = _joint_columns(averages)
    return {(a, i): ca.DM(B[a] @ bmap.Ns[i * nj:(i + 1) * nj, cols[i]])
            for a in range(3) for i in range(2)}


def _joint_columns(averages: CycleAverages) -> tuple[slice, slice]:
    """The columns of ``z`` of each joint: ``N_s`` is block diagonal by joint, joint 1 first."""
    bmap = averages.bmap
    nj = averages.basis.n_joint
    k = int(np.flatnonzero(np.any(bmap.Ns[:nj] != 0, axis=0)).max()) + 1
    if np.any(bmap.Ns[:nj, k:] != 0) or np.any(bmap.Ns[nj:, :k] != 0):
        raise AssertionError("N_s is not block diagonal by joint")
    return slice(0, k), slice(k, bmap.n_free)


def _pull_gradient(E: dict[tuple[int, int], ca.DM], G: Any) -> Any:
    """``sum_k (d y_k / d v)' g_k`` for the node gradients ``G`` (``n_y x N``)."""
    z = [sum(ca.mtimes(E[a, i].T, G[2 * a + i, :].T) for a in range(3)) for i in range(2)]
    return ca.vertcat(*z, ca.sum2(G[_STATES:, :]))


def _pull_hessian(E: dict[tuple[int, int], ca.DM], H: Any, ny: int) -> Any:
    """``sum_k (d y_k / d v)' H_k (d y_k / d v)`` for the node Hessians ``H``
    (``n_y^2 x N``, column ``k`` the column-major ``H_k``): ``n_v x n_v``."""
    tail = range(_STATES, ny)  # T[, sp]: in y as themselves

    def h(r: int, s: int) -> Any:  # entry (r, s) at every node, 1 x N
        return H[s * ny + r, :]

    blocks: list[list[Any]] = [[None, None], [None, None]]
    for i in range(2):
        for j in range(2):
            if j < i:
                continue
            acc = 0
            for a in range(3):
                for b in range(3):
                    acc = acc + ca.mtimes(
                        (E[a, i] * ca.repmat(h(2 * a + i, 2 * b + j).T, 1, E[a, i].size2())).T,
                        E[b, j])
            blocks[i][j] = acc
    blocks[1][0] = blocks[0][1].T
    zt = [ca.horzcat(*(sum(ca.mtimes(E[a, i].T, h(2 * a + i, t).T) for a in range(3))
                       for t in tail)) for i in range(2)]
    tt = ca.vertcat(*(ca.horzcat(*(ca.sum2(h(t, u)) for u in tail)) for t in tail))
    Z = ca.blockcat(blocks)
    ZT = ca.vertcat(*zt)
    return ca.blockcat([[Z, ZT], [ZT.T, tt]])


def _pull_hessian_stacked(E: dict[tuple[int, int], ca.DM], H: Any, ny: int) -> Any:
    """:func:`_pull_hessian` with one product per joint pair instead of nine.

    ``sum_ab E[a, i]' diag(h_ab) E[b, j] = [E[0, i]; E[1, i]; E[2, i]]' [W_0; W_1; W_2]``
    with ``W_a = sum_b diag(h_ab) E[b, j]`` (elementwise): a third of the
    multiplications, for the NLPs of more than :data:`BASE_HARMONICS` harmonics
    (at the base the nine products are kept: the same values to rounding, and
    the stored results of the 4-harmonic solve stay bit for bit).
    """
    tail = range(_STATES, ny)

    def h(r: int, s: int) -> Any:  # entry (r, s) at every node, 1 x N
        return H[s * ny + r, :]

    stacked = {i: ca.DM(ca.vertcat(E[0, i], E[1, i], E[2, i])) for i in range(2)}
    blocks: list[list[Any]] = [[None, None], [None, None]]
    for i in range(2):
        for j in range(i, 2):
            n_j = E[0, j].size2()
            W = ca.vertcat(*(sum(E[b, j] * ca.repmat(h(2 * a + i, 2 * b + j).T, 1, n_j)
                                 for b in range(3)) for a in range(3)))
            blocks[i][j] = ca.mtimes(stacked[i].T, W)
    blocks[1][0] = blocks[0][1].T
    zt = [ca.mtimes(stacked[i].T, ca.horzcat(*(ca.vertcat(*(h(2 * a + i, t).T
                                                           for a in range(3)))
                                              for t in tail))) for i in range(2)]
    tt = ca.vertcat(*(ca.horzcat(*(ca.sum2(h(t, u)) for u in tail)) for t in tail))
    Z = ca.blockcat(blocks)
    ZT = ca.vertcat(*zt)
    return ca.blockcat([[Z, ZT], [ZT.T, tt]])


@dataclass(frozen=True)
class _Node:
    """One node's symbols and quantities: its states ``y = (q, q', q'', T)`` (with
    co-designed springs ``(q, q', q'', T, sp)``), the parameter vector ``par`` (split:
    ``part``), and ``P``, ``phi``, ``D = E1 - gamma E2``, ``bus`` (the epigraph rows'
    powers), ``tau_m``, ``dq``, ``q``."""

    y: ca.SX
    par: ca.SX
    part: dict[str, Any]
    P: ca.SX
    phi: ca.SX
    D: ca.SX
    bus: ca.SX
    tau_m: ca.SX
    dq: ca.SX
    q: ca.SX


def _node(averages: CycleAverages, layout: tuple[tuple[str, int], ...], springs: bool,
          n_spring: int) -> _Node:
    """The symbolic node both derivatives differentiate (springs replace the drive's)."""
    y = ca.SX.sym("y", _STATES + 1 + (n_spring if springs else 0))
    par = ca.SX.sym("par", sum(n for _, n in layout))
    part = _parts(par, layout)
    drive = part["drive"]
    if springs:
        drive = ca.vertcat(drive[:DRIVE_INDEX["spring_k"].start], y[_STATES + 1:])
    P, phi, E1, E2, tau_m, dq, q = averages.state_node(y[:_STATES + 1], part["F"], part["p"],
                                                        drive)
    beta = part["drive"][DRIVE_INDEX["bus"]][0]
    bus = ca.vertcat(P[0] + beta * P[1], (1 - beta) * P[1])
    return _Node(y=y, par=par, part=part, P=P, phi=phi, D=E1 - part["gamma"] * E2,
                 bus=bus, tau_m=tau_m, dq=dq, q=q)


def _selection(nf: int, nx: int, springs: bool, n_spring: int) -> ca.DM:
    """The sparse ``n_v x n_x`` matrix that places ``v`` at its positions in ``x``."""
    cols = list(range(nf + 1)) + (list(range(nx - n_spring, nx)) if springs else [])
    select = np.zeros((len(cols), nx))
    select[np.arange(len(cols)), cols] = 1.0
    return ca.DM(ca.sparsify(ca.DM(select)))


def _parts(par: Any, layout: tuple[tuple[str, int], ...]) -> dict[str, Any]:
    """``par`` split by ``layout`` (SX or MX slices)."""
    out = {}
    i0 = 0
    for name, n in layout:
        out[name] = par[i0:i0 + n]
        i0 += n
    return out
