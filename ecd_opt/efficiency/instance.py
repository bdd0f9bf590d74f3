"""One solve of the efficiency NLP: its data, and the primitives every stage uses.

Notation
--------
``z`` free Fourier coefficients [rad], ``T`` period [s]; the decision vector
of the epigraph NLP is ``x = (z, T, s, sp, qAB)`` (slacks ``s`` of the joint
powers at the nodes, with co-design the springs ``sp``, with a chain's free
postures ``qAB``). ``par`` the NLP
parameter vector ``(qA, qB, F, p, drive, rest_lo, rest_hi, gamma, W_out)``
(:func:`parameters`); ``lo``, ``hi`` the box of ``(z, T)`` (``|z_j| <=
z_max``, ``T_min <= T <= T_max``, or a fixed value). ``W_out = -F . (B -
A)`` [J] the useful work, fixed by the task.

A :class:`SolveInstance` holds what one solve of one problem needs (the
built levels, the config, ``gamma``, whether the ECD rows are imposed,
``par``, the box), and gives the stages of the solve their primitives:
the NLP at a level (:meth:`SolveInstance.nlp`), its bounds, a start
vector, one Ipopt solve from a point (:meth:`SolveInstance.solve_at`) and
the fine-grid check of an outcome (:meth:`SolveInstance.verify`). A
:class:`Candidate` is what passes between the stages: one Ipopt outcome,
the NLP it solved, its fine-grid check and the level.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _validate as v
from .._nlp import NlpOutcome
from ..config.core import Config
from ..config.drive import drive_layout
from ..errors import InputError
from ..evaluate import Evaluator
from ._epigraph import EpigraphNlp, with_spring
from .levels import NlpLevels, limit_rows
from .postures import elbow_bounds, endpoints, free_postures
from .springs import spring_bounds
from .verification import VerificationReport, verify_solution

__all__ = ["Candidate", "SolveInstance", "check_efficiency_task", "position_bounds",
           "parameters", "box", "class_bounds"]


#: bound of the free postures' joint angles [rad]
POSTURE_MAX = 2 * np.pi


def check_efficiency_task(config: Config) -> float:
    """Return ``W_out`` [J] of the config's task, raising unless it is > 0.

    Also raises when the joint-position limits (``solve.q_min``,
    ``solve.q_max``, ``solve.keep_elbow``) exclude ``A`` or ``B``: then no
    motion is feasible (free postures, :mod:`ecd_opt.efficiency.postures`, are
    the NLP's to choose within them).

    Parameters
    ----------
    config : Config
        The run.

    Returns
    -------
    float
        ``W_out = -F_ext . (p_B - p_A)`` [J], > 0.
    """
    w = config.task.W_out
    if not w > 0.0:
        raise InputError(
            f"task: W_out = -F.(B-A) = {w:.6g} J must be > 0 for an efficiency problem "
            "(the force must oppose the motion from A to B)"
        )
    lo, hi = position_bounds(config)
    for i in range(config.n_links):
        if not lo[i] < hi[i]:
            raise InputError(
                f"solve.q_min / solve.q_max / solve.keep_elbow: joint {i + 1} has no room, "
                f"its allowed range is [{lo[i]:.6g}, {hi[i]:.6g}] rad (task.elbow sets the "
                "side of the joints 2..n kept by keep_elbow, elbow_margin its margin)")
    if free_postures(config):  # the NLP chooses them (within the limits at every node)
        return w
    qA, qB = config.task.joint_endpoints(config.arm)
    for name, q in (("A", qA), ("B", qB)):
        for i in range(config.n_links):
            if not lo[i] <= q[i] <= hi[i]:
                side = (f" (keep_elbow keeps joint {i + 1} on its side of task.elbow)"
                        if config.solve.keep_elbow and i > 0 else "")
                raise InputError(
                    f"solve.q_min / solve.q_max / solve.keep_elbow: task.{name} needs "
                    f"q{i + 1} = {q[i]:.6g} rad, outside the allowed range "
                    f"[{lo[i]:.6g}, {hi[i]:.6g}] rad{side}; no motion can satisfy the limits")
    return w


def position_bounds(config: Config) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lower and upper bounds [rad] of ``q1 .. qn`` at every node (``-inf``/``inf``: none).

    ``solve.q_min``/``q_max`` intersected with the elbow branch of ``solve.keep_elbow``
    (``s_i q_i >= solve.elbow_margin`` for each joint ``i >= 2`` with its side ``s_i`` of
    ``task.elbow``; :func:`~ecd_opt.efficiency.postures.elbow_bounds`).
    """
    st = config.solve
    n = config.n_links
    lo = np.full(n, -np.inf) if st.q_min is None else np.array(st.q_min, float)
    hi = np.full(n, np.inf) if st.q_max is None else np.array(st.q_max, float)
    e_lo, e_hi = elbow_bounds(config)
    return np.maximum(lo, e_lo), np.minimum(hi, e_hi)


def parameters(config: Config, gamma: float) -> NDArray[np.float64]:
    """The NLP parameter vector ``(qAB, F, p, drive, rest_lo, rest_hi, gamma, W_scale)``.

    A chain's has the task points ``AB`` after ``drive``, and ``rest_lo``, ``rest_hi`` only
    with co-designed springs (:func:`~ecd_opt.efficiency._chain_epigraph.chain_layout`).
    """
    W_out = check_efficiency_task(config)
    qA, qB = endpoints(config)
    n = config.n_links
    if n != 2:
        drive = config.drive.to_vector(config.springs.fixed_vector(n))
        if config.drive.model == "mechanical":
            idx = drive_layout(n)[0]
            drive[idx["R"]] = 0.0  # no copper loss and no regeneration: P = tau dq
            drive[idx["regen"]] = 0.0
        rest: list[NDArray[np.float64]] = []
        if config.springs.mode == "codesign":
            rr_n = np.asarray(config.springs.rest_range, float)
            rest = [rr_n[:, 0], rr_n[:, 1]]
        return np.concatenate([qA, qB, config.task.force, config.arm.to_vector(), drive,
                               config.task.A, config.task.B, *rest, [gamma, W_out]])
    drive = config.drive.to_vector(config.springs.fixed_vector())
    if config.drive.model == "mechanical":
        drive[0:2] = 0.0  # no copper loss and no regeneration: P = tau dq
        drive[6] = 0.0
    rr = np.asarray(config.springs.rest_range or ((0.0, 0.0), (0.0, 0.0)), float)
    g = gamma if np.isfinite(gamma) else 0.0  # gamma = inf: the second-law row is dropped
    return np.concatenate([qA, qB, config.task.force, config.arm.to_vector(), drive,
                           rr[:, 0], rr[:, 1], [g, W_out]])


def class_bounds(config: Config) -> Any:
    """The ECD class bound(s): ``solve.phi_min`` [W] for two links; for a chain the ``n - 1``
    interface bounds (``-inf`` for a ``"free"`` interface)."""
    st = config.solve
    return st.phi_min if config.n_links == 2 else st.interface_bounds(config.n_links)


def box(config: Config, names: Sequence[str], fixed: Mapping[str, float] | None = None
        ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bounds ``lo``, ``hi`` of ``(z, T)`` for the free coefficients ``names``.

    ``fixed`` holds coefficients (by name) or ``"T"`` at given values.
    """
    st = config.solve
    nf = len(names)
    lo = np.concatenate([np.full(nf, -st.z_max), [st.T_min]])
    hi = np.concatenate([np.full(nf, st.z_max), [st.T_max]])
    for key, val in (fixed or {}).items():
        if key == "T":
            x = v.in_closed("fixed.T", val, st.T_min, st.T_max)
            lo[nf] = hi[nf] = x
        elif key in names:
            x = v.in_closed(f"fixed.{key}", val, -st.z_max, st.z_max)
            lo[list(names).index(key)] = hi[list(names).index(key)] = x
        else:
            raise InputError(f"fixed: unknown coefficient {key!r}; allowed: T, "
                             f"{', '.join(names)}")
    return lo, hi


@dataclass(frozen=True)
class Candidate:
    """One Ipopt outcome with the NLP it solved, its fine-grid check and its level.

    Attributes
    ----------
    outcome : NlpOutcome
        Ipopt's answer.
    nlp : EpigraphNlp
        The NLP solved.
    report : VerificationReport
        The fine-grid check of the outcome's motion.
    level : int
        Refinement level of ``nlp``.
    """

    outcome: NlpOutcome
    nlp: EpigraphNlp
    report: VerificationReport
    level: int

    @property
    def verified(self) -> bool:
        """Ipopt converged and the fine-grid check passed."""
        return bool(self.outcome.success and self.report.passed)


@dataclass(frozen=True)
class SolveInstance:
    """The data of one solve (see the module notes).

    Attributes
    ----------
    levels : NlpLevels
        The problem's built NLPs.
    evaluator : Evaluator
        Fine-grid evaluator with this solve's config and joint end points.
    config : Config
        Task, arm, drive and ``[solve]`` bounds of this solve.
    gamma : float
        Second-law weight [-].
    ecd : bool
        Whether the ECD class and second-law rows are imposed.
    par : ndarray
        NLP parameters (:func:`parameters`).
    lo, hi : ndarray
        Box of ``(z, T)`` (:func:`box`).
    """

    levels: NlpLevels
    evaluator: Evaluator
    config: Config
    gamma: float
    ecd: bool
    par: NDArray[np.float64]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]

    @classmethod
    def make(cls, levels: NlpLevels, evaluator: Evaluator, config: Config, gamma: float,
             ecd: bool, fixed: Mapping[str, float] | None = None) -> SolveInstance:
        """The instance of ``config`` (parameters, joint end points, box with ``fixed``)."""
        par = parameters(config, gamma)
        n = config.n_links
        ev = dataclasses.replace(evaluator, config=config, qA=par[0:n], qB=par[n:2 * n])
        lo, hi = box(config, evaluator.averages.bmap.free_names(), fixed)
        return cls(levels=levels, evaluator=ev, config=config, gamma=gamma, ecd=ecd, par=par,
                   lo=lo, hi=hi)

    def with_postures(self, qA: NDArray[np.float64], qB: NDArray[np.float64]) -> SolveInstance:
        """This solve with the postures ``qA``, ``qB`` [rad] in ``par`` and the evaluator (free
        postures: the start of every start, e.g. those of a lower-harmonic optimum)."""
        q = np.concatenate([np.asarray(qA, float), np.asarray(qB, float)])
        par = np.concatenate([q, self.par[q.size:]])
        ev = dataclasses.replace(self.evaluator, qA=q[:q.size // 2], qB=q[q.size // 2:])
        return dataclasses.replace(self, par=par, evaluator=ev)

    @property
    def n_free(self) -> int:
        """Number of free coefficients."""
        return self.lo.size - 1

    def nlp(self, level: int) -> EpigraphNlp:
        """The NLP on ``N 2^level`` nodes with the rows this solve's limits need."""
        return self.levels.at(level, limit_rows(self.config))

    def bounds(self, nlp: EpigraphNlp) -> tuple[NDArray[np.float64], ...]:
        """``lbx, ubx, lbg, ubg`` of ``nlp`` for this solve."""
        cfg = self.config
        st = cfg.solve
        N = nlp.points
        n_s = nlp.n_links * N
        lbx = np.concatenate([self.lo, np.zeros(n_s)])
        ubx = np.concatenate([self.hi, np.full(n_s, np.inf)])
        if nlp.springs:  # co-design: (k, k q0) within their bounds
            sp_lo, sp_hi = spring_bounds(cfg)
            lbx, ubx = np.concatenate([lbx, sp_lo]), np.concatenate([ubx, sp_hi])
        if nlp.free_postures:  # qAB: one turn either way, within the position bounds
            q_lo, q_hi = position_bounds(cfg)
            lbx = np.concatenate([lbx, np.maximum(np.tile(q_lo, 2), -POSTURE_MAX)])
            ubx = np.concatenate([ubx, np.minimum(np.tile(q_hi, 2), POSTURE_MAX)])
        lbg = np.full(nlp.ng, -np.inf)
        ubg = np.full(nlp.ng, np.inf)
        lbg[nlp.rows["epigraph"]] = 0.0
        if self.ecd:
            lbg[nlp.rows["ecd_class"]] = (st.phi_min if nlp.n_links == 2
                                          else st.interface_bounds(nlp.n_links))
            if np.isfinite(self.gamma):  # gamma = inf (unbounded): the row is vacuous
                ubg[nlp.rows["second_law"]] = 0.0
        missing = limit_rows(cfg) - set(nlp.rows)
        if missing:
            raise AssertionError(f"NLP built without the rows {sorted(missing)}")
        if st.tau_max is not None:
            lim = np.tile(st.tau_max, N)
            lbg[nlp.rows["torque"]], ubg[nlp.rows["torque"]] = -lim, lim
        if st.speed_max is not None:
            lim = np.tile(st.speed_max, N)
            lbg[nlp.rows["speed"]], ubg[nlp.rows["speed"]] = -lim, lim
        if "position" in nlp.rows:
            q_lo, q_hi = position_bounds(cfg)
            lbg[nlp.rows["position"]], ubg[nlp.rows["position"]] = (np.tile(q_lo, N),
                                                                     np.tile(q_hi, N))
        if nlp.springs:
            lbg[nlp.rows["spring_rest"]] = 0.0
        if "tip" in nlp.rows:
            lbg[nlp.rows["tip"]] = ubg[nlp.rows["tip"]] = 0.0
        return lbx, ubx, lbg, ubg

    def x0(self, nlp: EpigraphNlp, z0: NDArray[np.float64], T0: float,
           sp0: NDArray[np.float64] | None = None, q0: NDArray[np.float64] | None = None
           ) -> NDArray[np.float64]:
        """Start vector; with co-design the spring is the exact best spring of ``(z0, T0)``;
        with free postures they start at ``q0`` (default: the start postures of ``par``)."""
        par = self.par
        tail: list[NDArray[np.float64]] = []
        if nlp.free_postures:  # the postures come last; the motion starts with them
            n = nlp.n_links
            q = par[:2 * n] if q0 is None else np.asarray(q0, float)
            par = np.concatenate([q, par[2 * n:]])
            tail = [q]
        if not nlp.springs:
            return np.concatenate([z0, [T0], nlp.slack_start(z0, T0, par), *tail])
        cfg = self.config
        if sp0 is None:
            sp0 = nlp.spring_seed(z0, T0, par, cfg.springs.stiffness_max, cfg.springs.rest_range)
        return np.concatenate([z0, [T0], nlp.slack_start(z0, T0, with_spring(par, sp0)), sp0,
                               *tail])

    def solve_at(self, nlp: EpigraphNlp, z0: NDArray[np.float64], T0: float,
                 sp0: NDArray[np.float64] | None = None,
                 lam: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
                 q0: NDArray[np.float64] | None = None) -> NlpOutcome:
        """One Ipopt solve of ``nlp`` from ``(z0, T0)`` (optionally warm multipliers; with
        free postures from ``q0``)."""
        lbx, ubx, lbg, ubg = self.bounds(nlp)
        x0 = self.x0(nlp, z0, T0, sp0, q0)
        lam_x0, lam_g0 = (None, None) if lam is None else lam
        return nlp.solver.solve(x0, p=self.par, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg,
                                lam_x0=lam_x0, lam_g0=lam_g0)

    def verify(self, nlp: EpigraphNlp, o: Any) -> VerificationReport:
        """The fine-grid check of the motion of outcome ``o`` of ``nlp``."""
        z, T, _ = nlp.split(o.x)
        st = self.config.solve
        eta_nodes = 1.0 / o.f if o.f > 0 else float("nan")
        q_lo, q_hi = position_bounds(self.config)
        ev = self.evaluator_for(nlp, o.x)
        return verify_solution(ev, ev.trajectory(z, T), eta_nodes=eta_nodes, ecd=self.ecd,
                               phi_min=class_bounds(self.config), gamma=self.gamma,
                               tau_max=st.tau_max,
                               speed_max=st.speed_max, q_min=q_lo, q_max=q_hi,
                               eta_rtol=st.eta_rtol, spring=nlp.spring_of(o.x))

    def evaluator_for(self, nlp: EpigraphNlp, x: NDArray[np.float64]) -> Evaluator:
        """The evaluator with the postures of ``x`` (with free postures; else this solve's)."""
        q = nlp.postures_of(x)
        if q is None:
            return self.evaluator
        n = nlp.n_links
        return dataclasses.replace(self.evaluator, qA=q[:n], qB=q[n:])

    def candidate(self, nlp: EpigraphNlp, o: Any, level: int) -> Candidate:
        """Outcome ``o`` of ``nlp`` (at ``level``) with its fine-grid check."""
        return Candidate(outcome=o, nlp=nlp, report=self.verify(nlp, o), level=level)
