"""The constraint Jacobian and the Lagrangian's Hessian of a chain's efficiency NLP, from one
node (private).

Notation
--------
As in :mod:`ecd_opt.efficiency._chain_epigraph` (``n`` joints, ``N`` nodes, ``x = (z, T,
s)``, ``v = (z, T)``) and :mod:`ecd_opt.efficiency._derivatives` (the same construction for
two joints). Node ``k``'s states are ``y_k = (q, q', q'', T)``, ``3 n + 1`` numbers, affine
in ``v`` (``d y_k / d v`` is a constant of the basis, ``E[a, i]`` for joint ``i``'s
derivative of order ``a``: row ``n a + i`` of ``y``). With ``Phi_i = avg(phi_{i,i+1})`` and
``D = avg(E1) - gamma avg(E2)`` the Lagrangian's nonlinear part is a sum over the nodes of

``l_k = sigma T rho / (N W) sum_i P_ki - lambda_epi_k . bus(P_k) + sum_i w_i phi_ki
+ w_D D_k + lambda_tau_k . tau_m_k + lambda_speed_k . dq_k``,

``w_i = lambda_ecd_i / N`` (plus ``lambda_2 D / N`` for ``i = 1``), ``w_D = lambda_2 Phi_1 /
N``, and the second-law row adds ``lambda_2 (g_Phi1 g_D' + g_D g_Phi1')``. One node's
``hess_y l_k`` is differentiated once and mapped over the nodes, then pulled back by ``E``;
the only other entries are ``d^2 L / dT ds = sigma (1 - rho) / (N W)``. With free postures
``v = (z, T, qAB)``: the states are affine in ``qAB`` too (``c = S qAB + N_s z``, joint
``i``'s coefficients depend on ``qA_i``, ``qB_i`` only), and the four ``tip`` rows, in
``qAB`` only, are differentiated directly. With co-designed springs (the rows have
``spring_rest``) ``x = (z, T, s, sp[, qAB])``, ``sp = (k1..kn, kq1..kqn)`` enter the node
states as themselves after ``T`` (``y = (q, q', q'', T, sp)``, as for two joints) and
replace the drive's spring entries; the ``2 n`` rest-range rows are linear in ``sp``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import casadi as ca
import numpy as np

from ..averages import CycleAverages
from ..config.drive import drive_layout

__all__ = ["chain_lagrangian_hessian", "chain_constraint_jacobian"]


def _parts(par: Any, layout: tuple[tuple[str, int], ...]) -> dict[str, Any]:
    out, i0 = {}, 0
    for name, k in layout:
        out[name] = par[i0:i0 + k]
        i0 += k
    return out


def _node(averages: CycleAverages, layout: tuple[tuple[str, int], ...],
          springs: bool = False) -> dict[str, Any]:
    """One node's symbols ``y`` (with ``springs``: ``(q, q', q'', T, sp)``), ``par`` and its
    quantities (``P``, ``phi``, ``D``, ``bus``, ``tau_m``, ``dq``, ``q``)."""
    n = averages.bmap.joints
    y = ca.SX.sym("y", 3 * n + 1 + (2 * n if springs else 0))
    par = ca.SX.sym("par", sum(k for _, k in layout))
    part = _parts(par, layout)
    idx = drive_layout(n)[0]
    drive, states = part["drive"], y
    if springs:  # the springs of the states replace the drive's
        drive = ca.vertcat(drive[:idx["spring_k"].start], y[3 * n + 1:])
        states = y[:3 * n + 1]
    P, phi, E, tau_m, dq, q = ca.cse(list(averages.state_node(states, part["F"], part["p"],
                                                              drive)))
    beta = part["drive"][idx["bus"]][0]
    rest = P[1]
    for i in range(2, n):
        rest = rest + P[i]
    bus = ca.vertcat(P[0] + beta * rest, *((1 - beta) * P[i] for i in range(1, n)))
    return {"y": y, "par": par, "part": part, "P": P, "phi": phi,
            "D": E[0] - part["gamma"] * E[1], "bus": bus, "tau_m": tau_m, "dq": dq, "q": q,
            "rho": part["drive"][idx["regen"]][0]}


def _joint_columns(averages: CycleAverages) -> list[slice]:
    """The columns of ``z`` of each joint (``N_s`` is block diagonal by joint)."""
    bmap = averages.bmap
    nj, n = averages.basis.n_joint, bmap.joints
    out, start = [], 0
    for i in range(n):
        block = bmap.Ns[i * nj:(i + 1) * nj]
        cols = np.flatnonzero(np.any(block != 0, axis=0))
        stop = int(cols.max()) + 1 if cols.size else start
        if cols.size and int(cols.min()) < start:
            raise AssertionError("N_s is not block diagonal by joint")
        out.append(slice(start, stop))
        start = stop
    if start != bmap.n_free:
        raise AssertionError("N_s is not block diagonal by joint")
    return out


def _state_maps(averages: CycleAverages, free: bool = False) -> dict[tuple[int, int], ca.DM]:
    """``E[a, i]`` (``N x n_v,i``): ``d y_k[n a + i] / d v_i`` over the nodes, ``v_i`` joint
    ``i``'s free coefficients (with free postures then ``qA_i``, ``qB_i``)."""
    bmap = averages.bmap
    nj, n = averages.basis.n_joint, bmap.joints
    _, *B = averages.basis.nodes(averages.points)
    cols = _joint_columns(averages)
    out = {}
    for i in range(n):
        rows = slice(i * nj, (i + 1) * nj)
        M = bmap.Ns[rows, cols[i]]
        if free:
            M = np.hstack([M, bmap.S[rows][:, [i, n + i]]])
        for a in range(3):
            out[a, i] = ca.DM(B[a] @ M)
    return out


def _v_positions(averages: CycleAverages, nx: int, free: bool, springs: bool) -> list[int]:
    """Where each entry of ``v`` (joint by joint: ``z_i`` [, ``qA_i``, ``qB_i``]; then ``T``
    [, ``sp``]) sits in ``x = (z, T, s[, sp][, qAB])``."""
    n, nf = averages.bmap.joints, averages.bmap.n_free
    pos: list[int] = []
    for i, cols in enumerate(_joint_columns(averages)):
        pos += list(range(cols.start, cols.stop))
        if free:
            pos += [nx - 2 * n + i, nx - n + i]
    i_sp = _spring_start(averages)
    return pos + [nf] + (list(range(i_sp, i_sp + 2 * n)) if springs else [])


def _spring_start(averages: CycleAverages) -> int:
    """Where ``sp`` starts in ``x = (z, T, s, sp[, qAB])``."""
    return averages.bmap.n_free + 1 + averages.bmap.joints * averages.points


def _v(averages: CycleAverages, x: Any, springs: bool) -> Any:
    """``(z, T[, sp])`` of ``x``: the entries the node states take as themselves after ``z``."""
    nf, n = averages.bmap.n_free, averages.bmap.joints
    if not springs:
        return x[:nf + 1]
    i_sp = _spring_start(averages)
    return ca.vertcat(x[:nf + 1], x[i_sp:i_sp + 2 * n])


def _node_states(averages: CycleAverages, V: Any, qAB: Any) -> Any:
    """``Y``, ``(3 n + 1) x N``: column ``k`` is ``y_k`` (MX)."""
    N, n = averages.points, averages.bmap.joints
    nf, nj = averages.bmap.n_free, averages.basis.n_joint
    C = ca.reshape(averages.coefficients_expr(V[:nf], qAB), nj, n)
    _, B0, B1, B2 = averages.basis.nodes(N)
    states = [ca.mtimes(ca.DM(B), C).T for B in (B0, B1, B2)]
    return ca.vertcat(*states, ca.repmat(V[nf:], 1, N))


def _pull_gradient(E: dict[tuple[int, int], ca.DM], G: Any, n: int) -> Any:
    """``sum_k (d y_k / d v)' g_k`` for the node gradients ``G`` (``(3 n + 1) x N``)."""
    z = [sum(ca.mtimes(E[a, i].T, G[n * a + i, :].T) for a in range(3)) for i in range(n)]
    return ca.vertcat(*z, ca.sum2(G[3 * n:, :]))


def _pull_hessian(E: dict[tuple[int, int], ca.DM], H: Any, n: int, ny: int) -> Any:
    """``sum_k (d y_k / d v)' H_k (d y_k / d v)`` for the node Hessians ``H`` (``n_y^2 x N``,
    column ``k`` the column-major ``H_k``): ``n_v x n_v``."""
    tail = tuple(range(3 * n, ny))  # T[, sp]: in y as themselves

    def h(r: int, s: int) -> Any:
        return H[s * ny + r, :]

    stacked = {i: ca.DM(ca.vertcat(E[0, i], E[1, i], E[2, i])) for i in range(n)}
    blocks: list[list[Any]] = [[None] * n for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            n_j = E[0, j].size2()
            W = ca.vertcat(*(sum(E[b, j] * ca.repmat(h(n * a + i, n * b + j).T, 1, n_j)
                                 for b in range(3)) for a in range(3)))
            blocks[i][j] = ca.mtimes(stacked[i].T, W)
    for i in range(n):
        for j in range(i):
            blocks[i][j] = blocks[j][i].T
    zt = [ca.mtimes(stacked[i].T, ca.horzcat(*(ca.vertcat(*(h(n * a + i, t).T
                                                           for a in range(3)))
                                              for t in tail))) for i in range(n)]
    tt = ca.vertcat(*(ca.horzcat(*(ca.sum2(h(t, u)) for u in tail)) for t in tail))
    Z = ca.blockcat(blocks)
    ZT = ca.vertcat(*zt)
    return ca.blockcat([[Z, ZT], [ZT.T, tt]])


def _selection(positions: list[int], nx: int) -> ca.DM:
    """The sparse ``n_v x n_x`` matrix that places ``v`` at ``positions`` in ``x``."""
    select = np.zeros((len(positions), nx))
    select[np.arange(len(positions)), positions] = 1.0
    return ca.DM(ca.sparsify(ca.DM(select)))


def _tip_rows(n: int, layout: tuple[tuple[str, int], ...]) -> tuple[ca.Function, ca.Function]:
    """``(qAB, par) -> (g_tip, d g_tip / d qAB)`` and ``(qAB, par, lam) -> hess`` of the tip
    rows ``tip(qA) - A``, ``tip(qB) - B``."""
    qAB = ca.SX.sym("qAB", 2 * n)
    par = ca.SX.sym("par", sum(k for _, k in layout))
    part = _parts(par, layout)
    lengths = part["p"][2 * n:3 * n]

    def tip(q: ca.SX) -> ca.SX:
        th = ca.cumsum(q)
        return ca.vertcat(ca.dot(lengths, ca.cos(th)), ca.dot(lengths, ca.sin(th)))

    g = ca.vertcat(tip(qAB[:n]), tip(qAB[n:])) - part["AB"]
    lam = ca.SX.sym("lam", 4)
    H, _ = ca.hessian(ca.dot(lam, g), qAB)
    return (ca.Function("tip_rows", [qAB, par], [g, ca.jacobian(g, qAB)]),
            ca.Function("tip_hessian", [qAB, par, lam], [H]))


def chain_lagrangian_hessian(averages: CycleAverages, layout: tuple[tuple[str, int], ...],
                             rows: Mapping[str, slice], nx: int, ng: int,
                             free_postures: bool = False) -> ca.Function:
    """``(x, p, lam_f, lam_g) -> hess`` (upper triangle) of a chain NLP's Lagrangian.

    Parameters
    ----------
    averages : CycleAverages
        The NLP's nodes.
    layout : tuple of (name, size)
        The parameter layout (:func:`~ecd_opt.efficiency._chain_epigraph.chain_layout`).
    rows : mapping
        Row family -> slice of ``g``, as built.
    nx, ng : int
        Sizes of ``x`` and ``g``.
    free_postures : bool
        ``x`` ends with the postures ``qAB`` (the states are affine in them too) and
        ``g`` has the ``tip`` rows.

    Returns
    -------
    casadi.Function
        For ``nlpsol``'s ``hess_lag`` option.
    """
    N, n = averages.points, averages.bmap.joints
    nf = averages.bmap.n_free
    springs = "spring_rest" in rows
    nd = _node(averages, layout, springs)
    y, par, part = nd["y"], nd["par"], nd["part"]
    ny = int(y.numel())
    lam_e, lam_t, lam_s = (ca.SX.sym(s, n) for s in ("lam_e", "lam_t", "lam_s"))
    wt = ca.SX.sym("wt", n + 1)  # sigma, the weights of phi_1 .. phi_{n-1}, of D
    ell = (wt[0] * y[3 * n] * nd["rho"] / (N * part["W_scale"]) * ca.sum1(nd["P"])
           - ca.dot(lam_e, nd["bus"]) + ca.dot(wt[1:n], nd["phi"]) + wt[n] * nd["D"]
           + ca.dot(lam_t, nd["tau_m"]) + ca.dot(lam_s, nd["dq"]))
    H, _ = ca.hessian(ell, y)
    node_hess = ca.Function("chain_node_hessian", [y, lam_e, lam_t, lam_s, wt, par],
                            ca.cse([ca.reshape(H, ny * ny, 1), ca.gradient(nd["phi"][0], y),
                                    ca.gradient(nd["D"], y)]))
    node_value = ca.Function("chain_node_phi_D", [y, par], [nd["phi"], nd["D"]])
    hess_map = node_hess.map(N, [False, False, False, False, True, True],
                             [False, False, False])
    value_map = node_value.map(N, [False, True], [True, True])

    x = ca.MX.sym("x", nx)
    p = ca.MX.sym("p", sum(k for _, k in layout))
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", ng)
    mp = _parts(p, layout)
    qAB = x[nx - 2 * n:] if free_postures else mp["qAB"]
    Y = _node_states(averages, _v(averages, x, springs), qAB)

    def per_node(name: str) -> Any:
        sl = rows.get(name)
        return ca.reshape(lam_g[sl], n, N) if sl is not None else ca.DM.zeros(n, N)

    phi_sum, D_sum = value_map(Y, p)
    lam_c, lam_2 = lam_g[rows["ecd_class"]], lam_g[rows["second_law"]]
    first = ca.DM.zeros(n - 1)
    first[0] = 1.0
    w_phi = lam_c / N + first * (lam_2 * D_sum / N**2)
    weights = ca.vertcat(lam_f, w_phi, lam_2 * phi_sum[0] / N**2)
    H_y, gy_phi, gy_D = hess_map(Y, per_node("epigraph"), per_node("torque"),
                                 per_node("speed"), weights, p)
    E = _state_maps(averages, free_postures)
    g_phi, g_D = _pull_gradient(E, gy_phi, n) / N, _pull_gradient(E, gy_D, n) / N
    H_v = _pull_hessian(E, H_y, n, ny) + lam_2 * (ca.mtimes(g_phi, g_D.T) + ca.mtimes(g_D, g_phi.T))
    S = _selection(_v_positions(averages, nx, free_postures, springs), nx)
    T_s = np.zeros((nx, nx))  # d^2 L / dT ds: the objective's T (1 - rho) / (N W) sum(s)
    T_s[nf, nf + 1:nf + 1 + n * N] = 1.0
    rho_p = mp["drive"][drive_layout(n)[0]["regen"]][0]
    hess = (ca.triu(ca.mtimes(S.T, ca.mtimes(H_v, S)))
            + lam_f * (1 - rho_p) / (N * mp["W_scale"]) * ca.DM(ca.sparsify(ca.DM(T_s))))
    if free_postures:  # the tip rows: in qAB only
        _, tip_hess = _tip_rows(n, layout)
        Sq = _selection(list(range(nx - 2 * n, nx)), nx)
        hess = hess + ca.triu(ca.mtimes(Sq.T, ca.mtimes(tip_hess(qAB, p, lam_g[rows["tip"]]),
                                                         Sq)))
    return ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [hess],
                       ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])


def chain_constraint_jacobian(averages: CycleAverages, layout: tuple[tuple[str, int], ...],
                              rows: Mapping[str, slice], nx: int,
                              free_postures: bool = False) -> ca.Function:
    """``(x, p) -> (g, jac_g_x)`` of a chain NLP (for ``nlpsol``'s ``jac_g`` option).

    Parameters
    ----------
    averages, layout, rows, nx, free_postures
        As in :func:`chain_lagrangian_hessian`.

    Returns
    -------
    casadi.Function
    """
    N, n = averages.points, averages.bmap.joints
    nf = averages.bmap.n_free
    springs = "spring_rest" in rows
    nd = _node(averages, layout, springs)
    y, par = nd["y"], nd["par"]
    phi, D = nd["phi"], nd["D"]
    fam = ("bus", "tau_m", "dq", "q")
    node_jac = ca.Function(
        "chain_node_jacobian", [y, par],
        ca.cse([*(ca.jacobian(nd[k], y).T for k in fam), phi, D,
                *(ca.gradient(phi[i], y) for i in range(n - 1)), ca.gradient(D, y),
                *(nd[k] for k in fam)]))
    reduce = [False] * 4 + [True] * 2 + [False] * (n - 1 + 1 + 4)
    jac_map = node_jac.map(N, [False, True], reduce)
    x = ca.MX.sym("x", nx)
    p = ca.MX.sym("p", sum(k for _, k in layout))
    mp = _parts(p, layout)
    qAB = x[nx - 2 * n:] if free_postures else mp["qAB"]
    out = jac_map(_node_states(averages, _v(averages, x, springs), qAB), p)
    J = dict(zip(fam, out[0:4]))
    phi_sum, D_sum = out[4], out[5]
    gy_phi = out[6:6 + n - 1]
    gy_D = out[6 + n - 1]
    vals = dict(zip(fam, out[6 + n:]))
    E = _state_maps(averages, free_postures)
    En = {key: ca.DM(np.repeat(np.asarray(M), n, axis=0)) for key, M in E.items()}
    g_phi = [_pull_gradient(E, G, n).T / N for G in gy_phi]
    g_D = _pull_gradient(E, gy_D, n).T / N
    S = _selection(_v_positions(averages, nx, free_postures, springs), nx)

    def stacked(M: Any) -> Any:
        """The node-major rows (``n N x n_v``) of ``[J_0', ..., J_{N-1}']`` (``n_y x n N``)."""
        z = [sum(En[a, i] * ca.repmat(M[n * a + i, :].T, 1, En[a, i].size2())
                 for a in range(3)) for i in range(n)]
        return ca.horzcat(*z, M[3 * n:, :].T)

    Phi, Dm = phi_sum / N, D_sum / N
    blocks = {"epigraph": -stacked(J["bus"]), "ecd_class": ca.vertcat(*g_phi),
              "second_law": Dm * g_phi[0] + Phi[0] * g_D,
              "torque": stacked(J["tau_m"]), "speed": stacked(J["dq"]),
              "position": stacked(J["q"])}

    def flat(M: Any) -> Any:  # n x N -> node-major n N
        return ca.reshape(M, n * N, 1)

    values = {"epigraph": x[nf + 1:nf + 1 + n * N] - flat(vals["bus"]), "ecd_class": Phi,
              "second_law": Phi[0] * Dm, "torque": flat(vals["tau_m"]),
              "speed": flat(vals["dq"]), "position": flat(vals["q"])}
    if free_postures:
        tip_rows, _ = _tip_rows(n, layout)
        g_tip, J_tip = tip_rows(qAB, p)
        values["tip"] = g_tip
    if springs:
        i_sp = _spring_start(averages)
        k, kq = x[i_sp:i_sp + n], x[i_sp + n:i_sp + 2 * n]
        values["spring_rest"] = ca.vertcat(kq - mp["rest_lo"] * k, mp["rest_hi"] * k - kq)
    g_out, j_out = [], []
    for name in sorted(rows, key=lambda k: rows[k].start):
        g_out.append(values[name])
        if name == "tip":
            j_out.append(ca.horzcat(ca.MX(4, nx - 2 * n), J_tip))
            continue
        if name == "spring_rest":  # rows kq_i - lo_i k_i, then hi_i k_i - kq_i
            J_rest = ca.MX(2 * n, nx)
            for i in range(n):
                J_rest[i, i_sp + i] = -mp["rest_lo"][i]
                J_rest[i, i_sp + n + i] = 1.0
                J_rest[n + i, i_sp + i] = mp["rest_hi"][i]
                J_rest[n + i, i_sp + n + i] = -1.0
            j_out.append(J_rest)
            continue
        Jr = ca.mtimes(blocks[name], S)
        if name == "epigraph":
            eye = np.zeros((n * N, nx))
            eye[np.arange(n * N), nf + 1 + np.arange(n * N)] = 1.0
            Jr = Jr + ca.DM(ca.sparsify(ca.DM(eye)))
        j_out.append(Jr)
    return ca.Function("nlp_jac_g", [x, p], [ca.vertcat(*g_out), ca.vertcat(*j_out)],
                       ["x", "p"], ["g", "jac_g_x"])
