"""The efficiency NLP of a chain of ``n`` links in epigraph form (private).

Notation
--------
As in :mod:`ecd_opt.efficiency._epigraph`, for ``n`` joints: ``N`` nodes,
``P_ik`` the electrical power of joint ``i`` at node ``k`` [W] (the
mechanical power ``tau dq`` when ``R = 0``), ``rho`` the regeneration
efficiency, ``beta`` the bus flag, slacks ``s_ik >= 0``, ``s >= bus(P)``
stored node-major (``s[n k + i]``). The bus rows are ``P_1k + beta (P_2k +
.. + P_nk)`` and ``(1 - beta) P_ik`` for ``i >= 2``.

Decision vector ``x = (z, T, s)`` (``n N`` slacks); with co-designed springs
``x = (z, T, s, sp)``, ``sp = (k1..kn, kq1..kqn)`` (they replace the drive's
spring entries); with free postures (:mod:`ecd_opt.efficiency.postures`) ``qAB``
comes last: ``x = (z, T, s[, sp], qAB)``. Parameter vector
(:func:`chain_layout`) ``(qAB[2 n], F[2], p[4 n + 2], drive[8 n + 3], AB[4],
[rest_lo[n], rest_hi[n],] gamma, W_scale)``: its first entries are the screen's
(:func:`ecd_opt.batch.screen_params`; with free postures ``qAB`` is the start's),
``AB`` the task points, the rest ranges [rad] only with springs, ``W_scale`` (the
useful work) is last.

Constraint rows, in this order: ``epigraph`` (``n N``), ``ecd_class``
(``n - 1`` rows ``phi_{i,i+1}_avg``, one per interface, bounded below by
``phi_min_i`` or free), ``second_law`` (one row ``phi_12_avg (E1_avg -
gamma E2_avg) <= 0``: the averaged second law of the pair (2, 1), the only
pair whose sup-ratio is finite; every other pair's ``gamma`` is unbounded,
which makes its row vacuous, so it is not built), with free postures ``tip``
(4 rows ``tip(qA) - A``, ``tip(qB) - B``, equal to 0), then ``torque``,
``speed``, ``position`` (``n N`` each, only when asked for), and with springs
``spring_rest`` (``2 n`` rows ``kq_i - lo_i k_i >= 0``, ``hi_i k_i - kq_i >= 0``).

The Jacobian and the Hessian come from one node's derivatives in its ``3 n + 1``
states (:mod:`ecd_opt.efficiency._chain_derivatives`, fixed or free postures); for the
test route of two links they are CasADi's own of the graph unrolled over the nodes.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from typing import Any

import casadi as ca

from .._nlp import NlpSolver
from ..averages import CycleAverages
from ..config.drive import drive_layout
from ..errors import InputError
from ._chain_derivatives import chain_constraint_jacobian, chain_lagrangian_hessian
from ._epigraph import LIMIT_ROWS, EpigraphNlp
from .springs import build_inner_spring_solver

__all__ = ["build_chain_epigraph_nlp", "chain_layout", "CHAIN_ROW_NAMES"]

CHAIN_ROW_NAMES: tuple[str, ...] = ("epigraph", "ecd_class", "second_law", "tip", "torque",
                                    "speed", "position", "spring_rest")


def chain_layout(n: int, springs: bool = False) -> tuple[tuple[str, int], ...]:
    """The parameter layout of the chain NLP of ``n`` links (name, length); with co-designed
    ``springs`` the rest ranges ``rest_lo``, ``rest_hi`` [rad] sit before ``gamma``."""
    rest = (("rest_lo", n), ("rest_hi", n)) if springs else ()
    return (("qAB", 2 * n), ("F", 2), ("p", 4 * n + 2), ("drive", drive_layout(n)[1]),
            ("AB", 4), *rest, ("gamma", 1), ("W_scale", 1))


def build_chain_epigraph_nlp(
    averages: CycleAverages, *, ipopt_options: Mapping[str, Any] | None = None,
    families: Collection[str] | None = None, free_postures: bool = False,
    node_derivatives: bool = True, springs: bool = False,
) -> EpigraphNlp:
    """Build the efficiency NLP of a chain on the nodes of ``averages`` (solver built once).

    Parameters
    ----------
    averages : CycleAverages
        The chain's cycle averages (SX) at the NLP's nodes.
    ipopt_options : mapping, optional
        Ipopt options (without the ``ipopt.`` prefix).
    families : collection of str, optional
        The optional row families (:data:`~ecd_opt.efficiency._epigraph.LIMIT_ROWS`;
        default all).
    free_postures : bool
        The postures ``qAB`` are unknowns (``x = (z, T, s, qAB)``) with the ``tip``
        rows; else they are the parameter's ``qAB``.
    node_derivatives : bool
        With ``n >= 3``, build the Jacobian and the Hessian from one node's derivatives
        (:mod:`ecd_opt.efficiency._chain_derivatives`); ``False`` (and always with two
        links) lets CasADi differentiate the graph unrolled over the nodes. The values
        are the same to rounding.
    springs : bool
        Co-design: the parallel springs ``sp`` are unknowns with the ``spring_rest``
        rows (the parameter layout then has the rest ranges).

    Returns
    -------
    EpigraphNlp
        With ``n_links = n``; ``node_powers`` gives the ``n x N`` bus rows and
        ``averages`` ``(E_in, phi_avg (n - 1), E_avg (n), second_law)``.
    """
    wanted = set(LIMIT_ROWS if families is None else families)
    if not wanted <= set(LIMIT_ROWS):
        raise InputError(f"families: unknown row families {sorted(wanted - set(LIMIT_ROWS))}; "
                         f"allowed: {', '.join(LIMIT_ROWS)}")
    n = averages.bmap.joints
    N = averages.points
    nf = averages.bmap.n_free
    layout = chain_layout(n, springs)
    z = ca.SX.sym("z", nf)
    T = ca.SX.sym("T")
    s = ca.SX.sym("s", n * N)
    par = ca.SX.sym("par", sum(k for _, k in layout))
    parts: dict[str, ca.SX] = {}
    i0 = 0
    for name, k in layout:
        parts[name] = par[i0:i0 + k]
        i0 += k
    idx = drive_layout(n)[0]
    qAB = ca.SX.sym("qAB", 2 * n) if free_postures else parts["qAB"]
    c = averages.coefficients_expr(z, qAB)
    drive = parts["drive"]
    sp = ca.SX.sym("sp", 2 * n)
    ks = idx["spring_k"].start
    drive_x = ca.vertcat(drive[:ks], sp) if springs else drive
    nd = dict(zip(averages.nodes.name_out(),
                  averages.nodes(c, T, parts["F"], parts["p"], drive_x)))
    P = nd["electrical_power"]  # n x N
    beta = drive[idx["bus"]][0]
    rho = drive[idx["regen"]][0]
    rest = P[1, :]
    for i in range(2, n):
        rest = rest + P[i, :]
    bus = ca.vertcat(P[0, :] + beta * rest, *((1 - beta) * P[i, :] for i in range(1, n)))
    P_flat = ca.reshape(P, n * N, 1)  # column-major: node-major, joint fastest
    E_in = T / N * ca.sum1((1 - rho) * s + rho * P_flat)
    phi = ca.sum2(nd["phi"]) / N  # n - 1
    E = ca.sum2(nd["E"]) / N  # n
    second = phi[0] * (E[0] - parts["gamma"] * E[1])
    lengths = parts["p"][2 * n:3 * n]

    def tip(q: ca.SX) -> ca.SX:
        th = ca.cumsum(q)
        return ca.vertcat(ca.dot(lengths, ca.cos(th)), ca.dot(lengths, ca.sin(th)))

    g_parts = {
        "epigraph": s - ca.reshape(bus, n * N, 1),
        "ecd_class": phi,
        "second_law": second,
        "tip": ca.vertcat(tip(qAB[:n]), tip(qAB[n:])) - parts["AB"],
        "torque": ca.reshape(nd["motor_torque"], n * N, 1),
        "speed": ca.reshape(nd["dq"], n * N, 1),
        "position": ca.reshape(nd["q"], n * N, 1),
        "spring_rest": (ca.vertcat(sp[n:] - parts["rest_lo"] * sp[:n],
                                   parts["rest_hi"] * sp[:n] - sp[n:]) if springs
                        else ca.SX(0, 1)),
    }
    names = tuple(k for k in CHAIN_ROW_NAMES if (k not in LIMIT_ROWS or k in wanted)
                  and (free_postures or k != "tip") and (springs or k != "spring_rest"))
    rows: dict[str, slice] = {}
    j0 = 0
    for name in names:
        k = int(g_parts[name].numel())
        rows[name] = slice(j0, j0 + k)
        j0 += k
    x = ca.vertcat(z, T, s, *([sp] if springs else []), *([qAB] if free_postures else []))
    g = ca.vertcat(*(g_parts[name] for name in names))
    hess = jac = None
    if node_derivatives and n > 2:
        hess = chain_lagrangian_hessian(averages, layout, rows, int(x.numel()),
                                        int(g.numel()), free_postures)
        jac = chain_constraint_jacobian(averages, layout, rows, int(x.numel()), free_postures)
    solver = NlpSolver.build(x, par, E_in / parts["W_scale"], g, ipopt_options=ipopt_options,
                             name="chain_efficiency", hess_lag=hess, jac_g=jac)
    bus_par = ca.substitute(bus, qAB, parts["qAB"]) if free_postures else bus
    if springs:  # the slacks' start: the spring of the drive parameter
        bus_par = ca.substitute(bus_par, sp, drive[ks:ks + 2 * n])
    node_powers = ca.Function("node_powers", [z, T, par], [bus_par], ["z", "T", "par"], ["P"])
    avg = ca.Function("epigraph_averages", [x, par], [E_in, phi, E, second], ["x", "par"],
                      ["E_in", "phi_avg", "E_avg", "second_law"])
    motion = inner = None
    if springs:  # the motion's torque without spring, for its exact best spring
        c_par = averages.coefficients_expr(z, parts["qAB"])
        nd0 = dict(zip(averages.nodes.name_out(), averages.nodes(
            c_par, T, parts["F"], parts["p"], ca.vertcat(drive[:ks], ca.DM.zeros(2 * n)))))
        motion = ca.Function("node_motion", [z, T, par],
                             [nd0["motor_torque"], nd0["q"], nd0["dq"]],
                             ["z", "T", "par"], ["a", "q", "dq"])
        inner = build_inner_spring_solver(N, joints=n)
    return EpigraphNlp(solver=solver, points=N, n_free=nf, rows=rows, node_powers=node_powers,
                       averages=avg, n_links=n, free_postures=free_postures, springs=springs,
                       node_motion=motion, inner=inner)
