"""Parallel springs: the exact best spring of a fixed motion, and the spring report.

Notation
--------
Joint ``i`` carries a torsion spring ``tau_s,i = -k_i (q_i - q0_i)`` [N m]
beside its motor; ``kq_i = k_i q0_i`` [N m]. ``sp = (k1, k2, kq1, kq2)`` (a chain
of ``n`` joints: ``(k1..kn, kq1..kqn)``, its bus rows those of
:mod:`ecd_opt.efficiency._chain_epigraph`). At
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
from ..config.drive import drive_layout
from ..config.springs import rest_angles
from ..evaluate import Evaluator
from ..fourier import FourierTrajectory
from ..quadrature import cycle_integral

__all__ = ["InnerSpringSolver", "InnerSpringResult", "build_inner_spring_solver",
           "spring_bounds", "feasible_spring", "best_spring", "SpringReport", "spring_report",
           "rest_angles", "spring_summary"]


@dataclass(frozen=True)
class InnerSpringResult:
    """The best spring of one motion at its nodes.

    Attributes
    ----------
    success, message
        Ipopt's verdict and ``return_status`` of the convex solve.
    spring : ndarray (2 n,)
        ``(k1..kn, kq1..kqn)`` [N m/rad, N m] (zeros if the solve failed).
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

    Decision vector ``(sp, s)``; parameters ``(a[nN], q[nN], dq[nN],
    drive[8 n + 3], rest_lo[n], rest_hi[n])`` (node data joint-fastest) for ``n = joints``.
    """

    solver: NlpSolver
    points: int
    energy: ca.Function  # (sp, a, q, dq, drive) -> node average of the drive cost [W]
    joints: int = 2

    def solve(self, a: ArrayLike, q: ArrayLike, dq: ArrayLike, T: float,
              drive: ArrayLike, k_max: ArrayLike,
              rest_range: ArrayLike) -> InnerSpringResult:
        """The best spring for node data ``a``, ``q``, ``dq`` (each ``n x N``).

        ``a`` is the motor torque without spring [N m]; ``T`` the period [s];
        ``drive`` the drive vector (its spring entries are ignored);
        ``k_max`` (n,) [N m/rad] and ``rest_range`` (n, 2) [rad] the bounds.
        """
        N, n = self.points, self.joints
        idx = drive_layout(n)[0]
        a, q, dq = (np.asarray(x, float).reshape(n, N) for x in (a, q, dq))
        d = np.asarray(drive, float).copy()
        d[idx["spring_k"]] = 0.0
        d[idx["spring_kq0"]] = 0.0
        rr = np.asarray(rest_range, float).reshape(n, 2)
        kmax = np.asarray(k_max, float)
        flat = [x.T.ravel() for x in (a, q, dq)]
        par = np.concatenate([*flat, d, rr[:, 0], rr[:, 1]])
        kq_lo = np.minimum(rr[:, 0] * kmax, 0.0)
        kq_hi = np.maximum(rr[:, 1] * kmax, 0.0)
        P0 = self._powers(np.zeros(2 * n), a, q, dq, d)
        beta = d[idx["bus"]][0]
        rows0 = np.vstack([P0[0] + beta * P0[1:].sum(axis=0) if n > 2 else
                           P0[0] + beta * P0[1], *((1 - beta) * P0[1:])])
        x0 = np.concatenate([np.zeros(2 * n), np.maximum(rows0, 0).T.ravel() + 1e-3])
        lbx = np.concatenate([np.zeros(n), kq_lo, np.zeros(n * N)])
        ubx = np.concatenate([kmax, kq_hi, np.full(n * N, np.inf)])
        o = self.solver.solve(x0, p=par, lbx=lbx, ubx=ubx, lbg=0.0, ubg=np.inf)
        sp = np.asarray(o.x[:2 * n], float)
        e = float(self.energy(sp, *flat, d)) * T
        e0 = float(self.energy(np.zeros(2 * n), *flat, d)) * T
        if not (o.success and e <= e0):  # zero stiffness is always feasible
            sp, e = np.zeros(2 * n), e0
        return InnerSpringResult(success=bool(o.success), message=o.message, spring=sp,
                                 E_in_nodes=e, E_in_rigid_nodes=e0)

    @staticmethod
    def _powers(sp: NDArray[np.float64], a: NDArray[np.float64], q: NDArray[np.float64],
                dq: NDArray[np.float64], d: NDArray[np.float64]) -> NDArray[np.float64]:
        n = sp.size // 2
        idx = drive_layout(n)[0]
        R, k, gear = d[idx["R"]], d[idx["k"]], d[idx["gear"]]
        tau = a + sp[0:n, None] * q - sp[n:2 * n, None]
        return tau * dq + R[:, None] * (tau / (gear * k)[:, None]) ** 2


def _node_cost(sp: ca.SX, a: ca.SX, q: ca.SX, dq: ca.SX, d: ca.SX,
               N: int) -> tuple[ca.SX, ca.SX]:
    """Rows ``r`` (nN, joint-fastest) and ``P`` (nN) of the drive cost at the nodes."""
    n = sp.numel() // 2
    idx = drive_layout(n)[0]
    R, k, gear = d[idx["R"]], d[idx["k"]], d[idx["gear"]]
    A, Q, DQ = (ca.reshape(x, n, N) for x in (a, q, dq))
    tau = A + ca.repmat(sp[0:n], 1, N) * Q - ca.repmat(sp[n:2 * n], 1, N)
    P = tau * DQ + ca.repmat(R / (gear * k) ** 2, 1, N) * tau**2
    beta = d[idx["bus"]][0]
    rest = P[1, :]
    for i in range(2, n):
        rest = rest + P[i, :]
    rows = ca.vertcat(P[0, :] + beta * rest, *((1 - beta) * P[i, :] for i in range(1, n)))
    return ca.reshape(rows, n * N, 1), ca.reshape(P, n * N, 1)


def build_inner_spring_solver(points: int, *, joints: int = 2,
                              ipopt_options: dict[str, Any] | None = None) -> InnerSpringSolver:
    """Build the convex best-spring program on ``points`` nodes for ``joints`` joints."""
    N, n = points, joints
    idx, size = drive_layout(n)
    sp = ca.SX.sym("sp", 2 * n)
    s = ca.SX.sym("s", n * N)
    a, q, dq = (ca.SX.sym(nm, n * N) for nm in ("a", "q", "dq"))
    d = ca.SX.sym("drive", size)
    lo, hi = ca.SX.sym("rest_lo", n), ca.SX.sym("rest_hi", n)
    rows, P = _node_cost(sp, a, q, dq, d, N)
    rho = d[idx["regen"]][0]
    f = ca.sum1((1 - rho) * s + rho * P) / N
    g = ca.vertcat(s - rows, sp[n:2 * n] - lo * sp[0:n], hi * sp[0:n] - sp[n:2 * n])
    opts = {"tol": 1e-10, "max_iter": 200}
    opts.update(ipopt_options or {})
    solver = NlpSolver.build(ca.vertcat(sp, s), ca.vertcat(a, q, dq, d, lo, hi), f, g,
                             ipopt_options=opts, name="inner_spring")
    energy = ca.Function("spring_energy", [sp, a, q, dq, d],
                         [ca.sum1((1 - rho) * ca.fmax(rows, 0) + rho * P) / N])
    return InnerSpringSolver(solver=solver, points=N, energy=energy, joints=n)


def spring_bounds(cfg: Config) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Box bounds of ``sp = (k1..kn, kq1..kqn)`` for co-design (implied by the rest range)."""
    sp = cfg.springs
    n = cfg.n_links
    kmax = np.asarray(sp.stiffness_max or (0.0,) * n, float)
    rr = np.asarray(sp.rest_range or ((0.0, 0.0),) * n, float)
    lo = np.concatenate([np.zeros(n), np.minimum(rr[:, 0] * kmax, 0.0)])
    hi = np.concatenate([kmax, np.maximum(rr[:, 1] * kmax, 0.0)])
    return lo, hi


def feasible_spring(spring: ArrayLike, rest_range: ArrayLike | None) -> NDArray[np.float64]:
    """``spring = (k1..kn, kq1..kqn)`` with each ``kq_i`` clipped into ``[lo_i k_i, hi_i k_i]``.

    The NLP holds the rest-range rows to Ipopt's constraint tolerance, so a joint whose
    stiffness sits on 0 may keep a ``kq`` of order ``1e-10`` N m: a torque without a
    spring (an unbounded rest angle). Clipped, the spring is exactly one of the box
    (``rest_range`` ``None``: as given).
    """
    sp = np.array(spring, dtype=float)
    if rest_range is None:
        return sp
    n = sp.size // 2
    rr = np.asarray(rest_range, float).reshape(n, 2)
    k = sp[:n]
    sp[n:] = np.clip(sp[n:], rr[:, 0] * k, rr[:, 1] * k)
    return sp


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
    n = cfg.n_links
    inner = build_inner_spring_solver(N, joints=n) if inner is None else inner
    idx = drive_layout(n)[0]
    d = evaluator.drive_vector(np.zeros(2 * n))
    if cfg.drive.model == "mechanical":
        d[idx["R"]] = 0.0
        d[idx["regen"]] = 0.0
    nd = dict(zip(evaluator.averages.nodes.name_out(), evaluator.averages.nodes(
        traj.c, traj.T, np.asarray(cfg.task.force), cfg.arm.to_vector(), d)))
    kmax = cfg.springs.stiffness_max or (0.0,) * n
    rr = cfg.springs.rest_range or ((0.0, 0.0),) * n
    return inner.solve(np.asarray(nd["motor_torque"]), np.asarray(nd["q"]),
                       np.asarray(nd["dq"]), traj.T, d, kmax, rr)


@dataclass(frozen=True)
class SpringReport:
    """The parallel spring of one motion, on the fine grid.

    Attributes
    ----------
    stiffness : ndarray (n,)
        ``k_i`` [N m/rad] (``n`` joints).
    rest : ndarray (n,)
        ``q0_i`` [rad] (NaN for ``k_i = 0``).
    energy_max : ndarray (n,)
        Peak stored energy ``max_t 1/2 k_i (q_i - q0_i)^2`` [J].
    torque_max : ndarray (n,)
        Peak ``|tau_s,i|`` [N m].
    net_work : ndarray (n,)
        ``oint tau_s,i dq_i dt`` [J], zero for any periodic motion.
    motor_torque_rms, motor_torque_rms_rigid : ndarray (n,)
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
    spring : array (2 n,)
        ``(k1..kn, kq1..kqn)`` [N m/rad, N m].

    Returns
    -------
    SpringReport
    """
    sp = np.asarray(spring, float)
    n = sp.size // 2
    M = evaluator.fine.points
    t = np.arange(M) * (traj.T / M)
    with_s = evaluator.motor_series(traj, t, drive_vector=evaluator.drive_vector(sp))
    rigid = evaluator.motor_series(traj, t,
                                   drive_vector=evaluator.drive_vector(np.zeros(2 * n)))
    q0 = rest_angles(sp)
    q = with_s["q"]
    energy = 0.5 * sp[0:n, None] * (q - np.nan_to_num(q0)[:, None]) ** 2
    tau_s = with_s["spring_torque"]
    E = evaluator.evaluate(traj, spring=sp).E_in
    E0 = evaluator.evaluate(traj, spring=np.zeros(2 * n)).E_in
    rms = np.sqrt(np.mean(with_s["motor_torque"] ** 2, axis=1))
    rms0 = np.sqrt(np.mean(rigid["motor_torque"] ** 2, axis=1))
    return SpringReport(
        stiffness=sp[0:n].copy(), rest=q0, energy_max=energy.max(axis=1),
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
