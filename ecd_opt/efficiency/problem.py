"""The efficiency NLP: the cyclic A -> B -> A motion of maximum efficiency.

Notation
--------
``z`` free Fourier coefficients [rad], ``T`` period [s], ``c = S qAB + N_s
z`` the full coefficients (:mod:`ecd_opt.fourier`); ``N`` quadrature nodes.
``W_out = -F . (B - A)`` [J] useful work per cycle, fixed by the task;
``E_in`` [J] input energy per cycle (mechanical or electrical drive,
:mod:`ecd_opt.config.drive`); ``eta = W_out / E_in`` [-]. ``phi12_avg`` [W]
average inter-link power; ``E1_avg``, ``E2_avg`` [J] average link energies;
``gamma`` [-] the second-law weight (default ``gamma_21``).

Problem (``docs/conventions.md`` section 8)::

    max_{z, T} eta   s.t.  T_min <= T <= T_max,  |z_j| <= z_max,
                           phi12_avg >= phi_min                 (ECD class)
                           phi12_avg (E1_avg - gamma E2_avg) <= 0  (second law)
                           |tau_i(t_k)| <= tau_max_i, |dq_i(t_k)| <= speed_max_i

Because ``W_out`` is fixed, maximising ``eta`` is minimising ``E_in /
W_out``, which Ipopt sees in the exact epigraph form of
:mod:`ecd_opt.efficiency._epigraph` (slacks bound each joint's power from above at the
nodes). The solver is built once per node count; the force, arm, drive,
``gamma``, ``phi_min``, limits and ``T`` bounds are NLP parameters or
bounds, so sweeps re-solve without rebuilding. Every answer is re-checked on
a fine grid (:mod:`ecd_opt.efficiency.verification`); when the node and fine-grid
``eta`` disagree the nodes are doubled and the NLP re-solved from the
previous optimum, at most ``max_refinements`` times.

With ``gamma = gamma_21 = sup E1_avg / E2_avg`` the second-law row can never
bind once ``phi12_avg >= 0``: it only says ``E1_avg / E2_avg <= gamma_21``.
With a smaller ``gamma`` it can bind (and then, with ``phi_min = 0``, pushes
the motion onto ``phi12_avg = 0``) or make the problem infeasible.
"""

from __future__ import annotations

import dataclasses
import logging
import warnings
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _validate as v
from .._cache import cached
from .._nlp import NlpOutcome
from ..averages import build_cycle_averages
from ..batch import SCREEN_PARAMS, ScreenEvaluator
from ..config.core import Config, FourierSettings
from ..config.solve import SCREENS
from ..errors import ConvergenceWarning, InputError, SolverError
from ..evaluate import Evaluator
from ..fourier import BoundaryMap, FourierTrajectory
from ..gamma import solve_gamma
from ..model import ArmModel, build_arm_model, shared_arm_model
from ..result import ResultContract, StartRecord
from ..series import TrajectorySeries, trajectory_series
from ..status import SolveStatus
from ._epigraph import EpigraphNlp, build_epigraph_nlp, with_spring
from ._workers import Task, solve_starts
from .landscape import LocalOptimum, cluster, sort_key
from .screen import ScreenBounds, ScreenReport, merit, screen
from .springs import spring_bounds
from .verification import VerificationReport, verify_solution

__all__ = ["EfficiencyProblem", "EfficiencyResult", "StartOutcome", "WarmStart", "solve_efficiency",
           "check_efficiency_task", "position_bounds", "limit_rows", "next_level",
           "pad_harmonics", "efficiency_key", "shared_problem", "BASE_HARMONICS"]

logger = logging.getLogger(__name__)

_Z_START_SCALE = 0.1  # rad, spread of the random z starts
_ACTIVE_TOL = 1e-5  # distance [W, -, s] within which a constraint counts as binding
#: with co-designed springs the screen short-lists this many times ``polish`` candidates,
#: which are re-ranked with their exact best springs
_SPRING_SHORTLIST = 3
#: harmonics of the lower problem whose optimum, padded, seeds a problem with more harmonics
BASE_HARMONICS = 4
#: distinct unverified optima (best node eta first) re-solved on refined nodes
_REFINE_CANDIDATES = 2


#: the start record of the efficiency multi-start (one type for every multi-start)
StartOutcome = StartRecord


@dataclass(frozen=True)
class WarmStart:
    """Ipopt's final point and multipliers of an optimum, to warm-start a related solve.

    Attributes
    ----------
    level : int
        Refinement level of the NLP solved (``N 2^level`` nodes).
    x, lam_x, lam_g : ndarray
        Decision vector, bound and constraint multipliers of that NLP.
    """

    level: int
    x: NDArray[np.float64]
    lam_x: NDArray[np.float64]
    lam_g: NDArray[np.float64]


@dataclass(frozen=True, repr=False)
class EfficiencyResult(ResultContract):
    """An efficiency optimum, verified on the fine grid (figures are fine-grid ones).

    Attributes
    ----------
    success : bool
        Ipopt converged and the fine-grid verification passed.
    status : SolveStatus
        ``UNVERIFIED`` when Ipopt converged but the check failed.
    message : str
        Ipopt's ``return_status`` of the reported solve.
    stats : dict
        ``iterations``, ``seconds`` (all starts), ``median_start_seconds``,
        ``starts``, ``converged``, ``points`` (final ``N``), ``refinements``,
        ``refinement_seconds`` (the re-solves), ``ipopt`` (Ipopt's statistics).
    ecd : bool
        Whether the ECD class and second-law constraints were imposed.
    gamma, phi_min : float
        Second-law weight [-] and class bound [W].
    z, c : ndarray
        Free and full Fourier coefficients [rad].
    T : float
        Period [s].
    eta, E_in, W_out : float
        Efficiency [-], input and useful energy per cycle [J].
    eta_nodes : float
        The NLP's efficiency at its nodes [-].
    E1_avg, E2_avg, phi12_avg : float
        Average link energies [J] and inter-link power [W].
    energy_ratio : float
        ``E1_avg / E2_avg`` [-].
    second_law : float
        ``phi12_avg (E1_avg - gamma E2_avg)`` [W J].
    work_net : ndarray (2,)
        Net work of each joint per cycle [J]; their sum is 0.
    constraint_slacks : dict
        Distance to each imposed bound (positive inside), fine grid.
    multipliers : dict
        Ipopt's multipliers of the ECD, second-law and ``T`` bounds.
    active : dict
        Which constraints bind: ``ecd_class`` when ``phi12_avg`` is within
        1e-5 W of ``phi_min``; ``second_law`` when ``E1_avg >= gamma E2_avg``
        (up to 1e-5 relative), since otherwise it is implied by
        ``phi12_avg >= 0``; ``T`` when ``T`` is within 1e-5 s of a bound.
    starts : tuple of StartOutcome
        Every start's outcome (at the base node count).
    verification : VerificationReport or None
        The fine-grid check (``None`` only if no iterate exists).
    spring : ndarray (4,)
        Parallel springs ``(k1, k2, k1 q01, k2 q02)`` [N m/rad, N m] of the
        optimum (co-designed or fixed; zeros for the rigid arm).
    config : Config or None
        The configuration of the solve (so :meth:`series` and :meth:`plot`
        need no problem object; not written by :meth:`to_dict`).
    local_optima : tuple of LocalOptimum
        The distinct local optima the starts reached, verified ones first,
        best first (:mod:`ecd_opt.efficiency.landscape`).
    screen : ScreenReport or None
        What the global phase did.
    warm_start : WarmStart or None
        Ipopt's last point and multipliers (not written by :meth:`to_dict`),
        to follow the optimum into a related problem (e.g. other periods,
        :func:`~ecd_opt.efficiency.fixed_period.eta_along_period`).
    """

    success: bool
    status: SolveStatus
    message: str
    stats: dict[str, Any]
    ecd: bool
    gamma: float
    phi_min: float
    model: str
    z: NDArray[np.float64]
    c: NDArray[np.float64]
    T: float
    eta: float
    E_in: float
    W_out: float
    eta_nodes: float
    E1_avg: float
    E2_avg: float
    phi12_avg: float
    energy_ratio: float
    second_law: float
    work_net: NDArray[np.float64]
    constraint_slacks: dict[str, float | None] = field(default_factory=dict)
    multipliers: dict[str, float] = field(default_factory=dict)
    active: dict[str, bool] = field(default_factory=dict)
    starts: tuple[StartOutcome, ...] = ()
    verification: VerificationReport | None = None
    spring: NDArray[np.float64] = field(default_factory=lambda: np.zeros(4))
    config: Config | None = field(default=None, compare=False)

    _headline: ClassVar[tuple[str, ...]] = (
        "ecd", "eta", "E_in", "T", "phi12_avg", "energy_ratio", "gamma")
    _json_exclude: ClassVar[tuple[str, ...]] = ("config", "warm_start")

    def series(self, points: int | None = None) -> TrajectorySeries:
        """Fine-grid time series of the optimum (the arrays of ``trajectory.npz``).

        ``points`` nodes per cycle (default: the verification grid).
        """
        return trajectory_series(self, points=points)

    def plot(self, ax: Any = None) -> Any:
        """The standard figure set (joints, torques, powers, energies, path).

        Returns a dict of figures by name; with ``ax`` only the end-effector
        path is drawn into it (see :mod:`ecd_opt.plotting`).
        """
        return self.series().plot(ax=ax)

    local_optima: tuple[LocalOptimum, ...] = ()
    screen: ScreenReport | None = None
    warm_start: WarmStart | None = field(default=None, compare=False)

    @property
    def trajectory(self) -> FourierTrajectory:
        """The optimal trajectory."""
        return FourierTrajectory.from_coefficients(self.c, self.T)

    def summary(self) -> str:
        """A short human-readable table."""
        what = "with ECD" if self.ecd else "without ECD"
        ver = self.verification
        lines = [
            f"efficiency optimum ({what}, {self.model} drive): {self.status.value} "
            f"({self.message})",
            f"eta               {self.eta:.6g}  (nodes {self.eta_nodes:.6g})",
            f"E_in              {self.E_in:.6g} J   W_out {self.W_out:.6g} J",
            f"T                 {self.T:.6g} s",
            f"phi12_avg         {self.phi12_avg:.6g} W",
            f"E1_avg / E2_avg   {self.energy_ratio:.6g}  (gamma {self.gamma:.6g})",
            f"starts            {self.stats.get('converged', 0)}/{len(self.starts)} converged, "
            f"N = {self.stats.get('points')}",
        ]
        lines.append(f"local optima      {self.landscape_line()}")
        if ver is not None:
            fails = ", ".join(ver.failures) or "none"
            lines.append(f"fine grid ({ver.fine_points} nodes): failed checks {fails}")
        return "\n".join(lines)

    def landscape_line(self) -> str:
        """How many distinct optima the starts reached and how far the second best is."""
        opts = [o for o in self.local_optima if o.verified]
        n = len(self.local_optima)
        if not opts:
            return f"{n} distinct, none verified at the base nodes"
        if len(opts) == 1:
            return f"{n} distinct ({len(opts)} verified)"
        gap = (opts[0].eta - opts[1].eta) / opts[0].eta
        return (f"{n} distinct ({len(opts)} verified); second best eta {opts[1].eta:.6g} "
                f"({gap:.2%} below the best)")


def check_efficiency_task(config: Config) -> float:
    """Return ``W_out`` [J] of the config's task, raising unless it is > 0.

    Also raises when the joint-position limits (``solve.q_min``,
    ``solve.q_max``, ``solve.keep_elbow``) exclude ``A`` or ``B``: then no
    motion is feasible.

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
    qA, qB = config.task.joint_endpoints(config.arm)
    for name, q in (("A", qA), ("B", qB)):
        for i in range(2):
            if not lo[i] <= q[i] <= hi[i]:
                raise InputError(
                    f"solve.q_min / solve.q_max / solve.keep_elbow: task.{name} needs "
                    f"q{i + 1} = {q[i]:.6g} rad, outside the allowed range "
                    f"[{lo[i]:.6g}, {hi[i]:.6g}] rad; no motion can satisfy the limits")
    return w


def position_bounds(config: Config) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lower and upper bounds [rad] of ``q1``, ``q2`` at every node (``-inf``/``inf``: none).

    ``solve.q_min``/``q_max`` intersected with the elbow branch of
    ``solve.keep_elbow`` (``elbow * q2 >= solve.elbow_margin``).
    """
    st = config.solve
    lo = np.full(2, -np.inf) if st.q_min is None else np.array(st.q_min, float)
    hi = np.full(2, np.inf) if st.q_max is None else np.array(st.q_max, float)
    if st.keep_elbow:
        if config.task.elbow > 0:
            lo[1] = max(lo[1], st.elbow_margin)
        else:
            hi[1] = min(hi[1], -st.elbow_margin)
    return lo, hi


def limit_rows(config: Config) -> frozenset[str]:
    """The optional NLP row families the limits of ``config`` need.

    ``"torque"`` with ``solve.tau_max``, ``"speed"`` with ``solve.speed_max``,
    ``"position"`` with ``solve.q_min``, ``q_max`` or ``keep_elbow``.
    """
    st = config.solve
    rows = set()
    if st.tau_max is not None:
        rows.add("torque")
    if st.speed_max is not None:
        rows.add("speed")
    if st.q_min is not None or st.q_max is not None or st.keep_elbow:
        rows.add("position")
    return frozenset(rows)


def next_level(rep: VerificationReport, level: int, top: int, rtol: float) -> int:
    """The refinement level to solve next after the fine-grid check ``rep`` failed at ``level``.

    The node rule's error in ``E_in`` comes from the kinks of ``[P]^+`` and
    falls as ``N^-2``: on the default task the gap ``|eta_nodes - eta_fine|
    / eta_fine`` is 6.4e-3, 1.3e-3 and 3.4e-4 at 64, 128 and 256 nodes.
    When the efficiency check is the only failure, the answer is the first
    level whose predicted gap ``gap 4^-(k - level)`` is at most ``rtol / 2``
    (at least ``level + 1``, at most ``top``), so a level that would only
    fail again is skipped; otherwise (a limit between nodes) ``level + 1``.
    """
    nxt = level + 1
    if set(rep.failures) == {"eta_nodes_vs_fine"} and np.isfinite(rep.eta_rel_diff):
        steps = np.log(max(rep.eta_rel_diff, 1e-300) / (0.5 * rtol)) / np.log(4.0)
        nxt = level + max(1, int(np.ceil(steps)))
    return min(nxt, top)


@dataclass(frozen=True)
class EfficiencyProblem:
    """The efficiency NLP built once for one config's Fourier basis and nodes.

    Use :meth:`build`, then :meth:`solve` as often as needed (with another
    ``config`` for a sweep over the force, arm, drive or ``[solve]`` bounds;
    its harmonics, nodes and ``tb_fraction`` must match).

    The NLP at ``N 2^level`` nodes (:meth:`nlp_at`) carries only the
    constraint rows the config needs (torque, speed and position rows only
    with ``tau_max``, ``speed_max``, ``q_min``/``q_max``/``keep_elbow``):
    unused rows with infinite bounds would still cost Ipopt a third of its
    time per iteration. The base level is built by :meth:`build`, the
    refined levels and other row sets when a solve first needs them, and
    kept for every later solve.

    Attributes
    ----------
    screener : ScreenEvaluator
        Node-level figures of many candidates, for the global phase.
    lower : EfficiencyProblem or None
        The same problem with :data:`BASE_HARMONICS` harmonics (when the
        config has more): its optimum, padded with zeros, is one of the
        starts, so more harmonics never give a worse answer.
    """

    config: Config
    model: ArmModel
    evaluator: Evaluator
    ipopt_options: dict[str, Any]
    screener: ScreenEvaluator = field(repr=False)
    lower: EfficiencyProblem | None = field(default=None, repr=False)
    _nlps: dict[tuple[int, frozenset[str]], EpigraphNlp] = field(
        default_factory=dict, repr=False, compare=False)

    @classmethod
    def build(
        cls,
        config: Config | None = None,
        *,
        model: ArmModel | None = None,
        ipopt_options: Mapping[str, Any] | None = None,
    ) -> EfficiencyProblem:
        """Build the arm model (unless given), the evaluators and the NLP on the base nodes.

        Raises
        ------
        InputError
            For ``W_out <= 0``, limits that exclude ``A`` or ``B``, a fine
            grid not finer than the most refined nodes, or an unknown Ipopt
            option.
        """
        config = Config() if config is None else config
        check_efficiency_task(config)
        st = config.solve
        if st.fine_factor < 2 ** (st.max_refinements + 1):
            raise InputError(
                f"solve.fine_factor must be >= 2^(max_refinements + 1) = "
                f"{2 ** (st.max_refinements + 1)} so the fine grid stays finer than the "
                f"refined nodes, got {st.fine_factor}"
            )
        model = build_arm_model() if model is None else model
        ev = Evaluator.from_config(config, model=model, fine_factor=st.fine_factor)
        opts: dict[str, Any] = {"tol": st.tol, "max_iter": st.max_iter,
                                "mu_strategy": "adaptive"}
        opts.update(dict(ipopt_options or {}))
        lower = None
        if config.fourier.harmonics > BASE_HARMONICS:
            lower = cls.build(_lower_config(config), model=model, ipopt_options=ipopt_options)
        prob = cls(config=config, model=model, evaluator=ev, ipopt_options=opts,
                   screener=ScreenEvaluator.from_averages(
                       ev.averages, springs=config.springs.mode == "codesign"),
                   lower=lower)
        prob.nlp_at(0)
        return prob

    @property
    def nlp(self) -> EpigraphNlp:
        """The NLP at the configured node count (rows of the build config)."""
        return self.nlp_at(0)

    @property
    def levels(self) -> tuple[EpigraphNlp, ...]:
        """The NLP at every level ``0 .. solve.max_refinements`` (rows of the build config)."""
        return tuple(self.nlp_at(k) for k in range(self.config.solve.max_refinements + 1))

    def nlp_at(self, level: int, config: Config | None = None) -> EpigraphNlp:
        """The NLP on ``N 2^level`` nodes with the rows ``config`` needs (built once).

        Parameters
        ----------
        level : int
            Refinement level, ``0 .. solve.max_refinements`` of the build config.
        config : Config, optional
            Whose limits decide the optional rows (default: the build config).

        Returns
        -------
        EpigraphNlp
            Levels above 0 use Ipopt's warm-start options (``mu_init = 1e-5``):
            they are solved from a coarser optimum and its multipliers.
        """
        cfg = self.config if config is None else config
        key = (int(level), limit_rows(cfg))
        nlp = self._nlps.get(key)
        if nlp is not None:
            return nlp
        opts = dict(self.ipopt_options)
        if level == 0:
            avg = self.evaluator.averages
        else:
            opts.setdefault("mu_init", 1e-5)
            opts.setdefault("warm_start_init_point", "yes")
            points = self.evaluator.averages.points * 2**level
            logger.info("building the efficiency NLP at N = %d nodes", points)
            avg = build_cycle_averages(self.model, harmonics=self.config.fourier.harmonics,
                                       points=points, tb_fraction=self.config.task.tb_fraction)
        nlp = build_epigraph_nlp(avg, ipopt_options=opts, springs=self.codesign,
                                 families=key[1])
        self._nlps[key] = nlp
        return nlp

    def level_of(self, nlp: EpigraphNlp) -> int:
        """Refinement level of one of this problem's NLPs (from its node count)."""
        return int(round(np.log2(nlp.points / self.evaluator.averages.points)))

    @property
    def codesign(self) -> bool:
        """Whether the parallel springs are decision variables (``[springs]`` co-design)."""
        return self.config.springs.mode == "codesign"

    def _config_for(self, config: Config | None) -> Config:
        if config is None:
            return self.config
        base = self.config
        if (config.fourier != base.fourier or config.quadrature != base.quadrature
                or config.task.tb_fraction != base.task.tb_fraction
                or (config.springs.mode == "codesign") != self.codesign):
            raise InputError(
                "config: fourier.harmonics, quadrature.points, task.tb_fraction and whether "
                "springs are co-designed must match the ones the EfficiencyProblem was built with"
            )
        top = base.solve.max_refinements
        if config.solve.max_refinements > top:
            raise InputError(
                f"config: solve.max_refinements must be <= {top}, the levels "
                f"the EfficiencyProblem was built with, got {config.solve.max_refinements}")
        check_efficiency_task(config)
        return config

    def parameters(self, config: Config, gamma: float) -> NDArray[np.float64]:
        """The NLP parameter vector ``(qAB, F, p, drive, rest_lo, rest_hi, gamma, W_scale)``."""
        W_out = check_efficiency_task(config)
        qA, qB = config.task.joint_endpoints(config.arm)
        drive = config.drive.to_vector(config.springs.fixed_vector())
        if config.drive.model == "mechanical":
            drive[0:2] = 0.0  # no copper loss and no regeneration: P = tau dq
            drive[6] = 0.0
        rr = np.asarray(config.springs.rest_range or ((0.0, 0.0), (0.0, 0.0)), float)
        return np.concatenate([qA, qB, config.task.force, config.arm.to_vector(), drive,
                               rr[:, 0], rr[:, 1], [gamma, W_out]])

    def solve(
        self,
        gamma: float,
        *,
        config: Config | None = None,
        ecd: bool = True,
        starts: int | None = None,
        seed: int | None = None,
        initial: Sequence[tuple[ArrayLike, float]] = (),
        fixed: Mapping[str, float] | None = None,
        strict: bool = False,
        screen: str | None = None,
        workers: int | None = None,
        level: int = 0,
    ) -> EfficiencyResult:
        """Screen, multi-start, cluster the optima, verify the best, refine if needed.

        The steps: :meth:`_gather_starts` (given starts, the padded
        lower-harmonic optimum, the screen's candidates, local starts);
        :meth:`_solve_many` (Ipopt from each, in ``workers`` processes);
        :meth:`_landscape` (distinct optima, each checked on the fine grid);
        :meth:`_select` (the best verified optimum; the best unverified ones
        are re-solved on refined nodes and win only if they then verify
        better).

        Parameters
        ----------
        gamma : float
            Second-law weight [-], > 0 (``gamma_21`` for the default problem).
        config : Config, optional
            Task, force, arm, drive and ``[solve]`` bounds of this solve
            (default: the build config).
        ecd : bool
            Impose the ECD class and second-law constraints.
        starts, seed : int, optional
            Override ``solve.starts`` (0 allowed with ``initial``) and ``solve.seed``.
        initial : sequence of (z, T)
            Extra starts tried first (e.g. another optimum).
        fixed : mapping, optional
            Hold free coefficients (by name, :meth:`BoundaryMap.free_names`)
            or ``"T"`` at given values: a reduced problem.
        strict : bool
            Raise :class:`SolverError` instead of warning on failure.
        screen : {"de", "random", "none"}, optional
            Override ``solve.screen``.
        workers : int, optional
            Override ``solve.workers``.
        level : int
            Refinement level the starts are solved on (``N 2^level`` nodes,
            0 to ``solve.max_refinements``); refinement goes on from there.
            A start that is the optimum of a related problem (another
            period, another drive) verified at some level is best solved
            on that level: on fewer nodes it may slide into a basin that
            cheats between them.

        Returns
        -------
        EfficiencyResult
        """
        cfg = self._config_for(config)
        st = cfg.solve
        gamma = v.positive("gamma", gamma)
        n_starts = st.starts if starts is None else v.integer("starts", starts, 0, 1000)
        seed = st.seed if seed is None else v.integer("seed", seed, 0)
        method = st.screen if screen is None else screen
        if method not in SCREENS:
            raise InputError(f"screen must be one of {', '.join(SCREENS)}, got {method!r}")
        n_workers = st.n_workers if workers is None else v.integer("workers", workers, 1, 256)
        base = v.integer("level", level, 0, st.max_refinements)
        par = self.parameters(cfg, gamma)
        ev = dataclasses.replace(self.evaluator, config=cfg, qA=par[0:2], qB=par[2:4])
        lo, hi = self._box(cfg, fixed)
        x_starts, origins, scr, low = self._gather_starts(
            cfg, gamma, ecd, par, lo, hi, n_starts, seed, initial, fixed, method, n_workers)
        if not x_starts:
            raise InputError("starts: 0 starts and no initial point: nothing to solve from")
        nlp0 = self.nlp_at(base, cfg)
        outcomes = self._solve_many(nlp0, cfg, par, lo, hi, ecd, x_starts, n_workers)
        records = tuple(StartOutcome(
            index=k, T0=float(T0), success=bool(o.success), status=o.status, message=o.message,
            eta_nodes=float(1.0 / o.f) if o.f > 0 else float("nan"),
            T=float(o.x[nlp0.n_free]), iterations=o.iterations, seconds=o.seconds,
            origin=origins[k]) for k, (o, (_, T0)) in enumerate(zip(outcomes, x_starts)))
        entries = self._landscape(ev, outcomes, cfg, gamma, ecd, base)
        best, nlp, report, level, refine_seconds, refined = self._select(
            ev, outcomes, entries, cfg, par, lo, hi, gamma, ecd, base)
        for j, (o_r, nlp_r, rep_r) in refined.items():
            k, _, opt = entries[j]
            z_r, T_r, _ = nlp_r.split(o_r.x)
            entries[j] = (k, rep_r, _optimum(rep_r, z_r, T_r, opt.starts))
        if low is not None and low.success:
            best, nlp, report, level, secs = self._from_lower(
                ev, low, (best, nlp, report, level), cfg, par, lo, hi, gamma, ecd)
            refine_seconds += secs
        seconds = [r.seconds for r in records]
        stats = {"iterations": best.iterations, "seconds": float(sum(seconds)),
                 "median_start_seconds": float(np.median(seconds)), "starts": len(records),
                 "converged": sum(o.success for o in outcomes), "points": nlp.points,
                 "refinements": level, "refinement_seconds": refine_seconds,
                 "workers": n_workers, "ipopt": dict(best.stats)}
        optima = tuple(sorted((opt for _, _, opt in entries), key=sort_key))
        result = self._result(best, nlp, report, ev, gamma, ecd, stats, records, lo, hi,
                              optima, scr)
        if not result.success:
            msg = (f"efficiency NLP ({'with' if ecd else 'without'} ECD) not verified: "
                   f"{result.status.value} ({result.message}); failed checks: "
                   f"{', '.join(report.failures) or 'none'}")
            if strict:
                raise SolverError(msg)
            warnings.warn(msg, ConvergenceWarning, stacklevel=2)
        return result

    def relax(self, result: EfficiencyResult, *, config: Config | None = None
              ) -> EfficiencyResult:
        """An ECD optimum as an answer of the problem without ECD (re-verified without it).

        The ECD optimum is feasible without the ECD rows, so the relaxed
        optimum is never worse than it; when a relaxed solve ends below it
        (a worse local optimum, or solver round-off), this is the better
        relaxed answer. Multipliers of the dropped rows are reported as 0.
        """
        cfg = self._config_for(config)
        st = cfg.solve
        qA, qB = cfg.task.joint_endpoints(cfg.arm)
        ev = dataclasses.replace(self.evaluator, config=cfg, qA=qA, qB=qB)
        q_lo, q_hi = position_bounds(cfg)
        rep = verify_solution(ev, result.trajectory, eta_nodes=result.eta_nodes, ecd=False,
                              phi_min=st.phi_min, gamma=result.gamma, tau_max=st.tau_max,
                              speed_max=st.speed_max, q_min=q_lo, q_max=q_hi,
                              eta_rtol=st.eta_rtol, spring=result.spring)
        dropped = ("ecd_class", "second_law")
        slacks = {k: (None if k in dropped else x) for k, x in result.constraint_slacks.items()}
        active = {k: (False if k in dropped else x) for k, x in result.active.items()}
        mult = {k: (0.0 if k in dropped else x) for k, x in result.multipliers.items()}
        ok = result.success and rep.passed
        return dataclasses.replace(
            result, ecd=False, success=ok,
            status=result.status if ok or not result.success else SolveStatus.UNVERIFIED,
            verification=rep, constraint_slacks=slacks, active=active, multipliers=mult,
            stats={**result.stats, "relaxed_from_ecd": True})

    # -- the steps of solve ----------------------------------------------------------------

    def _gather_starts(
        self, cfg: Config, gamma: float, ecd: bool, par: NDArray[np.float64],
        lo: NDArray[np.float64], hi: NDArray[np.float64], n_starts: int, seed: int,
        initial: Sequence[tuple[ArrayLike, float]], fixed: Mapping[str, float] | None,
        method: str, n_workers: int,
    ) -> tuple[list[tuple[NDArray[np.float64], float]], list[str], ScreenReport | None,
               EfficiencyResult | None]:
        """Starts in order: given, padded lower-harmonic optimum, screened, local.

        Also returns the lower-harmonic optimum (or ``None``).
        """
        nf = lo.size - 1
        out: list[tuple[NDArray[np.float64], float]] = []
        origins: list[str] = []

        def add(z: ArrayLike, T: float, origin: str) -> None:
            out.append((np.clip(np.asarray(z, float), lo[:nf], hi[:nf]),
                        float(np.clip(T, lo[nf], hi[nf]))))
            origins.append(origin)

        for i, (z, T) in enumerate(initial):
            add(v.array(f"initial[{i}].z", z, (nf,)), T, "initial")
        low = None
        if self.lower is not None and not fixed and (n_starts or method != "none"):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ConvergenceWarning)
                low = self.lower.solve(gamma, config=_lower_config(cfg), ecd=ecd,
                                       starts=n_starts, seed=seed, screen=method,
                                       workers=n_workers)
            if low.stats.get("converged", 0):
                add(pad_harmonics(low.c, self.evaluator.averages.bmap, par[0:2], par[2:4]),
                    low.T, "lower_harmonics")
        scr = None
        if method != "none" and cfg.solve.polish > 0:
            st = cfg.solve
            q_lo, q_hi = position_bounds(cfg)
            inf2 = np.full(2, np.inf)
            bounds = ScreenBounds(
                W_out=float(par[-1]), ecd=ecd, phi_min=st.phi_min, gamma=gamma,
                tau_max=inf2 if st.tau_max is None else np.array(st.tau_max),
                speed_max=inf2 if st.speed_max is None else np.array(st.speed_max),
                q_lo=q_lo, q_hi=q_hi)
            s_lo = lo.copy()
            s_hi = hi.copy()
            w = st.screen_half_width
            s_lo[:nf] = np.where(lo[:nf] < hi[:nf], np.maximum(lo[:nf], -w), lo[:nf])
            s_hi[:nf] = np.where(lo[:nf] < hi[:nf], np.minimum(hi[:nf], w), hi[:nf])
            count = st.polish * (_SPRING_SHORTLIST if self.codesign else 1)
            cands, scr = screen(self.screener, self._screen_par(cfg, par), s_lo, s_hi, bounds,
                                method=method,
                                budget=st.screen_budget, count=count, seed=seed,
                                order=np.r_[self.evaluator.averages.bmap.free_harmonics(), 0])
            if self.codesign:
                cands = self._rank_with_springs(cands, cfg, par, bounds)[:st.polish]
            for z, T in cands:
                add(z, T, "screen")
        rng = np.random.default_rng(seed)
        u = (np.arange(n_starts) + 0.5) / max(n_starts, 1)
        T0s = lo[nf] * (hi[nf] / lo[nf]) ** u  # geometric spread over [T_min, T_max]
        for k in range(n_starts):
            z0 = np.zeros(nf) if k == 0 else rng.uniform(-_Z_START_SCALE, _Z_START_SCALE, nf)
            add(z0, T0s[k], "local")
        return out, origins, scr, low

    def _screen_par(self, cfg: Config, par: NDArray[np.float64]) -> NDArray[np.float64]:
        """The screener's ``par``: the NLP's, and with co-design the rest range and ``k_max``."""
        if self.screener.n_par == SCREEN_PARAMS:
            return par
        k_max = np.asarray(cfg.springs.stiffness_max or (0.0, 0.0), float)
        return np.concatenate([par[:SCREEN_PARAMS + 4], k_max])

    def _rank_with_springs(self, cands: list[tuple[NDArray[np.float64], float]], cfg: Config,
                           par: NDArray[np.float64], bounds: ScreenBounds
                           ) -> list[tuple[NDArray[np.float64], float]]:
        """Screened candidates re-ranked by their merit with each one's exact best spring.

        The screen ranks each motion with its least-squares spring
        (:func:`ecd_opt.batch.screen_spring`, or none when that is worse); the
        spring changes only the input energy (the ECD rows do not depend on
        it), so each short-listed candidate's ``E_in`` is replaced by that of
        its exact best spring (the inner convex solve) and the merit
        recomputed.
        """
        if not cands:
            return cands
        X = np.array([np.concatenate([z, [T]]) for z, T in cands])
        fig = self.screener.evaluate(X, self._screen_par(cfg, par))
        for i, (z, T) in enumerate(cands):
            res = self.nlp.best_spring(z, T, par, cfg.springs.stiffness_max,
                                       cfg.springs.rest_range)
            if res is not None:
                fig[i, 0] = res.E_in_nodes
        order = np.argsort(merit(fig, bounds), kind="stable")
        return [cands[i] for i in order]

    def _solve_many(self, nlp: EpigraphNlp, cfg: Config, par: NDArray[np.float64],
                    lo: NDArray[np.float64], hi: NDArray[np.float64], ecd: bool,
                    x_starts: Sequence[tuple[NDArray[np.float64], float]],
                    workers: int) -> list[Any]:
        """Ipopt from every start (in order), serially or in worker processes."""
        lbx, ubx, lbg, ubg = self._bounds(nlp, cfg, lo, hi, ecd)
        tasks: list[Task] = [(self._x0(nlp, cfg, par, z0, T0), lbx, ubx, lbg, ubg)
                             for z0, T0 in x_starts]
        return solve_starts(nlp.solver, par, tasks, workers)

    def _landscape(self, ev: Evaluator, outcomes: Sequence[Any], cfg: Config, gamma: float,
                   ecd: bool, base: int = 0
                   ) -> list[tuple[int, VerificationReport, LocalOptimum]]:
        """Distinct optima of the converged starts (best node ``eta`` first), each verified."""
        nlp = self.nlp_at(base, cfg)
        good = [k for k, o in enumerate(outcomes) if o.success]
        zs = [nlp.split(outcomes[k].x)[0] for k in good]
        cs = [ev.averages.bmap.coefficients(z, ev.qA, ev.qB) for z in zs]
        Ts = [nlp.split(outcomes[k].x)[1] for k in good]
        groups = cluster(cs, Ts, [-outcomes[k].f for k in good])
        entries = []
        for g in groups:
            k = good[g[0]]
            rep = self._verify(ev, nlp, outcomes[k], cfg, gamma, ecd)
            entries.append((k, rep, _optimum(rep, zs[g[0]], Ts[g[0]],
                                             tuple(good[i] for i in g))))
        return entries

    def _select(self, ev: Evaluator, outcomes: Sequence[Any],
                entries: Sequence[tuple[int, VerificationReport, LocalOptimum]], cfg: Config,
                par: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64],
                gamma: float, ecd: bool, base: int = 0
                ) -> tuple[Any, EpigraphNlp, VerificationReport, int, float,
                           dict[int, tuple[Any, EpigraphNlp, VerificationReport]]]:
        """The best verified optimum, after refining the promising unverified ones.

        Also returns the refined solves by entry index (their figures replace
        the base-node ones in the landscape).
        """
        nlp0 = self.nlp_at(base, cfg)
        chosen: tuple[Any, EpigraphNlp, VerificationReport, int] | None = None
        best_eta = -np.inf
        for k, rep, _ in entries:
            if rep.passed and rep.eta_fine > best_eta:
                chosen, best_eta = (outcomes[k], nlp0, rep, base), rep.eta_fine
        refined: dict[int, tuple[Any, EpigraphNlp, VerificationReport]] = {}
        fallback: tuple[Any, EpigraphNlp, VerificationReport, int] | None = None
        seconds, tried = 0.0, 0
        for j, (k, rep, _) in enumerate(entries):  # best node eta first
            if tried >= _REFINE_CANDIDATES:
                break
            if rep.passed or not rep.needs_refinement or not rep.eta_nodes > best_eta:
                continue
            tried += 1
            o, nlp, rep_r, level, secs = self._refine_from(ev, outcomes[k], nlp0, base, rep,
                                                          cfg, par, lo, hi, gamma, ecd)
            seconds += secs
            if o.success:
                refined[j] = (o, nlp, rep_r)
            if o.success and rep_r.passed and rep_r.eta_fine > best_eta:
                chosen, best_eta = (o, nlp, rep_r, level), rep_r.eta_fine
            elif fallback is None:
                fallback = (o, nlp, rep_r, level)
        if chosen is None:
            chosen = fallback
        if chosen is None:  # nothing converged, or nothing refinable: the best iterate
            good = [k for k, o in enumerate(outcomes) if o.success]
            if good:
                best_k = min(good, key=lambda k: outcomes[k].f)
            else:
                counts = Counter(o.status for o in outcomes)
                common = counts.most_common(1)[0][0]
                best_k = next(k for k, o in enumerate(outcomes) if o.status == common)
            o = outcomes[best_k]
            chosen = (o, nlp0, self._verify(ev, nlp0, o, cfg, gamma, ecd), base)
        return (*chosen, seconds, refined)

    def _from_lower(self, ev: Evaluator, low: EfficiencyResult,
                    chosen: tuple[Any, EpigraphNlp, VerificationReport, int], cfg: Config,
                    par: NDArray[np.float64], lo: NDArray[np.float64],
                    hi: NDArray[np.float64], gamma: float, ecd: bool
                    ) -> tuple[Any, EpigraphNlp, VerificationReport, int, float]:
        """More harmonics never lose: re-solve from the padded lower optimum at its own nodes.

        The verified lower-harmonic optimum, padded, is a feasible motion of
        this problem; solved on the node count where it was verified (not the
        base nodes, where it may slide into a basin that cheats between
        nodes), it gives a local optimum at least as good. Failing that, the
        padded optimum itself (:meth:`_padded_outcome`) is the answer. Either
        replaces ``chosen`` when it verifies better.
        """
        level = min(int(low.stats.get("refinements", 0)), cfg.solve.max_refinements)
        nlp = self.nlp_at(level, cfg)
        z0 = pad_harmonics(low.c, self.evaluator.averages.bmap, par[0:2], par[2:4])
        o = self._solve_at(nlp, cfg, par, lo, hi, ecd, z0, low.T)
        rep = self._verify(ev, nlp, o, cfg, gamma, ecd)
        secs = o.seconds
        o, nlp, rep, level_r, more = self._refine_from(ev, o, nlp, level, rep, cfg, par, lo, hi,
                                                      gamma, ecd)
        secs += more
        for cand in ((o, nlp, rep, level_r),
                     self._padded_outcome(ev, low, z0, level, cfg, par, gamma, ecd)):
            c_o, _, c_rep, _ = cand
            best_o, _, best_rep, _ = chosen
            if c_o.success and c_rep.passed and (not (best_o.success and best_rep.passed)
                                                 or c_rep.eta_fine > best_rep.eta_fine):
                chosen = cand
        return (*chosen, secs)

    def _padded_outcome(self, ev: Evaluator, low: EfficiencyResult, z0: NDArray[np.float64],
                        level: int, cfg: Config, par: NDArray[np.float64], gamma: float,
                        ecd: bool) -> tuple[NlpOutcome, EpigraphNlp, VerificationReport, int]:
        """The padded lower optimum itself as an outcome at ``level`` (its own multipliers).

        The same motion as the verified lower optimum, so it verifies the
        same: the guarantee when no Ipopt solve of this problem does better.
        """
        nlp = self.nlp_at(level, cfg)
        x = np.concatenate([z0, [low.T], np.maximum(
            np.asarray(nlp.node_powers(z0, low.T, par)), 0.0).T.ravel()])
        E_in = float(nlp.averages(x, par)[0])
        lam_x, lam_g = np.zeros(nlp.nx), np.zeros(nlp.ng)
        lam_x[nlp.n_free] = low.multipliers.get("T", 0.0)
        for row in ("ecd_class", "second_law"):
            lam_g[nlp.rows[row]] = low.multipliers.get(row, 0.0)
        o = NlpOutcome(success=True, status=low.status,
                       message=f"{low.message} (lower-harmonic optimum, padded)", x=x,
                       f=E_in / float(par[-1]), g=np.zeros(nlp.ng), lam_x=lam_x, lam_g=lam_g,
                       iterations=0, seconds=0.0, stats={"iter_count": 0})
        return o, nlp, self._verify(ev, nlp, o, cfg, gamma, ecd), level

    def _refine_from(self, ev: Evaluator, o: Any, nlp: EpigraphNlp, level: int,
                     rep: VerificationReport, cfg: Config, par: NDArray[np.float64],
                     lo: NDArray[np.float64], hi: NDArray[np.float64], gamma: float, ecd: bool
                     ) -> tuple[Any, EpigraphNlp, VerificationReport, int, float]:
        """Re-solve on more nodes from ``o`` (solved at ``level``) until the fine-grid
        check passes; each refined solve starts from the coarser one's point.

        The next level is :func:`next_level`: when only the efficiency check
        failed, the first level where the gap is predicted below half the
        tolerance (it may skip a level), else the next one. Multipliers are
        not carried over: spread to the finer nodes they cost 0.97x to 2.6x
        the iterations of zero multipliers (``benchmarks/bench_refine.py``).
        """
        seconds = 0.0
        while (o.success and not rep.passed and rep.needs_refinement
               and level < cfg.solve.max_refinements):
            level = next_level(rep, level, cfg.solve.max_refinements, cfg.solve.eta_rtol)
            logger.info("fine-grid check failed (%s): refining to level %d",
                        ", ".join(rep.failures), level)
            nlp_r = self.nlp_at(level, cfg)
            z_b, T_b, _ = nlp.split(o.x)
            o = self._solve_at(nlp_r, cfg, par, lo, hi, ecd, z_b, T_b, sp0=nlp.spring_of(o.x))
            seconds += o.seconds
            nlp = nlp_r
            rep = self._verify(ev, nlp, o, cfg, gamma, ecd)
        return o, nlp, rep, level, seconds

    # -- internals -------------------------------------------------------------------------

    def _box(self, cfg: Config, fixed: Mapping[str, float] | None
             ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        st = cfg.solve
        names = self.evaluator.averages.bmap.free_names()
        nf = len(names)
        lo = np.concatenate([np.full(nf, -st.z_max), [st.T_min]])
        hi = np.concatenate([np.full(nf, st.z_max), [st.T_max]])
        for key, val in (fixed or {}).items():
            if key == "T":
                x = v.in_closed("fixed.T", val, st.T_min, st.T_max)
                lo[nf] = hi[nf] = x
            elif key in names:
                x = v.in_closed(f"fixed.{key}", val, -st.z_max, st.z_max)
                lo[names.index(key)] = hi[names.index(key)] = x
            else:
                raise InputError(f"fixed: unknown coefficient {key!r}; allowed: T, "
                                 f"{', '.join(names)}")
        return lo, hi

    def _bounds(self, nlp: EpigraphNlp, cfg: Config, lo: NDArray[np.float64],
                hi: NDArray[np.float64], ecd: bool) -> tuple[NDArray[np.float64], ...]:
        """``lbx, ubx, lbg, ubg`` of the NLP for this solve."""
        st = cfg.solve
        N = nlp.points
        lbx = np.concatenate([lo, np.zeros(2 * N)])
        ubx = np.concatenate([hi, np.full(2 * N, np.inf)])
        if nlp.springs:  # co-design: (k, k q0) within their bounds
            sp_lo, sp_hi = spring_bounds(cfg)
            lbx, ubx = np.concatenate([lbx, sp_lo]), np.concatenate([ubx, sp_hi])
        lbg = np.full(nlp.ng, -np.inf)
        ubg = np.full(nlp.ng, np.inf)
        lbg[nlp.rows["epigraph"]] = 0.0
        if ecd:
            lbg[nlp.rows["ecd_class"]] = st.phi_min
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
        return lbx, ubx, lbg, ubg

    def _x0(self, nlp: EpigraphNlp, cfg: Config, par: NDArray[np.float64],
            z0: NDArray[np.float64], T0: float,
            sp0: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """Start vector; with co-design the spring is the exact best spring of ``(z0, T0)``."""
        if not nlp.springs:
            return np.concatenate([z0, [T0], nlp.slack_start(z0, T0, par)])
        if sp0 is None:
            sp0 = nlp.spring_seed(z0, T0, par, cfg.springs.stiffness_max, cfg.springs.rest_range)
        return np.concatenate([z0, [T0], nlp.slack_start(z0, T0, with_spring(par, sp0)), sp0])

    def _solve_at(self, nlp: EpigraphNlp, cfg: Config, par: NDArray[np.float64],
                  lo: NDArray[np.float64], hi: NDArray[np.float64], ecd: bool,
                  z0: NDArray[np.float64], T0: float,
                  sp0: NDArray[np.float64] | None = None,
                  lam: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None) -> Any:
        """One Ipopt solve of ``nlp`` from ``(z0, T0)`` (optionally warm multipliers)."""
        lbx, ubx, lbg, ubg = self._bounds(nlp, cfg, lo, hi, ecd)
        x0 = self._x0(nlp, cfg, par, z0, T0, sp0)
        lam_x0, lam_g0 = (None, None) if lam is None else lam
        return nlp.solver.solve(x0, p=par, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg,
                                lam_x0=lam_x0, lam_g0=lam_g0)

    def _verify(self, ev: Evaluator, nlp: EpigraphNlp, o: Any, cfg: Config, gamma: float,
                ecd: bool) -> VerificationReport:
        z, T, _ = nlp.split(o.x)
        st = cfg.solve
        eta_nodes = 1.0 / o.f if o.f > 0 else float("nan")
        q_lo, q_hi = position_bounds(cfg)
        return verify_solution(ev, ev.trajectory(z, T), eta_nodes=eta_nodes, ecd=ecd,
                               phi_min=st.phi_min, gamma=gamma, tau_max=st.tau_max,
                               speed_max=st.speed_max, q_min=q_lo, q_max=q_hi,
                               eta_rtol=st.eta_rtol, spring=nlp.spring_of(o.x))

    def _result(self, o: Any, nlp: EpigraphNlp, rep: VerificationReport, ev: Evaluator,
                gamma: float, ecd: bool, stats: dict[str, Any],
                records: tuple[StartOutcome, ...], lo: NDArray[np.float64],
                hi: NDArray[np.float64], optima: tuple[LocalOptimum, ...] = (),
                scr: ScreenReport | None = None) -> EfficiencyResult:
        z, T, _ = nlp.split(o.x)
        cfg = ev.config
        st = cfg.solve
        e = rep.evaluation
        if o.success and rep.passed:
            status = o.status
        elif o.success:
            status = SolveStatus.UNVERIFIED
        else:
            status = o.status
        nf = nlp.n_free
        lam_T = float(o.lam_x[nf])
        mult = {"ecd_class": float(o.lam_g[nlp.rows["ecd_class"]][0]),
                "second_law": float(o.lam_g[nlp.rows["second_law"]][0]),
                "T": lam_T}
        slacks: dict[str, float | None] = {
            "T_min": T - float(lo[nf]), "T_max": float(hi[nf]) - T,
            "ecd_class": e.phi12_avg - st.phi_min if ecd else None,
            "second_law": -rep.second_law if ecd else None,
            "torque": (float(min(st.tau_max[i] - rep.max_abs_tau[i] for i in range(2)))
                       if st.tau_max is not None else None),
            "speed": (float(min(st.speed_max[i] - rep.max_abs_speed[i] for i in range(2)))
                      if st.speed_max is not None else None),
        }
        e_scale = abs(e.E1_avg) + abs(e.E2_avg)
        active = {
            "ecd_class": ecd and e.phi12_avg - st.phi_min <= _ACTIVE_TOL,
            # phi12 (E1 - gamma E2) <= 0 is implied by phi12 >= 0 while E1 < gamma E2
            "second_law": ecd and e.E1_avg - gamma * e.E2_avg >= -_ACTIVE_TOL * e_scale,
            "T": min(T - float(lo[nf]), float(hi[nf]) - T) <= _ACTIVE_TOL,
        }
        return EfficiencyResult(
            success=bool(o.success and rep.passed), status=status, message=o.message,
            stats=stats, ecd=ecd, gamma=gamma, phi_min=st.phi_min,
            model=cfg.efficiency.model, z=z, c=ev.averages.bmap.coefficients(z, ev.qA, ev.qB),
            T=T, eta=e.eta, E_in=e.E_in, W_out=e.W_out, eta_nodes=rep.eta_nodes,
            E1_avg=e.E1_avg, E2_avg=e.E2_avg, phi12_avg=e.phi12_avg,
            energy_ratio=e.E1_avg / e.E2_avg, second_law=rep.second_law,
            work_net=np.asarray(e.work_net, float), constraint_slacks=slacks,
            multipliers=mult, active=active, starts=records, verification=rep, config=cfg,
            local_optima=optima, screen=scr,
            spring=_spring_or(nlp.spring_of(o.x), ev.spring_vector()),
            warm_start=WarmStart(level=self.level_of(nlp), x=np.asarray(o.x, float),
                                 lam_x=np.asarray(o.lam_x, float),
                                 lam_g=np.asarray(o.lam_g, float)),
        )


def _spring_or(spring: NDArray[np.float64] | None,
               fixed: NDArray[np.float64]) -> NDArray[np.float64]:
    return fixed if spring is None else spring


def _optimum(rep: VerificationReport, z: NDArray[np.float64], T: float,
             starts: tuple[int, ...]) -> LocalOptimum:
    """A landscape entry from the fine-grid check of one optimum."""
    e = rep.evaluation
    return LocalOptimum(
        eta=e.eta, eta_nodes=rep.eta_nodes, T=T, phi12_avg=e.phi12_avg, E1_avg=e.E1_avg,
        E2_avg=e.E2_avg, energy_ratio=e.E1_avg / e.E2_avg, count=len(starts),
        elbow_flip=bool(rep.q_range[1][0] < 0.0 < rep.q_range[1][1]),
        tau_peak=rep.max_abs_tau, verified=rep.passed, starts=starts, z=np.asarray(z, float))


def _lower_config(config: Config) -> Config:
    """``config`` with :data:`BASE_HARMONICS` harmonics (the seed problem)."""
    return dataclasses.replace(config, fourier=FourierSettings(BASE_HARMONICS))


def pad_harmonics(c: ArrayLike, bmap: BoundaryMap, qA: ArrayLike, qB: ArrayLike
                  ) -> NDArray[np.float64]:
    """Free coefficients (of ``bmap``) of the lower-harmonic motion ``c`` padded with zeros.

    The padded motion is the same motion: it meets the same boundary
    conditions, so it is a feasible start of the problem with more harmonics.
    """
    c = np.asarray(c, float)
    m_lo = (c.size // 2 - 1) // 2
    m_hi = bmap.basis.harmonics
    if m_lo > m_hi:
        raise InputError(f"cannot pad {m_lo} harmonics to {m_hi}")
    cj = c.reshape(2, 2 * m_lo + 1)
    out = np.zeros((2, 2 * m_hi + 1))
    out[:, : m_lo + 1] = cj[:, : m_lo + 1]
    out[:, m_hi + 1 : m_hi + 1 + m_lo] = cj[:, m_lo + 1 :]
    qab = np.concatenate([np.asarray(qA, float), np.asarray(qB, float)])
    z, *_ = np.linalg.lstsq(bmap.Ns, out.ravel() - bmap.S @ qab, rcond=None)
    return np.asarray(z, float)


def efficiency_key(config: Config) -> tuple[Any, ...]:
    """Structural key of the efficiency NLP of ``config`` (what :meth:`EfficiencyProblem.build`
    bakes in; everything else is a parameter or a bound of its solves)."""
    st = config.solve
    return ("efficiency", config.fourier.harmonics, config.quadrature.points,
            config.task.tb_fraction, st.fine_factor, st.max_refinements, st.tol, st.max_iter,
            config.springs.mode == "codesign")


def shared_problem(config: Config) -> EfficiencyProblem:
    """The efficiency NLP for ``config``'s structural key, built once per process
    (:mod:`ecd_opt._cache`; for worker tasks).

    Solve it with ``solve(gamma, config=config)``: arm, task, force, drive
    and bounds are parameters of the built NLP.
    """
    return cached(efficiency_key(config),
                  lambda: EfficiencyProblem.build(config, model=shared_arm_model()))


def solve_efficiency(
    config: Config | None = None,
    gamma: float | None = None,
    *,
    ecd: bool = True,
    model: ArmModel | None = None,
    strict: bool = False,
) -> EfficiencyResult:
    """Build the problem and solve it once (the common case in a few lines).

    ``gamma`` defaults to ``config.solve.gamma``; when neither is given,
    ``gamma_21`` is computed with :func:`ecd_opt.gamma.solve_gamma` on the
    same config, exactly as ``ecd-opt solve`` does. The result carries its
    config: ``solve_efficiency().plot()`` and ``.series()`` need nothing else.
    ``strict=True`` raises :class:`SolverError` when gamma or the optimum is
    not converged and verified.

    Parameters
    ----------
    config : Config, optional
        The run (default: the embedded one).
    gamma : float, optional
        Second-law weight [-] (default ``config.solve.gamma``, else computed).
    ecd : bool
        Impose the ECD class and second-law constraints.
    model : ArmModel, optional
        Reuse a built model.
    strict : bool
        Raise :class:`SolverError` on failure.

    Returns
    -------
    EfficiencyResult
        The verified optimum (check ``success``).
    """
    config = Config() if config is None else config
    check_efficiency_task(config)
    model = build_arm_model() if model is None else model
    g = config.solve.gamma if gamma is None else v.positive("gamma", gamma)
    if g is None:
        g = solve_gamma(config, model=model, strict=strict).gamma_21
    return EfficiencyProblem.build(config, model=model).solve(g, ecd=ecd, strict=strict)
