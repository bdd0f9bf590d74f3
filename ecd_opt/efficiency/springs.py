"""Parallel springs: the exact best spring of a fixed motion, and the spring report.

Notation
--------
Joint ``i`` carries a torsion spring ``tau_s,i = -k_i (q_i - q0_i)`` [N m]
beside its motor; ``kq_i = k_i q0_i`` [N m]. ``sp = (k1, k2, kq1, kq2)``. At
the ``N`` nodes ``t_j`` of a fixed motion the motor torque is affine in ``sp``:
``tau_m,ij = a_ij + k_i q_ij - kq_i``, with ``a`` the motor torque without
spring (:mod:`ecd_opt.actuator`). The drive power
``P_ij = tau_m,ij dq_ij + R_i (tau_m,ij / (n_i k_i))^2`` is then a convex
quadratic in ``sp`` (linear when ``R = 0``), and so is the node input energy

    E_in = (T / N) sum_j [(1 - rho) ([r_1j]^+ + [r_2j]^+) + rho (P_1j + P_2j)]

with ``r_1j = P_1j + beta P_2j``, ``r_2j = (1 - beta) P_2j`` (``beta = 1`` for
the shared bus, 0 per axis), since ``[.]^+`` of a convex function is convex
and ``rho <= 1``. The feasible set ``0 <= k_i <= k_max,i``, ``lo_i k_i <= kq_i
<= hi_i k_i`` (the rest angle in its range) is a polyhedron. So the best
spring of a motion is a small convex program (:class:`InnerSpringSolver`,
epigraph slacks for ``[.]^+``, solved by Ipopt to its global optimum); the
efficiency NLP seeds its spring variables with it, and the global screen
uses it to give each candidate motion its best spring.

:func:`spring_report` gives the spring of an optimum: stiffness, rest
angle, its torque and stored energy ``V_s = 1/2 k (q - q0)^2`` [J] over the
cycle, its net work per cycle (zero: ``tau_s dq = -dV_s/dt``), and the motor
torque with and without it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._nlp import NlpSolver
from ..config.core import Config
from ..config.drive import DRIVE_INDEX, DRIVE_SIZE
from ..config.springs import rest_angles
from ..evaluate import Evaluator
from ..fourier import FourierTrajectory
from ..quadrature import cycle_integral

__all__ = ["InnerSpringSolver", "InnerSpringResult", "build_inner_spring_solver",
           "spring_bounds", "best_spring", "SpringReport", "spring_report", "rest_angles",
           "spring_summary"]


@dataclass(frozen=True)
class InnerSpringResult:
    """The best spring of one motion at its nodes.

    Attributes
    ----------
    success, message
        Ipopt's verdict and ``return_status`` of the convex solve.
    spring : ndarray (4,)
        ``(k1, k2, kq1, kq2)`` [N m/rad, N m] (zeros if the solve failed).
    E_in_nodes, E_in_rigid_nodes : float
        Node input energy per cycle with and without the spring [J].
    """

    success: bool
    message: str
    spring: NDArray[np.float64]
    E_in_nodes: float
    E_in_rigid_nodes: float


@dataclass(frozen=True)
class InnerSpringSolver:
    """The convex best-spring program on ``points`` nodes, built once.

    Decision vector ``(sp, s)``; parameters ``(a[2N], q[2N], dq[2N],
    drive[19], rest_lo[2], rest_hi[2])`` (node data joint-fastest).
    """

    solver: NlpSolver
    points: int
    energy: ca.Function  # (sp, a, q, dq, drive) -> node average of the drive cost [W]

    def solve(self, a: ArrayLike, q: ArrayLike, dq: ArrayLike, T: float,
              drive: ArrayLike, k_max: ArrayLike,
              rest_range: ArrayLike) -> InnerSpringResult:
        """The best spring for node data ``a``, ``q``, ``dq`` (each ``2 x N``).

        ``a`` is the motor torque without spring [N m]; ``T`` the period [s];
        ``drive`` the drive vector (its spring entries are ignored);
        ``k_max`` (2,) [N m/rad] and ``rest_range`` (2, 2) [rad] the bounds.
        """
        N = self.points
        a, q, dq = (np.asarray(x, float).reshape(2, N) for x in (a, q, dq))
        d = np.asarray(drive, float).copy()
        d[DRIVE_INDEX["spring_k"]] = 0.0
        d[DRIVE_INDEX["spring_kq0"]] = 0.0
        rr = np.asarray(rest_range, float).reshape(2, 2)
        kmax = np.asarray(k_max, float)
        flat = [x.T.ravel() for x in (a, q, dq)]
        par = np.concatenate([*flat, d, rr[:, 0], rr[:, 1]])
        kq_lo = np.minimum(rr[:, 0] * kmax, 0.0)
        kq_hi = np.maximum(rr[:, 1] * kmax, 0.0)
        P0 = self._powers(np.zeros(4), a, q, dq, d)
        beta = d[DRIVE_INDEX["bus"]][0]
        rows0 = np.vstack([P0[0] + beta * P0[1], (1 - beta) * P0[1]])
        x0 = np.concatenate([np.zeros(4), np.maximum(rows0, 0).T.ravel() + 1e-3])
        lbx = np.concatenate([[0.0, 0.0], kq_lo, np.zeros(2 * N)])
        ubx = np.concatenate([kmax, kq_hi, np.full(2 * N, np.inf)])
        o = self.solver.solve(x0, p=par, lbx=lbx, ubx=ubx, lbg=0.0, ubg=np.inf)
        sp = np.asarray(o.x[:4], float)
        e = float(self.energy(sp, *flat, d)) * T
        e0 = float(self.energy(np.zeros(4), *flat, d)) * T
        if not (o.success and e <= e0):  # zero stiffness is always feasible
            sp, e = np.zeros(4), e0
        return InnerSpringResult(success=bool(o.success), message=o.message, spring=sp,
                                 E_in_nodes=e, E_in_rigid_nodes=e0)

    @staticmethod
    def _powers(sp: NDArray[np.float64], a: NDArray[np.float64], q: NDArray[np.float64],
                dq: NDArray[np.float64], d: NDArray[np.float64]) -> NDArray[np.float64]:
        R, k, n = d[DRIVE_INDEX["R"]], d[DRIVE_INDEX["k"]], d[DRIVE_INDEX["gear"]]
        tau = a + sp[0:2, None] * q - sp[2:4, None]
        return tau * dq + R[:, None] * (tau / (n * k)[:, None]) ** 2


def _node_cost(sp: ca.SX, a: ca.SX, q: ca.SX, dq: ca.SX, d: ca.SX,
               N: int) -> tuple[ca.SX, ca.SX]:
    """Rows ``r`` (2N, joint-fastest) and ``P`` (2N) of the drive cost at the nodes."""
    R, k, n = d[DRIVE_INDEX["R"]], d[DRIVE_INDEX["k"]], d[DRIVE_INDEX["gear"]]
    A, Q, DQ = (ca.reshape(x, 2, N) for x in (a, q, dq))
    tau = A + ca.repmat(sp[0:2], 1, N) * Q - ca.repmat(sp[2:4], 1, N)
    P = tau * DQ + ca.repmat(R / (n * k) ** 2, 1, N) * tau**2
    beta = d[DRIVE_INDEX["bus"]][0]
    rows = ca.vertcat(P[0, :] + beta * P[1, :], (1 - beta) * P[1, :])
    return ca.reshape(rows, 2 * N, 1), ca.reshape(P, 2 * N, 1)


def build_inner_spring_solver(points: int, *,
                              ipopt_options: dict[str, Any] | None = None) -> InnerSpringSolver:
    """Build the convex best-spring program on ``points`` nodes."""
    N = points
    sp = ca.SX.sym("sp", 4)
    s = ca.SX.sym("s", 2 * N)
    a, q, dq = (ca.SX.sym(nm, 2 * N) for nm in ("a", "q", "dq"))
    d = ca.SX.sym("drive", DRIVE_SIZE)
    lo, hi = ca.SX.sym("rest_lo", 2), ca.SX.sym("rest_hi", 2)
    rows, P = _node_cost(sp, a, q, dq, d, N)
    rho = d[DRIVE_INDEX["regen"]][0]
    f = ca.sum1((1 - rho) * s + rho * P) / N
    g = ca.vertcat(s - rows, sp[2:4] - lo * sp[0:2], hi * sp[0:2] - sp[2:4])
    opts = {"tol": 1e-10, "max_iter": 200}
    opts.update(ipopt_options or {})
    solver = NlpSolver.build(ca.vertcat(sp, s), ca.vertcat(a, q, dq, d, lo, hi), f, g,
                             ipopt_options=opts, name="inner_spring")
    energy = ca.Function("spring_energy", [sp, a, q, dq, d],
                         [ca.sum1((1 - rho) * ca.fmax(rows, 0) + rho * P) / N])
    return InnerSpringSolver(solver=solver, points=N, energy=energy)


def spring_bounds(cfg: Config) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Box bounds of ``sp = (k1, k2, kq1, kq2)`` for co-design (implied by the rest range)."""
    sp = cfg.springs
    kmax = np.asarray(sp.stiffness_max or (0.0, 0.0), float)
    rr = np.asarray(sp.rest_range or ((0.0, 0.0), (0.0, 0.0)), float)
    lo = np.concatenate([[0.0, 0.0], np.minimum(rr[:, 0] * kmax, 0.0)])
    hi = np.concatenate([kmax, np.maximum(rr[:, 1] * kmax, 0.0)])
    return lo, hi


def best_spring(evaluator: Evaluator, traj: FourierTrajectory,
                inner: InnerSpringSolver | None = None) -> InnerSpringResult:
    """The best spring (within the config's ``[springs]`` co-design bounds) of a motion.

    Parameters
    ----------
    evaluator : Evaluator
        Its config gives task, arm, drive and the ``[springs]`` bounds; the
        program is solved at its ``N`` nodes.
    traj : FourierTrajectory
        The fixed motion.
    inner : InnerSpringSolver, optional
        A built solver for ``N`` nodes (built when absent).

    Returns
    -------
    InnerSpringResult
    """
    cfg = evaluator.config
    N = evaluator.averages.points
    inner = build_inner_spring_solver(N) if inner is None else inner
    d = evaluator.drive_vector(np.zeros(4))
    if cfg.drive.model == "mechanical":
        d[DRIVE_INDEX["R"]] = 0.0
        d[DRIVE_INDEX["regen"]] = 0.0
    nd = dict(zip(evaluator.averages.nodes.name_out(), evaluator.averages.nodes(
        traj.c, traj.T, np.asarray(cfg.task.force), cfg.arm.to_vector(), d)))
    kmax = cfg.springs.stiffness_max or (0.0, 0.0)
    rr = cfg.springs.rest_range or ((0.0, 0.0), (0.0, 0.0))
    return inner.solve(np.asarray(nd["motor_torque"]), np.asarray(nd["q"]),
                       np.asarray(nd["dq"]), traj.T, d, kmax, rr)


@dataclass(frozen=True)
class SpringReport:
    """The parallel spring of one motion, on the fine grid.

    Attributes
    ----------
    stiffness : ndarray (2,)
        ``k_i`` [N m/rad].
    rest : ndarray (2,)
        ``q0_i`` [rad] (NaN for ``k_i = 0``).
    energy_max : ndarray (2,)
        Peak stored energy ``max_t 1/2 k_i (q_i - q0_i)^2`` [J].
    torque_max : ndarray (2,)
        Peak ``|tau_s,i|`` [N m].
    net_work : ndarray (2,)
        ``oint tau_s,i dq_i dt`` [J], zero for any periodic motion.
    motor_torque_rms, motor_torque_rms_rigid : ndarray (2,)
        RMS motor torque with and without the spring [N m].
    E_in, E_in_rigid_motion : float
        Input energy per cycle [J] with the spring, and of the same motion
        without it.
    series : dict
        Fine-grid ``t`` [s], ``spring_torque``, ``spring_energy``,
        ``motor_torque``, ``motor_torque_rigid`` (each ``2 x M``).
    """

    stiffness: NDArray[np.float64]
    rest: NDArray[np.float64]
    energy_max: NDArray[np.float64]
    torque_max: NDArray[np.float64]
    net_work: NDArray[np.float64]
    motor_torque_rms: NDArray[np.float64]
    motor_torque_rms_rigid: NDArray[np.float64]
    E_in: float
    E_in_rigid_motion: float
    series: dict[str, NDArray[np.float64]] = field(default_factory=dict, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (without the series)."""
        out: dict[str, Any] = {}
        for name in ("stiffness", "rest", "energy_max", "torque_max", "net_work",
                     "motor_torque_rms", "motor_torque_rms_rigid"):
            out[name] = [None if not np.isfinite(x) else float(x) for x in getattr(self, name)]
        out["E_in"] = self.E_in
        out["E_in_rigid_motion"] = self.E_in_rigid_motion
        return out


def spring_report(evaluator: Evaluator, traj: FourierTrajectory,
                  spring: ArrayLike) -> SpringReport:
    """Spring torque, stored energy and motor torque with and without it (fine grid).

    Parameters
    ----------
    evaluator : Evaluator
        Gives the drive, task and fine grid.
    traj : FourierTrajectory
        The motion.
    spring : array (4,)
        ``(k1, k2, kq1, kq2)`` [N m/rad, N m].

    Returns
    -------
    SpringReport
    """
    sp = np.asarray(spring, float)
    M = evaluator.fine.points
    t = np.arange(M) * (traj.T / M)
    with_s = evaluator.motor_series(traj, t, drive_vector=evaluator.drive_vector(sp))
    rigid = evaluator.motor_series(traj, t, drive_vector=evaluator.drive_vector(np.zeros(4)))
    q0 = rest_angles(sp)
    q = with_s["q"]
    energy = 0.5 * sp[0:2, None] * (q - np.nan_to_num(q0)[:, None]) ** 2
    tau_s = with_s["spring_torque"]
    E = evaluator.evaluate(traj, spring=sp).E_in
    E0 = evaluator.evaluate(traj, spring=np.zeros(4)).E_in
    rms = np.sqrt(np.mean(with_s["motor_torque"] ** 2, axis=1))
    rms0 = np.sqrt(np.mean(rigid["motor_torque"] ** 2, axis=1))
    return SpringReport(
        stiffness=sp[0:2].copy(), rest=q0, energy_max=energy.max(axis=1),
        torque_max=np.abs(tau_s).max(axis=1),
        net_work=cycle_integral(tau_s * with_s["dq"], traj.T),
        motor_torque_rms=rms, motor_torque_rms_rigid=rms0, E_in=float(E),
        E_in_rigid_motion=float(E0),
        series={"t": np.asarray(t, dtype=np.float64), "spring_torque": tau_s,
                "spring_energy": energy,
                "motor_torque": with_s["motor_torque"],
                "motor_torque_rigid": rigid["motor_torque"]},
    )


def spring_summary(report: SpringReport, mode: str, with_spring: Any,
                   rigid: Any | None) -> dict[str, Any]:
    """The spring, its energy and torque, and the saving against the rigid arm's optimum.

    ``with_spring`` and ``rigid`` are :class:`~ecd_opt.efficiency.problem.EfficiencyResult`
    of the same task with and without springs. ``saving = 1 - E_in / E_in_rigid``
    [-] is NaN (``null`` in JSON) unless both optima are verified.
    """
    out = {"mode": mode, **report.to_dict()}
    both = rigid is not None and bool(with_spring.success and rigid.success)
    out["rigid_optimum"] = (None if rigid is None else
                            {"success": rigid.success, "eta": rigid.eta, "E_in": rigid.E_in,
                             "T": rigid.T})
    out["eta"] = with_spring.eta
    out["eta_rigid"] = rigid.eta if rigid is not None else float("nan")
    out["saving"] = (1.0 - with_spring.E_in / rigid.E_in if both and rigid is not None
                     else float("nan"))
    return out
