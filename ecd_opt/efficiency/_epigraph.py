"""The efficiency NLP in epigraph form, as symbolic expressions (private).

Notation
--------
``N`` quadrature nodes ``t_k = k T / N``; ``P_ik`` the electrical power of
joint ``i`` at node ``k`` [W], ``P = tau dq + R (tau / (n k))^2``, which is
the mechanical joint power ``tau dq`` when ``R = 0``; ``rho`` the
regeneration efficiency. ``s_ik`` slack variables with ``s >= 0`` and
``s >= P`` (the epigraph of ``[P]^+``).

``P`` uses the motor torque of :mod:`ecd_opt.actuator` (rigid-body torque
plus rotor inertia, friction and parallel spring). With the shared DC bus
(``beta = 1`` in the drive vector) the first slack of each node bounds the
summed power ``P_1k + P_2k`` and the second bounds 0; per axis (``beta = 0``)
each bounds its own joint's power: rows ``s_1k - P_1k - beta P_2k >= 0`` and
``s_2k - (1 - beta) P_2k >= 0``.

Decision vector ``x = (z, T, s)`` with ``s`` stored joint-major per node
(``s[2 k + i]``); with co-designed springs ``x = (z, T, s, sp)`` with
``sp = (k1, k2, kq1, kq2)`` the stiffness [N m/rad] and ``k q0`` [N m] of the
parallel springs (they replace the spring entries of the drive parameter).
Parameter vector (:data:`PARAM_LAYOUT`):
``(qAB[4], F[2], p[10], drive[19], rest_lo[2], rest_hi[2], gamma, W_scale)``
(``W_scale``, the useful work, is last).

Objective: ``E_in / W_scale`` with
``E_in = (T / N) sum_ik ((1 - rho) s_ik + rho P_ik)``. At an optimum each
``s_ik`` sits on ``max(P_ik, 0)`` whenever ``rho < 1`` (the objective pushes
``s`` down), and ``[P]^+ - rho [P]^- = (1 - rho) [P]^+ + rho P`` makes this
the exact node value of both drive models (mechanical: ``R = 0``,
``rho = 0``). The reformulation is smooth, so Ipopt's exact Hessian applies (it and the
constraint Jacobian are built from one node's derivatives,
:mod:`ecd_opt.efficiency._derivatives`);
a smoothed ``max`` would bias ``E_in`` by up to ``delta / 2`` per node and
drove Ipopt into restoration failures or iteration limits in our tests.

Constraint rows (:data:`ROW_NAMES`, in this order): ``epigraph`` (``2N``
rows ``s - P >= 0``), ``ecd_class`` (``phi12_avg``, bounded below by
``phi_min``), ``second_law`` (``phi12_avg (E1_avg - gamma E2_avg) <= 0``),
``torque`` (``2N`` rows of the motor torque), ``speed`` (``2N`` rows ``dq``),
``position`` (``2N`` rows ``q``, for joint-position limits and the elbow
branch; these three only when asked for, :data:`LIMIT_ROWS`), and only with
springs ``spring_rest`` (4 rows ``kq_i - lo_i k_i >= 0``, ``hi_i k_i - kq_i >= 0``:
the rest angle in its range, linear in ``sp``). Switching
the ECD rows off is a matter of infinite bounds, so one solver covers the
problem with and without ECD.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from .._nlp import NlpSolver
from ..averages import CycleAverages
from ..config.drive import DRIVE_INDEX, DRIVE_SIZE, drive_layout
from ..errors import InputError
from ._derivatives import constraint_jacobian, lagrangian_hessian
from .springs import InnerSpringResult, InnerSpringSolver, build_inner_spring_solver

__all__ = ["EpigraphNlp", "build_epigraph_nlp", "PARAM_LAYOUT", "ROW_NAMES", "LIMIT_ROWS",
           "with_spring"]

PARAM_LAYOUT: tuple[tuple[str, int], ...] = (
    ("qAB", 4), ("F", 2), ("p", 10), ("drive", DRIVE_SIZE), ("rest_lo", 2), ("rest_hi", 2),
    ("gamma", 1), ("W_scale", 1),
)
ROW_NAMES: tuple[str, ...] = ("epigraph", "ecd_class", "second_law", "torque", "speed",
                              "position", "spring_rest")
#: the row families only limits need (built only when asked for)
LIMIT_ROWS: tuple[str, ...] = ("torque", "speed", "position")
#: spring variables ``(k1, k2, kq1, kq2)`` appended to ``x`` when co-designed
N_SPRING = 4


@dataclass(frozen=True)
class EpigraphNlp:
    """The built efficiency NLP at ``points`` nodes and its helper Functions.

    Attributes
    ----------
    solver : NlpSolver
        Ipopt, exact Hessian, built once.
    points, n_free : int
        Nodes ``N`` and free coefficients.
    rows : dict
        Row family name -> ``slice`` into ``g``.
    node_powers : casadi.Function
        ``(z, T, par) -> P`` (``2 x N``), to initialise the slacks (with the
        spring of the drive parameter).
    springs : bool
        Whether ``x`` ends with the spring variables.
    node_motion : casadi.Function
        ``(z, T, par) -> (a, q, dq)``: motor torque without spring, angles
        and speeds at the nodes (``2 x N`` each), for the inner spring solve.
    inner : InnerSpringSolver or None
        The exact best spring of a fixed motion (with springs only).
    n_links : int
        Joints ``n``: 2 here; a chain's NLP
        (:mod:`ecd_opt.efficiency._chain_epigraph`) has ``n N`` slacks and its
        ``node_powers`` gives the ``n x N`` bus rows themselves.
    free_postures : bool
        A chain's ``x`` ends with the postures ``qAB`` (:meth:`postures_of`).
    averages : casadi.Function
        ``(x, par) -> (E_in, phi12_avg, E1_avg, E2_avg, second_law)`` at the
        nodes, for reporting and tests.
    """

    solver: NlpSolver
    points: int
    n_free: int
    rows: dict[str, slice]
    node_powers: ca.Function
    averages: ca.Function
    springs: bool = False
    node_motion: ca.Function | None = None
    inner: InnerSpringSolver | None = None
    n_links: int = 2
    free_postures: bool = False

    def best_spring(self, z: NDArray[np.float64], T: float, par: NDArray[np.float64],
                    k_max: Any, rest_range: Any) -> InnerSpringResult | None:
        """The exact best spring of the motion ``(z, T)`` at the nodes (``None`` without
        springs)."""
        if self.inner is None or self.node_motion is None:
            return None
        a, q, dq = (np.asarray(x) for x in self.node_motion(z, T, par))
        d = par[_drive_slice(self.n_links)]
        return self.inner.solve(a, q, dq, T, d, k_max, rest_range)

    def spring_seed(self, z: NDArray[np.float64], T: float, par: NDArray[np.float64],
                    k_max: Any, rest_range: Any) -> NDArray[np.float64]:
        """The exact best spring ``(k, k q0)`` of the motion ``(z, T)`` at the nodes."""
        res = self.best_spring(z, T, par, k_max, rest_range)
        return np.zeros(self.n_spring) if res is None else res.spring

    @property
    def n_spring(self) -> int:
        """Spring variables in ``x``: ``(k1..kn, kq1..kqn)`` with co-design, else none."""
        return 2 * self.n_links if self.springs else 0

    @property
    def nx(self) -> int:
        """Length of ``x = (z, T, s)`` (plus ``sp`` with springs, then free postures)."""
        return (self.n_free + 1 + self.n_links * self.points + self.n_spring
                + (2 * self.n_links if self.free_postures else 0))

    @property
    def ng(self) -> int:
        """Number of constraint rows."""
        return self.solver.ng

    def slack_start(self, z: NDArray[np.float64], T: float, par: NDArray[np.float64],
                    margin: float = 1e-3) -> NDArray[np.float64]:
        """Feasible slacks ``s = max(P, 0) + margin`` for a start ``(z, T)``."""
        P = np.asarray(self.node_powers(z, T, par))
        if self.n_links != 2:  # a chain's node_powers are its bus rows
            return np.maximum(P, 0.0).T.ravel() + margin
        beta = par[_drive_slice(2).start + DRIVE_INDEX["bus"].start]
        rows = np.vstack([P[0] + beta * P[1], (1 - beta) * P[1]])
        return np.maximum(rows, 0.0).T.ravel() + margin

    def split(self, x: NDArray[np.float64]) -> tuple[NDArray[np.float64], float,
                                                      NDArray[np.float64]]:
        """``(z, T, s)`` of a decision vector."""
        nf = self.n_free
        return x[:nf], float(x[nf]), x[nf + 1:nf + 1 + self.n_links * self.points]

    def postures_of(self, x: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """``qAB = (qA, qB)`` [rad] of a decision vector with free postures, else ``None``."""
        if not self.free_postures:
            return None
        return np.asarray(x[-2 * self.n_links:], float)

    def spring_of(self, x: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """``(k1..kn, kq1..kqn)`` of a decision vector, ``None`` without springs."""
        if not self.springs:
            return None
        i0 = self.n_free + 1 + self.n_links * self.points
        return np.asarray(x[i0:i0 + self.n_spring], float)


def with_spring(par: NDArray[np.float64], spring: Any) -> NDArray[np.float64]:
    """``par`` with the drive's spring entries set to ``spring = (k1..kn, kq1..kqn)`` (the
    parameter vector of :data:`PARAM_LAYOUT`, or of a chain of ``n`` links)."""
    sp = np.asarray(spring, float)
    n = sp.size // 2
    out = np.array(par, dtype=float)
    i = _drive_slice(n).start + drive_layout(n)[0]["spring_k"].start
    out[i:i + 2 * n] = sp
    return out


def _drive_slice(n: int) -> slice:
    """Where the drive vector sits in the parameter vector of ``n`` links: after ``qAB``
    (``2 n``), ``F`` (2) and ``p`` (``4 n + 2``), in :data:`PARAM_LAYOUT` and the chain's."""
    i0 = 2 * n + 2 + 4 * n + 2
    return slice(i0, i0 + drive_layout(n)[1])


def build_epigraph_nlp(
    averages: CycleAverages, *, ipopt_options: Mapping[str, Any] | None = None,
    springs: bool = False, families: Collection[str] | None = None,
    node_derivatives: bool = True,
) -> EpigraphNlp:
    """Build the efficiency NLP on the nodes of ``averages`` (solver built once).

    With ``springs`` the parallel springs ``(k, k q0)`` are decision variables.
    ``families`` names the optional row families (:data:`LIMIT_ROWS`) to
    include (default: all); ``epigraph``, ``ecd_class`` and ``second_law``
    (and ``spring_rest`` with springs) are always there.

    ``node_derivatives`` builds the constraint Jacobian and the Lagrangian's
    Hessian from one node's derivatives in its states
    (:mod:`ecd_opt.efficiency._derivatives`): at 64 nodes built in 0.11 s
    instead of 0.52 s, the Hessian evaluated 1.9x and the Jacobian 1.3x
    faster; at 256 nodes 0.39 s instead of 2.3 s, 2.1x and 1.5x
    (``benchmarks/bench_derivatives.py``). ``False`` lets CasADi differentiate
    the graph unrolled over the nodes (the reference the tests compare
    with). The values are the same to rounding.
    """
    wanted = set(LIMIT_ROWS if families is None else families)
    if not wanted <= set(LIMIT_ROWS):
        raise InputError(f"families: unknown row families {sorted(wanted - set(LIMIT_ROWS))}; "
                         f"allowed: {', '.join(LIMIT_ROWS)}")
    N = averages.points
    nf = averages.bmap.n_free
    z = ca.SX.sym("z", nf)
    T = ca.SX.sym("T")
    s = ca.SX.sym("s", 2 * N)
    par = ca.SX.sym("par", sum(n for _, n in PARAM_LAYOUT))
    parts: dict[str, ca.SX] = {}
    i0 = 0
    for name, n in PARAM_LAYOUT:
        parts[name] = par[i0:i0 + n]
        i0 += n
    c = averages.coefficients_expr(z, parts["qAB"])
    drive = parts["drive"]
    sp = ca.SX.sym("sp", N_SPRING)
    ks = DRIVE_INDEX["spring_k"].start
    drive_x = ca.vertcat(drive[:ks], sp) if springs else drive
    nd = dict(zip(averages.nodes.name_out(),
                  averages.nodes(c, T, parts["F"], parts["p"], drive_x)))
    P = nd["electrical_power"]  # 2 x N
    P_flat = ca.reshape(P, 2 * N, 1)  # column-major: node-major, joint fastest
    beta = drive[DRIVE_INDEX["bus"]][0]
    bus_rows = ca.vertcat(P[0, :] + beta * P[1, :], (1 - beta) * P[1, :])
    rho = drive[DRIVE_INDEX["regen"]][0]
    E_in = T / N * ca.sum1((1 - rho) * s + rho * P_flat)
    phi12 = ca.sum2(nd["phi12"]) / N
    E1 = ca.sum2(nd["E1"]) / N
    E2 = ca.sum2(nd["E2"]) / N
    second = phi12 * (E1 - parts["gamma"] * E2)
    g_parts = {
        "epigraph": s - ca.reshape(bus_rows, 2 * N, 1),
        "ecd_class": phi12,
        "second_law": second,
        "torque": ca.reshape(nd["motor_torque"], 2 * N, 1),
        "speed": ca.reshape(nd["dq"], 2 * N, 1),
        "position": ca.reshape(nd["q"], 2 * N, 1),
        "spring_rest": (ca.vertcat(sp[2:4] - parts["rest_lo"] * sp[0:2],
                                   parts["rest_hi"] * sp[0:2] - sp[2:4])
                        if springs else ca.SX(0, 1)),
    }
    rows: dict[str, slice] = {}
    j0 = 0
    names = tuple(n for n in ROW_NAMES if (n not in LIMIT_ROWS or n in wanted)
                  and (springs or n != "spring_rest"))
    for name in names:
        n = int(g_parts[name].numel())
        rows[name] = slice(j0, j0 + n)
        j0 += n
    x = ca.vertcat(z, T, s, sp) if springs else ca.vertcat(z, T, s)
    g = ca.vertcat(*(g_parts[name] for name in names))
    f = E_in / parts["W_scale"]
    hess = jac = None
    if node_derivatives:
        hess = lagrangian_hessian(averages, PARAM_LAYOUT, rows, int(x.numel()),
                                  int(g.numel()), springs, N_SPRING)
        jac = constraint_jacobian(averages, PARAM_LAYOUT, rows, int(x.numel()), springs,
                                  N_SPRING)
    solver = NlpSolver.build(x, par, f, g, ipopt_options=ipopt_options, name="efficiency",
                             hess_lag=hess, jac_g=jac)
    P_par = ca.substitute(P, sp, drive[ks:ks + N_SPRING]) if springs else P
    node_powers = ca.Function("node_powers", [z, T, par], [P_par], ["z", "T", "par"], ["P"])
    avg = ca.Function("epigraph_averages", [x, par], [E_in, phi12, E1, E2, second],
                      ["x", "par"], ["E_in", "phi12_avg", "E1_avg", "E2_avg", "second_law"])
    motion = None
    inner = None
    if springs:
        d0 = ca.vertcat(drive[:ks], ca.DM.zeros(N_SPRING))
        nd0 = dict(zip(averages.nodes.name_out(),
                       averages.nodes(c, T, parts["F"], parts["p"], d0)))
        motion = ca.Function("node_motion", [z, T, par],
                             [nd0["motor_torque"], nd0["q"], nd0["dq"]],
                             ["z", "T", "par"], ["a", "q", "dq"])
        inner = build_inner_spring_solver(N)
    return EpigraphNlp(solver=solver, points=N, n_free=nf, rows=rows,
                       node_powers=node_powers, averages=avg, springs=springs,
                       node_motion=motion, inner=inner)
