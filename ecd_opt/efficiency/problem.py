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
nodes). The solver is built once per node count (:mod:`ecd_opt.efficiency.levels`);
the force, arm, drive, ``gamma``, ``phi_min``, limits and ``T`` bounds are NLP
parameters or bounds, so sweeps re-solve without rebuilding.

:meth:`EfficiencyProblem.solve` runs the solve as named stages, each its
own module with a small frozen value between them:

1. with more than :data:`BASE_HARMONICS` harmonics, the global optimum of
   the :data:`BASE_HARMONICS`-harmonic problem; padded, it is the start of a
   continuation (:meth:`EfficiencyProblem.continue_from`) and a guarantee;
2. starts (:mod:`~ecd_opt.efficiency.starts`: given, screened by the global
   phase :mod:`~ecd_opt.efficiency.screen`, local; or, continuing, the
   padded optimum and a screen of the new coefficients);
3. local solves (:mod:`~ecd_opt.efficiency.local`: Ipopt from each start);
4. the landscape (:mod:`~ecd_opt.efficiency.landscape`: distinct optima,
   each checked on the fine grid);
5. select and refine (:mod:`~ecd_opt.efficiency.refine`: the best verified
   optimum; unverified ones re-solved on more nodes);
6. where the screen's candidates ended in different basins, a second
   screen and its local solves (:mod:`~ecd_opt.efficiency.second_search`),
   and how sure the answer is (:mod:`~ecd_opt.efficiency.certainty`);
7. the result (:mod:`~ecd_opt.efficiency.result`), every figure a
   fine-grid one (:mod:`~ecd_opt.efficiency.verification`).

With ``gamma = gamma_21 = sup E1_avg / E2_avg`` the second-law row can never
bind once ``phi12_avg >= 0``: it only says ``E1_avg / E2_avg <= gamma_21``.
With a smaller ``gamma`` it can bind (and then, with ``phi_min = 0``, pushes
the motion onto ``phi12_avg = 0``) or make the problem infeasible.
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _validate as v
from .._cache import cached
from ..batch import ScreenEvaluator
from ..chain_gamma import solve_chain_gamma
from ..config.core import BASE_HARMONICS, DEFAULT_POINTS, Config, resolve_config
from ..config.solve import SCREENS
from ..errors import ConvergenceWarning, InputError, SolverError
from ..evaluate import Evaluator
from ..gamma import solve_gamma
from ..model import ArmModel, Model, build_model, shared_model
from ..status import SolveStatus
from ._epigraph import EpigraphNlp
from .certainty import assess
from .instance import (
    Candidate,
    SolveInstance,
    check_efficiency_task,
    class_bounds,
    parameters,
    position_bounds,
)
from .landscape import Entry, sort_key, survey, with_refined
from .levels import NlpLevels, limit_rows
from .local import LocalSolves, solve_local
from .postures import endpoints, free_postures
from .refine import hold_padded, next_level, select
from .result import EfficiencyResult, StartOutcome, WarmStart, make_result
from .screen import ScreenReport
from .second_search import Searched, search_more
from .starts import StartPlan, continuation_starts, gather_starts, pad_harmonics
from .tolerance import eta_tolerance
from .verification import verify_solution

__all__ = ["EfficiencyProblem", "EfficiencyResult", "StartOutcome", "WarmStart", "solve_efficiency",
           "check_efficiency_task", "position_bounds", "limit_rows", "next_level",
           "pad_harmonics", "efficiency_key", "shared_problem", "BASE_HARMONICS",
           "MANY_HARMONICS_OPTIONS", "default_gamma"]

#: Ipopt options of the NLPs with more than :data:`BASE_HARMONICS` harmonics: every node row
#: depends on every coefficient, and MUMPS's default pivot threshold (1e-6) then costs twice
#: the factorisation time per iteration for the same iterates (``benchmarks/bench_harmonics.py
#: --pivtol``); the 4-harmonic NLP keeps Ipopt's defaults, so its stored results stay bit for bit
MANY_HARMONICS_OPTIONS: dict[str, Any] = {"mumps_pivtol": 1e-8}


@dataclass(frozen=True)
class Stages:
    """What the stages of one solve hand the result stage (:meth:`EfficiencyProblem.solve`).

    Attributes
    ----------
    local : LocalSolves
        Ipopt from every start.
    entries : tuple of Entry
        The landscape (refined figures in place).
    chosen : Candidate
        The answer.
    refine_seconds : float
        Seconds of the refined re-solves [s].
    screen : ScreenReport or None
        The global phase's report.
    workers : int
        Processes of the local stage.
    more_screens : int
        Screens of the searches after the first (:mod:`~ecd_opt.efficiency.second_search`).
    """

    local: LocalSolves
    entries: tuple[Entry, ...]
    chosen: Candidate
    refine_seconds: float
    screen: ScreenReport | None
    workers: int
    more_screens: int = 0


@dataclass(frozen=True)
class EfficiencyProblem:
    """The efficiency NLP built once for one config's Fourier basis and nodes.

    Use :meth:`build`, then :meth:`solve` as often as needed (with another
    ``config`` for a sweep over the force, arm, drive or ``[solve]`` bounds;
    its harmonics, nodes and ``tb_fraction`` must match).

    The NLP at ``N 2^level`` nodes (:meth:`nlp_at`) carries only the
    constraint rows the config needs (torque, speed and position rows only
    with ``tau_max``, ``speed_max``, ``q_min``/``q_max``/``keep_elbow``;
    :mod:`ecd_opt.efficiency.levels`).

    Attributes
    ----------
    screener : ScreenEvaluator
        Node-level figures of many candidates, for the global phase.
    lower : EfficiencyProblem or None
        The same problem with :data:`BASE_HARMONICS` harmonics (when the
        config has more): its optimum, padded with zeros, is one of the
        starts, so more harmonics never give a worse answer.
    nlps : NlpLevels
        The built NLPs by level and row set.
    """

    config: Config
    model: Model
    evaluator: Evaluator
    ipopt_options: dict[str, Any]
    screener: ScreenEvaluator = field(repr=False)
    nlps: NlpLevels = field(repr=False)
    lower: EfficiencyProblem | None = field(default=None, repr=False)

    @classmethod
    def build(
        cls,
        config: Config | None = None,
        *,
        model: Model | None = None,
        ipopt_options: Mapping[str, Any] | None = None,
        chain: bool = True,
    ) -> EfficiencyProblem:
        """Build the arm model (unless given), the evaluators and the NLP on the base nodes.

        Parameters
        ----------
        config : Config, optional
            The run (default: the embedded one); with ``harmonics = "auto"``
            the problem of its first level (:data:`BASE_HARMONICS`).
        model : ArmModel, optional
            Reuse a built arm model.
        ipopt_options : mapping, optional
            Extra Ipopt options (keys without the ``ipopt.`` prefix).
        chain : bool
            With more than :data:`BASE_HARMONICS` harmonics, also build the
            :attr:`lower` problem whose global optimum a solve continues from
            (``False`` for the levels of a continuation, which are handed the
            optimum below them: :meth:`continue_from`).

        Returns
        -------
        EfficiencyProblem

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
        model = build_model(config.n_links) if model is None else model
        ev = Evaluator.from_config(config, model=model, fine_factor=st.fine_factor,
                                   postures=endpoints(config))
        opts: dict[str, Any] = {"tol": st.tol, "max_iter": st.max_iter,
                                "mu_strategy": "adaptive"}
        if config.fourier.harmonics > BASE_HARMONICS:
            opts.update(MANY_HARMONICS_OPTIONS)
        opts.update(dict(ipopt_options or {}))
        lower = None
        if chain and config.fourier.harmonics > BASE_HARMONICS:
            lower = cls.build(_lower_config(config), model=model, ipopt_options=ipopt_options)
        codesign = config.springs.mode == "codesign"
        nlps = NlpLevels(model=model, averages=ev.averages, harmonics=config.fourier.harmonics,
                         tb_fraction=config.task.tb_fraction, ipopt_options=opts,
                         codesign=codesign, build_rows=limit_rows(config),
                         booking=config.ecd, free_postures=free_postures(config))
        prob = cls(config=config, model=model, evaluator=ev, ipopt_options=opts,
                   screener=ScreenEvaluator.from_averages(ev.averages, springs=codesign),
                   nlps=nlps, lower=lower)
        if config.fourier.harmonics <= BASE_HARMONICS:  # more are continued on refined nodes
            nlps.base  # noqa: B018 - the base NLP is built with the problem
        return prob

    @property
    def nlp(self) -> EpigraphNlp:
        """The NLP at the configured node count (rows of the build config)."""
        return self.nlps.base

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
        return self.nlps.at(level, limit_rows(self.config if config is None else config))

    def level_of(self, nlp: EpigraphNlp) -> int:
        """Refinement level of one of this problem's NLPs (from its node count)."""
        return self.nlps.level_of(nlp)

    @property
    def codesign(self) -> bool:
        """Whether the parallel springs are decision variables (``[springs]`` co-design)."""
        return self.nlps.codesign

    def _config_for(self, config: Config | None) -> Config:
        if config is None:
            return self.config
        base = self.config
        if (config.fourier != base.fourier or config.quadrature != base.quadrature
                or config.task.tb_fraction != base.task.tb_fraction
                or (config.springs.mode == "codesign") != self.codesign
                or config.ecd != base.ecd
                or config.n_links != base.n_links
                or free_postures(config) != self.nlps.free_postures):
            raise InputError(
                "config: fourier.harmonics, quadrature.points, task.tb_fraction, the number of "
                "links, whether the postures at A and B are free, whether springs are "
                "co-designed and the [ecd] booking must match the ones the EfficiencyProblem "
                "was built with"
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
        return parameters(config, gamma)

    def instance(self, gamma: float, *, config: Config | None = None, ecd: bool = True,
                 fixed: Mapping[str, float] | None = None) -> SolveInstance:
        """One solve's data and primitives (:class:`~ecd_opt.efficiency.instance.SolveInstance`).

        Parameters
        ----------
        gamma : float
            Second-law weight [-].
        config : Config, optional
            Task, force, arm, drive and ``[solve]`` bounds (default: the build config).
        ecd : bool
            Impose the ECD class and second-law constraints.
        fixed : mapping, optional
            Hold free coefficients (by name) or ``"T"`` at given values.
        """
        cfg = self._config_for(config)
        return SolveInstance.make(self.nlps, self.evaluator, cfg, gamma, ecd, fixed)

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

        The stages are those of the module notes:
        :func:`~ecd_opt.efficiency.starts.gather_starts`,
        :func:`~ecd_opt.efficiency.local.solve_local` (Ipopt from each start,
        in ``workers`` processes), :func:`~ecd_opt.efficiency.landscape.survey`
        (distinct optima, each checked on the fine grid),
        :func:`~ecd_opt.efficiency.refine.select` (the best verified
        optimum; the best unverified ones are re-solved on refined nodes and
        win only if they then verify better) and
        :func:`~ecd_opt.efficiency.result.make_result`. With more than
        :data:`BASE_HARMONICS` harmonics (and starts or a screen), the
        screen and the local starts run on the :attr:`lower` problem, where
        they find the global basin, and this problem is solved from its
        optimum (:meth:`continue_from`): a screen in the many dimensions of
        the full problem and starts near the straight line only added
        hundreds of Ipopt iterations in other basins
        (``benchmarks/bench_harmonics.py``).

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
        gamma = _weight(gamma)
        plan = self._plan(cfg, starts=starts, seed=seed, initial=initial, screen=screen,
                          workers=workers)
        base = v.integer("level", level, 0, st.max_refinements)
        inst = SolveInstance.make(self.nlps, self.evaluator, cfg, gamma, ecd, fixed)
        low = self._solve_lower(inst, plan, fixed)
        if low is not None and low.stats.get("converged", 0):  # continued from the lower optimum
            return self._continued(inst, low, plan, strict)
        starts_ = gather_starts(inst, plan, self.screener)
        if not starts_.points:
            raise InputError("starts: 0 starts and no initial point: nothing to solve from")
        local = solve_local(inst, starts_, base, plan.workers)
        entries = survey(inst, local)
        sel = select(inst, local, entries)
        entries = with_refined(entries, sel.refined)
        more = search_more(inst, plan, self.screener, Searched(local, entries, sel),
                           starts_.reserve)
        return self._finish(inst, Stages(local=more.local, entries=more.entries,
                                         chosen=more.selection.chosen,
                                         refine_seconds=more.selection.seconds,
                                         screen=starts_.screen, workers=plan.workers,
                                         more_screens=len(more.screen_seeds)), strict)

    def continue_from(self, low: EfficiencyResult, gamma: float, *, config: Config | None = None,
                      initial: Sequence[tuple[ArrayLike, float]] = (), seed: int | None = None,
                      strict: bool = False) -> EfficiencyResult:
        """This problem solved from the optimum ``low`` of the same task with fewer harmonics.

        The *continuation* stage (:mod:`~ecd_opt.efficiency.starts`,
        :func:`~ecd_opt.efficiency.starts.continuation_starts`): ``low``
        padded with zeros (the same motion) and the screen's best
        candidates over the new coefficients only (the others held at
        ``low``'s, and only those better than it at the nodes), solved on
        the node count where ``low`` was verified, refined when needed up to
        the most refined node count of ``low``'s problem (256 on the
        defaults, whatever the harmonics: an optimum that verifies only on
        more nodes gains between them, the sign of a problem without a smooth
        optimum); the padded motion itself is the answer when nothing
        verifies better, so the answer is never below a verified ``low``.

        Parameters
        ----------
        low : EfficiencyResult
            An optimum of this task with fewer harmonics (same ``ecd``, ``gamma``).
        gamma : float
            Second-law weight [-].
        config : Config, optional
            Task, force, arm, drive and ``[solve]`` bounds (default: the build config).
        initial : sequence of (z, T)
            Extra starts of this problem's size.
        seed : int, optional
            Seed of the screen (default ``solve.seed``).
        strict : bool
            Raise :class:`SolverError` instead of warning on failure.

        Returns
        -------
        EfficiencyResult
        """
        cfg = self._config_for(config)
        gamma = _weight(gamma)
        plan = self._plan(cfg, starts=0, seed=seed, initial=initial, screen=None, workers=None)
        inst = SolveInstance.make(self.nlps, self.evaluator, cfg, gamma, low.ecd, None)
        return self._continued(inst, low, plan, strict)

    def _plan(self, cfg: Config, *, starts: int | None, seed: int | None,
              initial: Sequence[tuple[ArrayLike, float]], screen: str | None,
              workers: int | None) -> StartPlan:
        """The validated start plan of one solve (overrides of the ``[solve]`` table)."""
        st = cfg.solve
        n_free = len(self.evaluator.averages.bmap.free_names())
        plan = StartPlan(
            starts=st.starts if starts is None else v.integer("starts", starts, 0, 1000),
            seed=st.seed if seed is None else v.integer("seed", seed, 0),
            initial=tuple((v.array(f"initial[{i}].z", z, (n_free,)), T)
                          for i, (z, T) in enumerate(initial)),
            method=st.screen if screen is None else screen,
            workers=st.n_workers if workers is None else v.integer("workers", workers, 1, 256))
        if plan.method not in SCREENS:
            raise InputError(f"screen must be one of {', '.join(SCREENS)}, got {plan.method!r}")
        return plan

    def _continued(self, inst: SolveInstance, low: EfficiencyResult, plan: StartPlan,
                   strict: bool) -> EfficiencyResult:
        """The continuation stages from the verified lower optimum ``low`` (see
        :meth:`continue_from`)."""
        bmap = self.evaluator.averages.bmap
        n = bmap.joints
        if self.nlps.free_postures:  # every start from the lower optimum's own postures
            q, _, _ = low.trajectory.evaluate([0.0, inst.config.task.tb_fraction * low.T])
            inst = inst.with_postures(q[:, 0], q[:, 1])
        z_low = pad_harmonics(low.c, bmap, inst.par[0:n], inst.par[n:2 * n])
        st = inst.config.solve
        n_m = self.nlps.averages.points
        level = _level_of_points(int(low.stats.get("points", 0)), n_m, st.max_refinements)
        top = max(level, _level_of_points(_most_nodes(low), n_m, st.max_refinements))
        warm = _padded_multipliers(inst.nlp(level), low)
        starts_ = continuation_starts(inst, plan, self.screener, (z_low, low.T), low.harmonics,
                                      warm)
        local = solve_local(inst, starts_, level, plan.workers)
        entries = survey(inst, local)
        sel = select(inst, local, entries, top)
        entries = with_refined(entries, sel.refined)
        chosen = sel.chosen
        if low.success:
            chosen = hold_padded(inst, low, z_low, chosen, level)
        stages = Stages(local=local, entries=entries, chosen=chosen, refine_seconds=sel.seconds,
                        screen=starts_.screen, workers=plan.workers)
        result = self._finish(inst, stages, strict)
        return dataclasses.replace(result, stats={
            **result.stats, "continued_from": {"harmonics": low.harmonics, "eta": low.eta,
                                               "points": int(low.stats.get("points", 0))},
            "held_lower": chosen is not sel.chosen})

    def _finish(self, inst: SolveInstance, stages: Stages, strict: bool) -> EfficiencyResult:
        """The result stage: statistics, landscape and the warning (or error) of a failure."""
        local, chosen = stages.local, stages.chosen
        best = chosen.outcome
        seconds = [r.seconds for r in local.records]
        stats = {"iterations": best.iterations, "seconds": float(sum(seconds)),
                 "median_start_seconds": float(np.median(seconds)),
                 "starts": len(local.records),
                 "converged": sum(o.success for o in local.outcomes),
                 "points": chosen.nlp.points, "refinements": chosen.level,
                 "refinement_seconds": stages.refine_seconds, "workers": stages.workers,
                 "ipopt": dict(best.stats)}
        optima = tuple(sorted((e.optimum for e in stages.entries), key=sort_key))
        result = make_result(inst, chosen, stats, local.records, optima, stages.screen)
        result = dataclasses.replace(
            result, certainty=assess(optima, local.records, eta_tolerance(inst.config.solve),
                                     stages.more_screens))
        if not result.success:
            msg = (f"efficiency NLP ({'with' if inst.ecd else 'without'} ECD) not verified: "
                   f"{result.status.value} ({result.message}); failed checks: "
                   f"{', '.join(chosen.report.failures) or 'none'}")
            if strict:
                raise SolverError(msg)
            warnings.warn(msg, ConvergenceWarning, stacklevel=3)
        return result

    def _solve_lower(self, inst: SolveInstance, plan: StartPlan,
                     fixed: Mapping[str, float] | None) -> EfficiencyResult | None:
        """The lower-harmonic problem's optimum (``None`` without one, or when held fixed)."""
        if self.lower is None or fixed or not (plan.starts or plan.method != "none"):
            return None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            return self.lower.solve(inst.gamma, config=_lower_config(inst.config),
                                    ecd=inst.ecd, starts=plan.starts, seed=plan.seed,
                                    screen=plan.method, workers=plan.workers)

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
        if free_postures(cfg):  # the optimum's own postures
            q, _, _ = result.trajectory.evaluate([0.0, cfg.task.tb_fraction * result.T])
            qA, qB = q[:, 0], q[:, 1]
        else:
            qA, qB = cfg.task.joint_endpoints(cfg.arm)
        ev = dataclasses.replace(self.evaluator, config=cfg, qA=qA, qB=qB)
        q_lo, q_hi = position_bounds(cfg)
        rep = verify_solution(ev, result.trajectory, eta_nodes=result.eta_nodes, ecd=False,
                              phi_min=class_bounds(cfg), gamma=result.gamma, tau_max=st.tau_max,
                              speed_max=st.speed_max, q_min=q_lo, q_max=q_hi,
                              eta_rtol=st.eta_rtol, spring=result.spring)
        def dropped(k: str) -> bool:  # the ECD rows (a chain's per interface too)
            return k == "second_law" or k.startswith("ecd_class")

        slacks = {k: (None if dropped(k) else x) for k, x in result.constraint_slacks.items()}
        active = {k: (False if dropped(k) else x) for k, x in result.active.items()}
        mult = {k: (0.0 if dropped(k) else x) for k, x in result.multipliers.items()}
        ok = result.success and rep.passed
        return dataclasses.replace(
            result, ecd=False, success=ok,
            status=result.status if ok or not result.success else SolveStatus.UNVERIFIED,
            verification=rep, constraint_slacks=slacks, active=active, multipliers=mult,
            stats={**result.stats, "relaxed_from_ecd": True})


def _level_of_points(points: int, base: int, top: int) -> int:
    """The refinement level (``0 .. top``) whose ``base 2^level`` nodes are nearest ``points``
    from below (0 when ``points < base``)."""
    level = 0
    while level < top and base * 2 ** (level + 1) <= points:
        level += 1
    return level


def _most_nodes(low: EfficiencyResult) -> int:
    """The most refined node count of the problem ``low`` was solved on (its nodes
    ``2^max_refinements``; ``low``'s own nodes when it carries no config)."""
    cfg = low.config
    if cfg is None:
        return int(low.stats.get("points", 0))
    return cfg.quadrature.points * 2 ** cfg.solve.max_refinements


def _padded_multipliers(nlp: EpigraphNlp, low: EfficiencyResult
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """``low``'s multipliers for its motion padded into ``nlp``, when ``nlp`` has ``low``'s nodes.

    The node rows (epigraph, limits) and the averaged rows are then the same
    rows, so their multipliers, and those of ``T``, the slacks and the
    springs, carry over; the coefficients' bound multipliers start at 0. The
    ECD rows' multipliers are 0 for an optimum solved without them.
    """
    ws = low.warm_start
    if ws is None or low.verification is None:
        return None
    nf_low = low.z.size
    if (nlp.points != int(low.stats.get("points", -1)) or ws.lam_g.size != nlp.ng
            or ws.lam_x.size - nf_low != nlp.nx - nlp.n_free):
        return None
    lam_x = np.concatenate([np.zeros(nlp.n_free), ws.lam_x[nf_low:]])
    lam_g = np.array(ws.lam_g, float)
    if not low.ecd:
        for row in ("ecd_class", "second_law"):
            lam_g[nlp.rows[row]] = 0.0
    return lam_x, lam_g


def _lower_config(config: Config) -> Config:
    """``config`` with :data:`BASE_HARMONICS` harmonics (the seed problem), on its nodes halved
    while they stay at least :data:`~ecd_opt.config.core.DEFAULT_POINTS`: the node rule of
    :mod:`ecd_opt.efficiency.ladder` read backwards, so the global solve runs on the nodes of
    the default and the problem with more harmonics continues on a node count it has."""
    points = config.quadrature.points
    while points % 2 == 0 and points // 2 >= DEFAULT_POINTS:
        points //= 2
    return dataclasses.replace(
        config, fourier=dataclasses.replace(config.fourier, harmonics=BASE_HARMONICS),
        quadrature=dataclasses.replace(config.quadrature, points=points))


def default_gamma(config: Config, *, model: Model | None = None, strict: bool = False) -> float:
    """The second-law weight of ``config`` when ``solve.gamma`` is not given: ``gamma_21``.

    Two links: :func:`ecd_opt.gamma.solve_gamma`. A chain:
    :func:`ecd_opt.chain_gamma.solve_chain_gamma` of its first interface, whose
    ``gamma_21 = sup E1_avg / E2_avg`` is the only finite ratio of adjacent links.
    """
    if config.n_links == 2:
        arm_model = model if isinstance(model, ArmModel) else None
        return solve_gamma(config, model=arm_model, strict=strict).gamma_21
    res = solve_chain_gamma(config, interfaces=[1], strict=strict)
    row = next(r for r in res.rows if r.numerator == 1 and r.denominator == 2)
    return float(row.sup)


def efficiency_key(config: Config) -> tuple[Any, ...]:
    """Structural key of the efficiency NLP of ``config`` (what :meth:`EfficiencyProblem.build`
    bakes in; everything else is a parameter or a bound of its solves)."""
    st = config.solve
    return ("efficiency", config.fourier.harmonics, config.quadrature.points,
            config.task.tb_fraction, st.fine_factor, st.max_refinements, st.tol, st.max_iter,
            config.springs.mode == "codesign", config.n_links, free_postures(config))


def shared_problem(config: Config) -> EfficiencyProblem:
    """The efficiency NLP for ``config``'s structural key, built once per process
    (:mod:`ecd_opt._cache`; for worker tasks).

    Solve it with ``solve(gamma, config=config)``: arm, task, force, drive
    and bounds are parameters of the built NLP.
    """
    return cached(efficiency_key(config),
                  lambda: EfficiencyProblem.build(config, model=shared_model(config.n_links)))


def solve_efficiency(
    config: Config | str | os.PathLike[str] | None = None,
    gamma: float | None = None,
    *,
    ecd: bool = True,
    model: Model | None = None,
    strict: bool = False,
    **overrides: Any,
) -> EfficiencyResult:
    """Build the problem and solve it once (the common case in a few lines).

    ``gamma`` defaults to ``config.solve.gamma``; when neither is given,
    ``gamma_21`` is computed (:func:`default_gamma`) on the same config,
    exactly as ``ecd-opt solve`` does. The result carries its
    config: ``solve_efficiency().plot()`` and ``.series()`` need nothing else.
    ``strict=True`` raises :class:`SolverError` when gamma or the optimum is
    not converged and verified.

    Parameters
    ----------
    config : Config, path-like or None
        The run: a config, a TOML file, or ``None`` for the embedded one.
    gamma : float, optional
        Second-law weight [-] (default ``config.solve.gamma``, else computed).
    ecd : bool
        Impose the ECD class and second-law constraints.
    model : ArmModel, optional
        Reuse a built model.
    strict : bool
        Raise :class:`SolverError` on failure.
    **overrides
        Keys of ``[solve]`` for this run, as ``ecd-opt solve``'s options set them:
        ``starts``, ``seed``, ``T_min``, ``T_max``, ``tau_max``, ``speed_max``,
        ``q_min``, ``q_max``, ``phi_min`` ... (validated like the file; an unknown
        key raises :class:`~ecd_opt.errors.InputError` naming the closest one).

    Returns
    -------
    EfficiencyResult
        The verified optimum (check ``success``).
    """
    config = resolve_config(config, **overrides)
    check_efficiency_task(config)
    model = build_model(config.n_links) if model is None else model
    g = config.solve.gamma if gamma is None else _weight(gamma)
    if g is None:
        g = default_gamma(config, model=model, strict=strict)
    return EfficiencyProblem.build(config, model=model).solve(g, ecd=ecd, strict=strict)


def _weight(gamma: float) -> float:
    """The second-law weight: positive and finite, or ``inf`` (an unbounded ``gamma_21``,
    :mod:`ecd_opt.booking`: the second-law row is then vacuous and dropped)."""
    if isinstance(gamma, (int, float)) and gamma == float("inf"):
        return float("inf")
    return v.positive("gamma", gamma)
