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
from ..averages import build_cycle_averages
from ..config.core import Config
from ..errors import ConvergenceWarning, InputError, SolverError
from ..evaluate import Evaluator
from ..fourier import FourierTrajectory
from ..gamma import solve_gamma
from ..model import ArmModel, build_arm_model
from ..result import ResultContract, StartRecord
from ..series import TrajectorySeries, trajectory_series
from ..status import SolveStatus
from ._epigraph import EpigraphNlp, build_epigraph_nlp, with_spring
from .springs import spring_bounds
from .verification import VerificationReport, verify_solution

__all__ = ["EfficiencyProblem", "EfficiencyResult", "StartOutcome", "solve_efficiency",
           "check_efficiency_task"]

logger = logging.getLogger(__name__)

_Z_START_SCALE = 0.1  # rad, spread of the random z starts
_ACTIVE_TOL = 1e-5  # distance [W, -, s] within which a constraint counts as binding


#: the start record of the efficiency multi-start (one type for every multi-start)
StartOutcome = StartRecord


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
    _json_exclude: ClassVar[tuple[str, ...]] = ("config",)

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
        if ver is not None:
            fails = ", ".join(ver.failures) or "none"
            lines.append(f"fine grid ({ver.fine_points} nodes): failed checks {fails}")
        return "\n".join(lines)


def check_efficiency_task(config: Config) -> float:
    """Return ``W_out`` [J] of the config's task, raising unless it is > 0."""
    w = config.task.W_out
    if not w > 0.0:
        raise InputError(
            f"task: W_out = -F.(B-A) = {w:.6g} J must be > 0 for an efficiency problem "
            "(the force must oppose the motion from A to B)"
        )
    return w


@dataclass(frozen=True)
class EfficiencyProblem:
    """The efficiency NLP built once for one config's Fourier basis and nodes.

    Use :meth:`build`, then :meth:`solve` as often as needed (with another
    ``config`` for a sweep over the force, arm, drive or ``[solve]`` bounds;
    its harmonics, nodes and ``tb_fraction`` must match).
    """

    config: Config
    model: ArmModel
    evaluator: Evaluator
    ipopt_options: dict[str, Any]
    _levels: dict[int, EpigraphNlp] = field(default_factory=dict, repr=False)

    @classmethod
    def build(
        cls,
        config: Config | None = None,
        *,
        model: ArmModel | None = None,
        ipopt_options: Mapping[str, Any] | None = None,
    ) -> EfficiencyProblem:
        """Build the arm model (unless given), the fine-grid evaluator and the NLP.

        Raises
        ------
        InputError
            For ``W_out <= 0``, a fine grid not finer than the most refined
            nodes, or an unknown Ipopt option.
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
        prob = cls(config=config, model=model, evaluator=ev, ipopt_options=opts)
        prob._levels[0] = build_epigraph_nlp(ev.averages, ipopt_options=opts,
                                             springs=prob.codesign)
        return prob

    @property
    def nlp(self) -> EpigraphNlp:
        """The NLP at the configured node count."""
        return self._levels[0]

    @property
    def codesign(self) -> bool:
        """Whether the parallel springs are decision variables (``[springs]`` co-design)."""
        return self.config.springs.mode == "codesign"

    def _level(self, level: int) -> EpigraphNlp:
        if level not in self._levels:
            points = self.evaluator.averages.points * 2**level
            avg = build_cycle_averages(self.model, harmonics=self.config.fourier.harmonics,
                                       points=points, tb_fraction=self.config.task.tb_fraction)
            opts = dict(self.ipopt_options)
            opts.setdefault("mu_init", 1e-5)
            opts.setdefault("warm_start_init_point", "yes")
            logger.info("building the efficiency NLP at N = %d nodes", points)
            self._levels[level] = build_epigraph_nlp(avg, ipopt_options=opts,
                                                     springs=self.codesign)
        return self._levels[level]

    def _config_for(self, config: Config | None) -> Config:
        if config is None:
            return self.config
        base = self.config
        if (config.fourier != base.fourier or config.quadrature != base.quadrature
                or config.task.tb_fraction != base.task.tb_fraction
                or (config.springs.mode == "codesign") != self.codesign):
            raise InputError(
                "config: fourier.harmonics, quadrature.points and task.tb_fraction must match "
                "the ones the EfficiencyProblem was built with"
            )
        return config

    def parameters(self, config: Config, gamma: float) -> NDArray[np.float64]:
        """The NLP parameter vector ``(qAB, F, p, drive, gamma, W_scale, rest_lo, rest_hi)``."""
        W_out = check_efficiency_task(config)
        qA, qB = config.task.joint_endpoints(config.arm)
        drive = config.drive.to_vector(config.springs.fixed_vector())
        if config.drive.model == "mechanical":
            drive[0:2] = 0.0  # no copper loss and no regeneration: P = tau dq
            drive[6] = 0.0
        rr = np.asarray(config.springs.rest_range or ((0.0, 0.0), (0.0, 0.0)), float)
        return np.concatenate([qA, qB, config.task.force, config.arm.to_vector(), drive,
                               [gamma, W_out], rr[:, 0], rr[:, 1]])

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
    ) -> EfficiencyResult:
        """Multi-start, pick the best converged start, verify, refine if needed.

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
            Override ``solve.starts`` and ``solve.seed``.
        initial : sequence of (z, T)
            Extra starts tried first (e.g. another optimum).
        fixed : mapping, optional
            Hold free coefficients (by name, :meth:`BoundaryMap.free_names`)
            or ``"T"`` at given values: a reduced problem.
        strict : bool
            Raise :class:`SolverError` instead of warning on failure.

        Returns
        -------
        EfficiencyResult
        """
        cfg = self._config_for(config)
        st = cfg.solve
        gamma = v.positive("gamma", gamma)
        n_starts = st.starts if starts is None else v.integer("starts", starts, 1, 1000)
        seed = st.seed if seed is None else v.integer("seed", seed, 0)
        par = self.parameters(cfg, gamma)
        ev = dataclasses.replace(self.evaluator, config=cfg, qA=par[0:2], qB=par[2:4])
        lo, hi = self._box(cfg, fixed)
        x_starts = self._starts(lo, hi, n_starts, seed, initial)

        nlp0 = self.nlp
        outcomes = []
        records = []
        for k, (z0, T0) in enumerate(x_starts):
            o = self._solve_at(nlp0, cfg, par, lo, hi, ecd, z0, T0)
            outcomes.append(o)
            records.append(StartOutcome(
                index=k, T0=float(T0), success=bool(o.success), status=o.status, message=o.message,
                eta_nodes=float(1.0 / o.f) if o.f > 0 else float("nan"),
                T=float(o.x[nlp0.n_free]), iterations=o.iterations, seconds=o.seconds))
        good = [k for k, o in enumerate(outcomes) if o.success]
        if good:
            best_k = min(good, key=lambda k: outcomes[k].f)
        else:
            counts = Counter(o.status for o in outcomes)
            common = counts.most_common(1)[0][0]
            best_k = next(k for k, o in enumerate(outcomes) if o.status == common)
        best, nlp, level = outcomes[best_k], nlp0, 0
        refine_seconds = 0.0
        report = self._verify(ev, nlp, best, cfg, gamma, ecd)
        while (best.success and not report.passed and report.needs_refinement
               and level < st.max_refinements):
            level += 1
            logger.info("fine-grid check failed (%s): refining to level %d",
                        ", ".join(report.failures), level)
            nlp_r = self._level(level)
            z_b, T_b, _ = nlp.split(best.x)
            o = self._solve_at(nlp_r, cfg, par, lo, hi, ecd, z_b, T_b,
                               sp0=nlp.spring_of(best.x))
            refine_seconds += o.seconds
            if not o.success:
                best, nlp = o, nlp_r
                report = self._verify(ev, nlp, best, cfg, gamma, ecd)
                break
            best, nlp = o, nlp_r
            report = self._verify(ev, nlp, best, cfg, gamma, ecd)
        seconds = [r.seconds for r in records]
        stats = {"iterations": best.iterations, "seconds": float(sum(seconds)),
                 "median_start_seconds": float(np.median(seconds)), "starts": len(records),
                 "converged": len(good), "points": nlp.points, "refinements": level,
                 "refinement_seconds": refine_seconds,
                 "ipopt": dict(best.stats)}
        result = self._result(best, nlp, report, ev, gamma, ecd, stats, tuple(records), lo, hi)
        if not result.success:
            msg = (f"efficiency NLP ({'with' if ecd else 'without'} ECD) not verified: "
                   f"{result.status.value} ({result.message}); failed checks: "
                   f"{', '.join(report.failures) or 'none'}")
            if strict:
                raise SolverError(msg)
            warnings.warn(msg, ConvergenceWarning, stacklevel=2)
        return result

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

    def _starts(self, lo: NDArray[np.float64], hi: NDArray[np.float64], n: int, seed: int,
                initial: Sequence[tuple[ArrayLike, float]]
                ) -> list[tuple[NDArray[np.float64], float]]:
        nf = lo.size - 1
        out: list[tuple[NDArray[np.float64], float]] = []
        for i, (z, T) in enumerate(initial):
            zz = v.array(f"initial[{i}].z", z, (nf,))
            out.append((np.clip(zz, lo[:nf], hi[:nf]), float(np.clip(T, lo[nf], hi[nf]))))
        rng = np.random.default_rng(seed)
        u = (np.arange(n) + 0.5) / n
        T0s = lo[nf] * (hi[nf] / lo[nf]) ** u  # geometric spread over [T_min, T_max]
        for k in range(n):
            z0 = np.zeros(nf) if k == 0 else rng.uniform(-_Z_START_SCALE, _Z_START_SCALE, nf)
            out.append((np.clip(z0, lo[:nf], hi[:nf]), float(T0s[k])))
        return out

    def _solve_at(self, nlp: EpigraphNlp, cfg: Config, par: NDArray[np.float64],
                  lo: NDArray[np.float64], hi: NDArray[np.float64], ecd: bool,
                  z0: NDArray[np.float64], T0: float,
                  sp0: NDArray[np.float64] | None = None) -> Any:
        st = cfg.solve
        N = nlp.points
        x0 = np.concatenate([z0, [T0], nlp.slack_start(z0, T0, par)])
        lbx = np.concatenate([lo, np.zeros(2 * N)])
        ubx = np.concatenate([hi, np.full(2 * N, np.inf)])
        if nlp.springs:  # co-design: (k, k q0) variables, seeded with the best spring
            if sp0 is None:
                sp0 = nlp.spring_seed(z0, T0, par, cfg.springs.stiffness_max,
                                      cfg.springs.rest_range)
            x0 = np.concatenate([x0[:nlp.n_free + 1],
                                 nlp.slack_start(z0, T0, with_spring(par, sp0)), sp0])
            sp_lo, sp_hi = spring_bounds(cfg)
            lbx, ubx = np.concatenate([lbx, sp_lo]), np.concatenate([ubx, sp_hi])
        lbg = np.full(nlp.ng, -np.inf)
        ubg = np.full(nlp.ng, np.inf)
        lbg[nlp.rows["epigraph"]] = 0.0
        if ecd:
            lbg[nlp.rows["ecd_class"]] = st.phi_min
            ubg[nlp.rows["second_law"]] = 0.0
        if st.tau_max is not None:
            lim = np.tile(st.tau_max, N)
            lbg[nlp.rows["torque"]], ubg[nlp.rows["torque"]] = -lim, lim
        if st.speed_max is not None:
            lim = np.tile(st.speed_max, N)
            lbg[nlp.rows["speed"]], ubg[nlp.rows["speed"]] = -lim, lim
        if nlp.springs:
            lbg[nlp.rows["spring_rest"]] = 0.0
        return nlp.solver.solve(x0, p=par, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)

    def _verify(self, ev: Evaluator, nlp: EpigraphNlp, o: Any, cfg: Config, gamma: float,
                ecd: bool) -> VerificationReport:
        z, T, _ = nlp.split(o.x)
        st = cfg.solve
        eta_nodes = 1.0 / o.f if o.f > 0 else float("nan")
        return verify_solution(ev, ev.trajectory(z, T), eta_nodes=eta_nodes, ecd=ecd,
                               phi_min=st.phi_min, gamma=gamma, tau_max=st.tau_max,
                               speed_max=st.speed_max, eta_rtol=st.eta_rtol,
                               spring=nlp.spring_of(o.x))

    def _result(self, o: Any, nlp: EpigraphNlp, rep: VerificationReport, ev: Evaluator,
                gamma: float, ecd: bool, stats: dict[str, Any],
                records: tuple[StartOutcome, ...], lo: NDArray[np.float64],
                hi: NDArray[np.float64]) -> EfficiencyResult:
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
            multipliers=mult, active=active, starts=records, verification=rep,
            spring=_spring_or(nlp.spring_of(o.x), ev.spring_vector()),
            config=cfg,
        )


def _spring_or(spring: NDArray[np.float64] | None,
               fixed: NDArray[np.float64]) -> NDArray[np.float64]:
    return fixed if spring is None else spring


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
    """
    config = Config() if config is None else config
    check_efficiency_task(config)
    model = build_arm_model() if model is None else model
    g = config.solve.gamma if gamma is None else gamma
    if g is None:
        g = solve_gamma(config, model=model, strict=strict).gamma_21
    return EfficiencyProblem.build(config, model=model).solve(g, ecd=ecd, strict=strict)
