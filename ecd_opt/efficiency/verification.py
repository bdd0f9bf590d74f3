"""Fine-grid verification of an efficiency optimum.

Notation
--------
``N`` the NLP's quadrature nodes; the fine grid has ``M = fine_factor *
N_config`` nodes. ``eta_nodes`` is the efficiency the NLP saw at its nodes,
``eta_fine`` the one recomputed on the fine grid with the exact positive
part of the piecewise-linear power (:mod:`ecd_opt.quadrature`). ``phi12_avg``
[W], ``E1_avg``, ``E2_avg`` [J] cycle averages; ``gamma`` [-] the weight of
the second-law inequality ``phi12_avg (E1_avg - gamma E2_avg) <= 0``.

An optimiser on ``N`` nodes can exploit the gaps between nodes (power
positive between nodes, not at them). The check therefore recomputes every
reported figure and constraint on the fine grid and passes only if

- the 8 boundary conditions hold to ``boundary_tol`` (1e-10),
- the input energy agrees on the problem's energy scale:
  ``|E_in,nodes - E_in,fine| <= eta_rtol * max(E_in,nodes, W_out)``
  (:func:`energy_gap`; for ``eta <= 1`` this is the relative check
  ``|eta_nodes - eta_fine| <= eta_rtol * eta_fine``),
- the ECD class and second-law inequality hold to ``avg_atol`` (if imposed),
- motor-torque and speed limits hold on the fine grid up to a relative
  ``eta_rtol`` overshoot (they are imposed at the nodes only), and
  joint-position bounds up to ``eta_rtol max(1, |bound|)`` rad.

Why the energy scale: a near-free motion (springs carry the arm, the drive
supplies ``E_in`` far below ``W_out``) has a tiny ``E_in``, and a relative
check of it compares the node rule's error against almost nothing (a gap
of 2.4e-5 J on ``E_in = 0.016 J`` is 1.5e-3 relative at any node count).
Measured against ``W_out``, the check states that ``1 / eta = E_in /
W_out`` is known to ``eta_rtol``: relative when ``E_in >= W_out``,
absolute below. ``eta`` itself is always the fine-grid figure.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from .._repr import RoundedRepr
from ..config.core import BASE_HARMONICS
from ..evaluate import CycleEvaluation, Evaluator
from ..fourier import FourierTrajectory
from ..result import ResultContract
from ..status import SolveStatus

__all__ = ["Check", "VerificationReport", "verify_solution", "high_harmonic_share",
           "energy_gap", "BOUNDARY_TOL", "AVG_ATOL"]

#: largest accepted residual of the boundary conditions [rad, rad/s]
BOUNDARY_TOL = 1e-10
#: absolute tolerance of the averaged constraints [W] and [W J]
AVG_ATOL = 1e-6
#: the checks of node limits (one per joint: ``torque_1``, ...), which more nodes can fix
_REFINABLE = ("torque_", "speed_", "q_min_", "q_max_")


@dataclass(frozen=True, repr=False)
class Check(RoundedRepr):
    """One verified condition: ``value`` against ``bound`` (``kind`` is ``<=`` or ``>=``).

    ``slack`` is ``bound - value`` for ``<=`` and ``value - bound`` for ``>=``
    (non-negative when satisfied, before tolerance).
    """

    name: str
    value: float
    bound: float
    kind: str
    tolerance: float
    ok: bool

    @property
    def slack(self) -> float:
        """Distance to the bound, positive inside."""
        return self.bound - self.value if self.kind == "<=" else self.value - self.bound

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"name": self.name, "value": self.value, "bound": self.bound, "kind": self.kind,
                "tolerance": self.tolerance, "slack": self.slack, "ok": self.ok}


def _check(name: str, value: float, kind: str, bound: float, tol: float) -> Check:
    ok = value <= bound + tol if kind == "<=" else value >= bound - tol
    return Check(name=name, value=float(value), bound=float(bound), kind=kind,
                 tolerance=float(tol), ok=bool(ok))


@dataclass(frozen=True, repr=False)
class VerificationReport(ResultContract):
    """Outcome of :func:`verify_solution`.

    Attributes
    ----------
    success : bool
        Every check holds (also as ``passed``); ``status`` is ``SOLVED`` or
        ``UNVERIFIED``, ``message`` names the failed checks.
    eta_nodes, eta_fine : float
        Efficiency at the NLP nodes and on the fine grid [-].
    eta_rel_diff : float
        ``|eta_nodes - eta_fine| / eta_fine`` (equal to
        ``|E_in,nodes - E_in,fine| / E_in,nodes``).
    energy_gap : float
        ``|E_in,nodes - E_in,fine| / max(E_in,nodes, W_out)``
        (:func:`energy_gap`): the value of the check ``eta_nodes_vs_fine``.
    evaluation : CycleEvaluation
        The fine-grid figures (``E_in``, ``eta``, averages, net works).
    second_law : float
        ``phi12_avg (E1_avg - gamma E2_avg)`` [W J] on the fine grid.
    max_abs_tau, max_abs_speed : tuple of float
        Fine-grid peaks of ``|tau_i|`` [N m] and ``|dq_i|`` [rad/s], one per joint.
    q_range : tuple of (float, float)
        Fine-grid ``(min, max)`` of each joint angle [rad].
    torque_high_share : float
        Share of the motor torques' power above :data:`BASE_HARMONICS`
        harmonics (:func:`high_harmonic_share`): the smoothness figure.
    checks : tuple of Check
        All checks in order.
    fine_points : int
        Nodes of the fine grid.
    """

    success: bool
    eta_nodes: float
    eta_fine: float
    eta_rel_diff: float
    evaluation: CycleEvaluation
    second_law: float
    max_abs_tau: tuple[float, ...]
    max_abs_speed: tuple[float, ...]
    checks: tuple[Check, ...]
    fine_points: int
    q_range: tuple[tuple[float, float], ...] = ((0.0, 0.0), (0.0, 0.0))
    torque_high_share: float = float("nan")
    energy_gap: float = float("nan")

    _headline: ClassVar[tuple[str, ...]] = ("eta_nodes", "eta_fine", "eta_rel_diff",
                                            "second_law", "failures", "fine_points")
    _json_properties: ClassVar[tuple[str, ...]] = ("failures",)

    @property
    def passed(self) -> bool:
        """Every check holds (:attr:`success`)."""
        return self.success

    @property
    def status(self) -> SolveStatus:
        """``SOLVED`` when every check holds, else ``UNVERIFIED``."""
        return SolveStatus.SOLVED if self.success else SolveStatus.UNVERIFIED

    @property
    def message(self) -> str:
        """Which checks failed, in words."""
        if self.success:
            return f"all {len(self.checks)} checks hold on {self.fine_points} nodes"
        return f"failed checks: {', '.join(self.failures)}"

    @property
    def stats(self) -> dict[str, Any]:
        """``fine_points`` and the number of checks."""
        return {"fine_points": self.fine_points, "checks": len(self.checks)}

    @property
    def failures(self) -> tuple[str, ...]:
        """Names of the failed checks."""
        return tuple(c.name for c in self.checks if not c.ok)

    @property
    def resolved(self) -> bool:
        """The relative gap ``eta_rel_diff`` is within the check's tolerance ``eta_rtol``.

        Always so for a verified motion with ``eta <= 1``; a near-free motion
        can pass on the energy scale (:func:`energy_gap`) with a larger
        relative gap, which more nodes may or may not close.
        """
        tol = next((c.tolerance for c in self.checks if c.name == "eta_nodes_vs_fine"), 0.0)
        return bool(self.eta_rel_diff <= tol)

    @property
    def needs_refinement(self) -> bool:
        """True when only node-resolution checks failed (eta or limits between nodes), or
        when every check holds but the relative gap of ``eta`` is not :attr:`resolved`."""
        if not self.failures:
            return not self.resolved
        return all(f == "eta_nodes_vs_fine" or f.startswith(_REFINABLE) for f in self.failures)


def verify_solution(
    evaluator: Evaluator,
    traj: FourierTrajectory,
    *,
    eta_nodes: float,
    ecd: bool,
    phi_min: Any,
    gamma: float,
    tau_max: tuple[float, ...] | None = None,
    speed_max: tuple[float, ...] | None = None,
    q_min: Any = None,
    q_max: Any = None,
    eta_rtol: float = 1e-3,
    boundary_tol: float = BOUNDARY_TOL,
    avg_atol: float = AVG_ATOL,
    spring: Any = None,
) -> VerificationReport:
    """Recompute an optimum on the evaluator's fine grid and check it.

    Parameters
    ----------
    evaluator : Evaluator
        Its config gives the task, force, arm and drive; its ``fine``
        averages give the grid.
    traj : FourierTrajectory
        The optimum.
    eta_nodes : float
        The NLP's own efficiency at its nodes [-].
    ecd : bool
        Whether the ECD class and second-law constraints were imposed.
    phi_min, gamma : float
        Their bounds [W] and weight [-]; for a chain ``phi_min`` is one bound per
        interface (``-inf``: free, not checked), checked as ``ecd_class_12``,
        ``ecd_class_23``, ..., and the second law is that of the pair (2, 1).
    tau_max, speed_max : pair of float, optional
        Node limits [N m], [rad/s] that were imposed.
    q_min, q_max : pair of float, optional
        Joint-position bounds [rad] that were imposed (infinite entries are
        not checked).
    eta_rtol : float
        Accepted relative node-vs-fine difference of ``eta`` and relative
        overshoot of the limits between nodes.
    boundary_tol, avg_atol : float
        Tolerances of the boundary conditions and the averaged constraints.
    spring : array (4,), optional
        Parallel springs ``(k1, k2, kq1, kq2)`` of the optimum (default: the
        config's fixed spring).

    Returns
    -------
    VerificationReport
    """
    ev = evaluator.evaluate(traj, spring=spring)
    cfg = evaluator.config
    nd = dict(zip(evaluator.fine.nodes.name_out(), evaluator.fine.nodes(
        traj.c, traj.T, np.asarray(cfg.task.force), cfg.arm.to_vector(),
        evaluator.drive_vector(spring))))
    tau, dq, q = np.asarray(nd["motor_torque"]), np.asarray(nd["dq"]), np.asarray(nd["q"])
    q_lo, q_hi = q.min(axis=1), q.max(axis=1)
    max_tau = np.max(np.abs(tau), axis=1)
    max_dq = np.max(np.abs(dq), axis=1)
    eta_fine = float(ev.eta)
    rel = abs(eta_nodes - eta_fine) / max(abs(eta_fine), 1e-300)
    gap = energy_gap(rel, eta_nodes)
    # gamma = inf (an unbounded gamma_21): the second-law inequality is vacuous
    second = (ev.phi12_avg * (ev.E1_avg - gamma * ev.E2_avg) if np.isfinite(gamma)
              else float("-inf"))
    checks = [
        _check("boundary_conditions", ev.boundary_residual, "<=", 0.0, boundary_tol),
        _check("eta_nodes_vs_fine", gap, "<=", 0.0, eta_rtol),
    ]
    n = evaluator.n_links
    if ecd and n == 2:
        e_scale = abs(ev.E1_avg) + abs(ev.E2_avg)
        checks.append(_check("ecd_class", ev.phi12_avg, ">=", phi_min, avg_atol))
        if np.isfinite(gamma):
            checks.append(_check("second_law", second, "<=", 0.0,
                                 avg_atol * max(1.0, e_scale)))
    elif ecd:  # a chain: one class row per constrained interface, the second law of (2, 1)
        e_scale = abs(ev.E1_avg) + abs(ev.E2_avg)
        bounds = np.broadcast_to(np.asarray(phi_min, float), (n - 1,))
        for i in range(n - 1):
            if np.isfinite(bounds[i]):
                checks.append(_check(f"ecd_class_{i + 1}{i + 2}", float(ev.phi_avg[i]), ">=",
                                     float(bounds[i]), avg_atol))
        if np.isfinite(gamma):
            checks.append(_check("second_law", second, "<=", 0.0,
                                 avg_atol * max(1.0, e_scale)))
    if tau_max is not None:
        for i in range(n):
            checks.append(_check(f"torque_{i + 1}", float(max_tau[i]), "<=", tau_max[i],
                                 eta_rtol * tau_max[i]))
    if speed_max is not None:
        for i in range(n):
            checks.append(_check(f"speed_{i + 1}", float(max_dq[i]), "<=", speed_max[i],
                                 eta_rtol * speed_max[i]))
    for i in range(n):
        if q_min is not None and np.isfinite(q_min[i]):
            checks.append(_check(f"q_min_{i + 1}", float(q_lo[i]), ">=", float(q_min[i]),
                                 eta_rtol * max(1.0, abs(float(q_min[i])))))
        if q_max is not None and np.isfinite(q_max[i]):
            checks.append(_check(f"q_max_{i + 1}", float(q_hi[i]), "<=", float(q_max[i]),
                                 eta_rtol * max(1.0, abs(float(q_max[i])))))
    return VerificationReport(
        success=all(c.ok for c in checks), eta_nodes=float(eta_nodes), eta_fine=eta_fine,
        eta_rel_diff=float(rel), energy_gap=float(gap), evaluation=ev, second_law=float(second),
        max_abs_tau=tuple(float(x) for x in max_tau),
        max_abs_speed=tuple(float(x) for x in max_dq),
        checks=tuple(checks), fine_points=int(evaluator.fine.points),
        q_range=tuple((float(a), float(b)) for a, b in zip(q_lo, q_hi)),
        torque_high_share=high_harmonic_share(tau, BASE_HARMONICS),
    )


def energy_gap(eta_rel_diff: float, eta_nodes: float) -> float:
    """The node-vs-fine gap of ``E_in`` on the problem's energy scale [-].

    ``|E_in,nodes - E_in,fine| / max(|E_in,nodes|, W_out)``, from the
    relative gap ``eta_rel_diff = |eta_nodes - eta_fine| / eta_fine =
    |E_in,nodes - E_in,fine| / E_in,nodes`` and ``eta_nodes = W_out /
    E_in,nodes``: ``eta_rel_diff / max(1, |eta_nodes|)``. For ``eta_nodes
    <= 1`` it is ``eta_rel_diff`` itself (bit for bit); for a near-free
    motion (``E_in << W_out``) it is the gap against ``W_out``.

    Parameters
    ----------
    eta_rel_diff : float
        Relative gap of ``eta`` [-].
    eta_nodes : float
        The NLP's efficiency at its nodes [-] (NaN leaves the gap as it is).

    Returns
    -------
    float
    """
    if not np.isfinite(eta_nodes):
        return float(eta_rel_diff)
    return float(eta_rel_diff / max(1.0, abs(float(eta_nodes))))


def high_harmonic_share(samples: NDArray[np.float64], harmonics: int) -> float:
    """Share of the power of periodic signals above ``harmonics`` harmonics, in ``[0, 1]``.

    ``samples`` holds the signals by row at ``M`` equally spaced times over
    one period; with ``F_ij`` the discrete Fourier coefficients of row
    ``i``, the share is ``sum_i sum_{j > harmonics} |F_ij|^2 / sum_i sum_{j
    >= 1} |F_ij|^2`` (the mean, e.g. a torque that holds against gravity,
    is left out). 0 for a signal of at most ``harmonics`` harmonics; ``nan``
    for constant signals.

    Parameters
    ----------
    samples : ndarray, shape (n, M)
        Rows of samples over one period.
    harmonics : int
        The base harmonics.

    Returns
    -------
    float
    """
    F = np.abs(np.fft.rfft(np.atleast_2d(np.asarray(samples, float)), axis=-1)) ** 2
    total = float(F[:, 1:].sum())
    return float(F[:, harmonics + 1:].sum() / total) if total > 0 else float("nan")
