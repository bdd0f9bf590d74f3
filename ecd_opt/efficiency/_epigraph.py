"""The efficiency NLP in epigraph form, as symbolic expressions (private).

Notation
--------
``N`` quadrature nodes ``t_k = k T / N``; ``P_ik`` the electrical power of
joint ``i`` at node ``k`` [W], ``P = tau dq + R (tau / (n k))^2``, which is
the mechanical joint power ``tau dq`` when ``R = 0``; ``rho`` the
regeneration efficiency. ``s_ik`` slack variables with ``s >= 0`` and
``s >= P`` (the epigraph of ``[P]^+``).

Decision vector ``x = (z, T, s)`` with ``s`` stored joint-major per node
(``s[2 k + i]``). Parameter vector (:data:`PARAM_LAYOUT`):
``(qAB[4], F[2], p[10], drive[7], gamma, W_scale)``.

Objective: ``E_in / W_scale`` with
``E_in = (T / N) sum_ik ((1 - rho) s_ik + rho P_ik)``. At an optimum each
``s_ik`` sits on ``max(P_ik, 0)`` whenever ``rho < 1`` (the objective pushes
``s`` down), and ``[P]^+ - rho [P]^- = (1 - rho) [P]^+ + rho P`` makes this
the exact node value of both drive models (mechanical: ``R = 0``,
``rho = 0``). The reformulation is smooth, so Ipopt's exact Hessian applies;
a smoothed ``max`` would bias ``E_in`` by up to ``delta / 2`` per node and
drove Ipopt into restoration failures or iteration limits in our tests.

Constraint rows (:data:`ROW_NAMES`, in this order): ``epigraph`` (``2N``
rows ``s - P >= 0``), ``ecd_class`` (``phi12_avg``, bounded below by
``phi_min``), ``second_law`` (``phi12_avg (E1_avg - gamma E2_avg) <= 0``),
``torque`` (``2N`` rows ``tau``), ``speed`` (``2N`` rows ``dq``), ``position``
(``2N`` rows ``q``, for joint-position limits and the elbow branch). Switching
a row family off is a matter of infinite bounds, so one solver covers the
problem with and without ECD, with and without limits.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from .._nlp import NlpSolver
from ..averages import CycleAverages

__all__ = ["EpigraphNlp", "build_epigraph_nlp", "PARAM_LAYOUT", "ROW_NAMES"]

PARAM_LAYOUT: tuple[tuple[str, int], ...] = (
    ("qAB", 4), ("F", 2), ("p", 10), ("drive", 7), ("gamma", 1), ("W_scale", 1),
)
ROW_NAMES: tuple[str, ...] = ("epigraph", "ecd_class", "second_law", "torque", "speed",
                              "position")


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
        ``(z, T, par) -> P`` (``2 x N``), to initialise the slacks.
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

    @property
    def nx(self) -> int:
        """Length of ``x = (z, T, s)``."""
        return self.n_free + 1 + 2 * self.points

    @property
    def ng(self) -> int:
        """Number of constraint rows."""
        return self.solver.ng

    def slack_start(self, z: NDArray[np.float64], T: float, par: NDArray[np.float64],
                    margin: float = 1e-3) -> NDArray[np.float64]:
        """Feasible slacks ``s = max(P, 0) + margin`` for a start ``(z, T)``."""
        P = np.asarray(self.node_powers(z, T, par))
        return np.maximum(P, 0.0).T.ravel() + margin

    def split(self, x: NDArray[np.float64]) -> tuple[NDArray[np.float64], float,
                                                      NDArray[np.float64]]:
        """``(z, T, s)`` of a decision vector."""
        nf = self.n_free
        return x[:nf], float(x[nf]), x[nf + 1:]


def build_epigraph_nlp(
    averages: CycleAverages, *, ipopt_options: Mapping[str, Any] | None = None
) -> EpigraphNlp:
    """Build the efficiency NLP on the nodes of ``averages`` (solver built once)."""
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
    nd = dict(zip(averages.nodes.name_out(),
                  averages.nodes(c, T, parts["F"], parts["p"], parts["drive"])))
    P = nd["electrical_power"]  # 2 x N
    P_flat = ca.reshape(P, 2 * N, 1)  # column-major: node-major, joint fastest
    rho = parts["drive"][6]
    E_in = T / N * ca.sum1((1 - rho) * s + rho * P_flat)
    phi12 = ca.sum2(nd["phi12"]) / N
    E1 = ca.sum2(nd["E1"]) / N
    E2 = ca.sum2(nd["E2"]) / N
    second = phi12 * (E1 - parts["gamma"] * E2)
    g_parts = {
        "epigraph": s - P_flat,
        "ecd_class": phi12,
        "second_law": second,
        "torque": ca.reshape(nd["tau"], 2 * N, 1),
        "speed": ca.reshape(nd["dq"], 2 * N, 1),
        "position": ca.reshape(nd["q"], 2 * N, 1),
    }
    rows: dict[str, slice] = {}
    j0 = 0
    for name in ROW_NAMES:
        n = int(g_parts[name].numel())
        rows[name] = slice(j0, j0 + n)
        j0 += n
    x = ca.vertcat(z, T, s)
    g = ca.vertcat(*(g_parts[name] for name in ROW_NAMES))
    f = E_in / parts["W_scale"]
    solver = NlpSolver.build(x, par, f, g, ipopt_options=ipopt_options, name="efficiency")
    node_powers = ca.Function("node_powers", [z, T, par], [P], ["z", "T", "par"], ["P"])
    avg = ca.Function("epigraph_averages", [x, par], [E_in, phi12, E1, E2, second],
                      ["x", "par"], ["E_in", "phi12_avg", "E1_avg", "E2_avg", "second_law"])
    return EpigraphNlp(solver=solver, points=N, n_free=nf, rows=rows,
                       node_powers=node_powers, averages=avg)
