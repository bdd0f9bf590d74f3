"""The answer of the efficiency NLP: :class:`EfficiencyResult`, built from the chosen candidate.

Notation
--------
``z`` free and ``c`` full Fourier coefficients [rad], ``T`` period [s];
``eta = W_out / E_in`` [-] with ``W_out`` [J] the useful work and ``E_in``
[J] the input energy per cycle (fine grid); ``eta_nodes`` the NLP's
efficiency at its nodes; ``phi12_avg`` [W], ``E1_avg``, ``E2_avg`` [J] cycle
averages; ``gamma`` [-] the second-law weight, ``phi_min`` [W] the class
bound. Every figure of a result is a fine-grid one
(:mod:`ecd_opt.efficiency.verification`).

:func:`make_result` is the last stage of a solve: the chosen
:class:`~ecd_opt.efficiency.instance.Candidate` with its check, the solve's
statistics, start records, landscape and screen report, as one result.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from ..config.core import BASE_HARMONICS, Config
from ..config.solve import SolveSettings
from ..fourier import FourierTrajectory
from ..result import ResultContract, StartRecord
from ..series import TrajectorySeries, no_axes, trajectory_series
from ..status import SolveStatus
from .certainty import Certainty
from .instance import Candidate, SolveInstance
from .landscape import LocalOptimum
from .screen import ScreenReport
from .springs import feasible_spring
from .tolerance import eta_tolerance
from .verification import VerificationReport

__all__ = ["EfficiencyResult", "StartOutcome", "WarmStart", "make_result", "ACTIVE_TOL"]

#: distance [W, -, s] within which a constraint counts as binding
ACTIVE_TOL = 1e-5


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
        Second-law weight [-] and class bound [W] (a chain: ``solve.phi_min`` as
        given, one entry per interface or one for all).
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
        Ipopt's multipliers of the ECD, second-law and ``T`` bounds; a chain's
        also per interface, ``ecd_class_12``, ``ecd_class_23``, ... (the price of
        each interface's class row: the rate of ``E_in / W_out`` per watt of its
        bound; ``ecd_class`` is that of the first).
    active : dict
        Which constraints bind: ``ecd_class`` when ``phi12_avg`` is within
        1e-5 W (:data:`ACTIVE_TOL`) of ``phi_min``; ``second_law`` when ``E1_avg >= gamma E2_avg``
        (up to 1e-5 relative), since otherwise it is implied by
        ``phi12_avg >= 0``; ``T`` when ``T`` is within 1e-5 s of a bound;
        ``z_max`` when a free coefficient is within 1e-5 rad of ``solve.z_max``.
    starts : tuple of StartOutcome
        Every start's outcome (at the base node count).

    The regularity of the motion (also in :meth:`to_dict`): :attr:`harmonics`,
    :attr:`tau_peak` (fine-grid peaks of the motor torques [N m]) and
    :attr:`torque_high_share` (share of their power above the base
    harmonics, :data:`~ecd_opt.config.core.BASE_HARMONICS`).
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
    certainty : Certainty or None
        How sure the answer is (:mod:`ecd_opt.efficiency.certainty`): the
        starts that reached the best basin, the runner-up, a second screen;
        its statement ends the summary's landscape line.
    warm_start : WarmStart or None
        Ipopt's last point and multipliers (not written by :meth:`to_dict`),
        to follow the optimum into a related problem (e.g. other periods,
        :func:`~ecd_opt.efficiency.fixed_period.eta_along_period`).
    E_avg, phi_avg : ndarray
        A chain's average link energies [J] (``n``) and interface powers
        ``phi_{i,i+1}_avg`` [W] (``n - 1``); empty for the two-link arm, whose
        ``E1_avg``, ``E2_avg``, ``phi12_avg`` say it all.
    """

    success: bool
    status: SolveStatus
    message: str
    stats: dict[str, Any]
    ecd: bool
    gamma: float
    phi_min: float | str | tuple[float | str, ...]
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
    _json_properties: ClassVar[tuple[str, ...]] = ("harmonics", "tau_peak", "torque_high_share",
                                                   "better_unverified")

    @property
    def harmonics(self) -> int:
        """Harmonics ``m`` of the motion."""
        return (self.c.size // self.n_links - 1) // 2

    @property
    def better_unverified(self) -> LocalOptimum | None:
        """The best local optimum above this answer that did not verify, else ``None``.

        A distinct optimum of the landscape whose fine-grid ``eta`` exceeds
        :attr:`eta` by more than ``solve.eta_rtol`` (relative) but which
        failed a fine-grid check even after refinement: the answer is then
        the best verified optimum (or an unverified iterate), never silently
        a worse basin. Its failed checks are :attr:`LocalOptimum.failures`.
        """
        rtol = self.config.solve.eta_rtol if self.config is not None else 1e-3
        above = [o for o in self.local_optima if not o.verified and np.isfinite(o.eta)
                 and o.eta > self.eta * (1.0 + rtol)]
        return max(above, key=lambda o: o.eta) if above else None

    @property
    def tau_peak(self) -> tuple[float, ...]:
        """Fine-grid peaks of ``|tau_1|``, ``|tau_2|``, ... (motor torques) [N m]; NaN
        unchecked."""
        ver = self.verification
        return (float("nan"),) * self.n_links if ver is None else ver.max_abs_tau

    @property
    def torque_high_share(self) -> float:
        """Share of the motor torques' power above the base harmonics [-] (the smoothness
        figure: :func:`~ecd_opt.efficiency.verification.high_harmonic_share`)."""
        ver = self.verification
        return float("nan") if ver is None else ver.torque_high_share

    def series(self, points: int | None = None) -> TrajectorySeries:
        """Fine-grid time series of the optimum (the arrays of ``trajectory.npz``).

        ``points`` nodes per cycle (default: the verification grid).
        """
        return trajectory_series(self, points=points)

    def plot(self, names: Collection[str] | None = None, *,
             free: EfficiencyResult | None = None, ax: None = None) -> dict[str, Any]:
        """The figures ``ecd-opt solve`` draws of this optimum, as a dict of figures by name.

        Parameters
        ----------
        names : collection of str, optional
            Draw only these (default: all).
        free : EfficiencyResult, optional
            The optimum without ECD of the same job, overlaid as ``ecd-opt solve`` draws
            it (dashed on ``path``, ``torque_speed``, ``input_energy``; its optima on
            ``landscape``), when it succeeded.
        ax : None
            Not taken (a ``TypeError`` names what to use): one figure into given
            axes is ``self.series().plot_path(ax=ax)`` or a function of
            :mod:`ecd_opt.plotting`.

        Returns
        -------
        dict of str to matplotlib.figure.Figure
            The cycle figures of :meth:`ecd_opt.series.TrajectorySeries.plot`
            (``joints``, ``torques``, ``powers``, ``energies``, ``path`` with the arm and
            the force, ``torque_speed``, ``input_energy``) and ``landscape`` (the distinct
            local optima the starts reached, :func:`ecd_opt.plotting.plot_landscape`).
            ``eta_T`` needs re-solves at fixed periods:
            :func:`ecd_opt.efficiency.fixed_period.eta_along_period`.
        """
        no_axes(ax)
        wanted = None if names is None else set(names)
        cycle = None if wanted is None else wanted - {"landscape"}
        figs: dict[str, Any] = {}
        if cycle is None or cycle:
            other = free.series() if free is not None and free.success else None
            figs = self.series().plot(W_out=self.W_out, names=cycle, free=other,
                                      label="with ECD" if self.ecd else "without ECD")
        if wanted is None or "landscape" in wanted:
            from ..plotting import plot_landscape

            rows = [o.to_dict() for o in self.local_optima]
            extra = [] if free is None else [o.to_dict() for o in free.local_optima]
            drawn = plot_landscape(rows if self.ecd else extra, extra if self.ecd else rows)
            figs["landscape"] = drawn.figure
        return figs

    local_optima: tuple[LocalOptimum, ...] = ()
    screen: ScreenReport | None = None
    certainty: Certainty | None = None
    warm_start: WarmStart | None = field(default=None, compare=False)
    E_avg: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    phi_avg: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))

    @property
    def n_links(self) -> int:
        """Links of the arm (``E_avg`` has one entry per link; 2 when it is not stored)."""
        return int(self.E_avg.size) if self.E_avg.size else 2

    @property
    def trajectory(self) -> FourierTrajectory:
        """The optimal trajectory."""
        return FourierTrajectory.from_coefficients(self.c, self.T, self.n_links)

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
            f"phi12_avg         {self.phi12_avg:.6g} W" if self.n_links == 2 else
            f"phi_avg           {', '.join(f'{x:.6g}' for x in self.phi_avg)} W (interfaces "
            f"12..{self.n_links - 1}{self.n_links})",
            f"E1_avg / E2_avg   {self.energy_ratio:.6g}  (gamma {self.gamma:.6g})",
            f"starts            {self.stats.get('converged', 0)}/{len(self.starts)} converged, "
            f"N = {self.stats.get('points')}",
        ]
        lines.append(f"local optima      {self.landscape_line()}")
        lines.append(f"regularity        {self.regularity_line()}")
        if ver is not None:
            fails = ", ".join(ver.failures) or "none"
            lines.append(f"fine grid ({ver.fine_points} nodes): failed checks {fails}")
        better = self.better_unverified
        if better is not None:
            lines.append(f"better, unverified eta {better.eta:.6g} at T = {better.T:.4g} s "
                         f"(failed: {', '.join(better.failures) or 'convergence'})")
        return "\n".join(lines)

    def regularity_line(self) -> str:
        """Peak motor torques and the share of their power above the base harmonics."""
        peaks = ", ".join(f"{t:.3g}" for t in self.tau_peak)
        return (f"peak torque {peaks} N m; {100 * self.torque_high_share:.2g}% of the "
                f"torque power above harmonic {BASE_HARMONICS} ({self.harmonics} harmonics)")

    def landscape_line(self) -> str:
        """How many distinct optima the starts reached, how far the second best is, and how
        sure the answer is (:attr:`certainty`)."""
        line = self._optima_line()
        return line if self.certainty is None else f"{line}; {self.certainty.statement()}"

    def _optima_line(self) -> str:
        opts = [o for o in self.local_optima if o.verified]
        n = len(self.local_optima)
        if not opts:
            return f"{n} distinct, none verified at the base nodes"
        if len(opts) == 1:
            return f"{n} distinct ({len(opts)} verified)"
        head = f"{n} distinct ({len(opts)} verified); second best eta {opts[1].eta:.8g}"
        tol = eta_tolerance(self.config.solve if self.config is not None else SolveSettings())
        if tol.tied(opts[0].eta, opts[1].eta):
            return (f"{head} (tied with the best {opts[0].eta:.8g}: within the tolerance "
                    f"{tol.bound(opts[0].eta, opts[1].eta):.2g})")
        gap = (opts[0].eta - opts[1].eta) / opts[0].eta
        return f"{head} ({gap:.2%} below the best)"



def make_result(inst: SolveInstance, chosen: Candidate, stats: dict[str, Any],
                records: tuple[StartOutcome, ...], optima: tuple[LocalOptimum, ...] = (),
                screen: ScreenReport | None = None) -> EfficiencyResult:
    """The result of a solve whose answer is ``chosen`` (its fine-grid figures)."""
    o, nlp, rep = chosen.outcome, chosen.nlp, chosen.report
    z, T, _ = nlp.split(o.x)
    ev = inst.evaluator_for(nlp, o.x)
    cfg = ev.config
    st = cfg.solve
    ecd, gamma, lo, hi = inst.ecd, inst.gamma, inst.lo, inst.hi
    e = rep.evaluation
    if o.success and rep.passed:
        status = o.status
    elif o.success:
        status = SolveStatus.UNVERIFIED
    else:
        status = o.status
    nf = nlp.n_free
    lam_T = float(o.lam_x[nf])
    n = nlp.n_links
    mult = {"ecd_class": float(o.lam_g[nlp.rows["ecd_class"]][0]),
            "second_law": float(o.lam_g[nlp.rows["second_law"]][0]),
            "T": lam_T}
    if n == 2:
        class_slack = e.phi12_avg - float(st.interface_bounds(2)[0])
    else:  # a chain: the price of each interface's class row, the least slack of them
        lam_c = o.lam_g[nlp.rows["ecd_class"]]
        mult.update({f"ecd_class_{i + 1}{i + 2}": float(lam_c[i]) for i in range(n - 1)})
        gaps = np.asarray(e.phi_avg, float) - st.interface_bounds(n)
        class_slack = float(np.min(gaps[np.isfinite(gaps)], initial=np.inf))
    slacks: dict[str, float | None] = {
        "T_min": T - float(lo[nf]), "T_max": float(hi[nf]) - T,
        "ecd_class": class_slack if ecd else None,
        "second_law": -rep.second_law if ecd else None,
        "torque": (float(min(st.tau_max[i] - rep.max_abs_tau[i] for i in range(n)))
                   if st.tau_max is not None else None),
        "speed": (float(min(st.speed_max[i] - rep.max_abs_speed[i] for i in range(n)))
                  if st.speed_max is not None else None),
    }
    e_scale = abs(e.E1_avg) + abs(e.E2_avg)
    active = {
        "ecd_class": ecd and class_slack <= ACTIVE_TOL,
        # phi12 (E1 - gamma E2) <= 0 is implied by phi12 >= 0 while E1 < gamma E2
        "second_law": ecd and e.E1_avg - gamma * e.E2_avg >= -ACTIVE_TOL * e_scale,
        "T": min(T - float(lo[nf]), float(hi[nf]) - T) <= ACTIVE_TOL,
        # a free coefficient on the box |z_j| <= z_max of the trajectory class
        "z_max": bool(np.any((lo[:nf] < hi[:nf]) & (np.abs(z) >= st.z_max - ACTIVE_TOL))),
    }
    spring = nlp.spring_of(o.x)
    chain: dict[str, Any] = {} if n == 2 else {
        "E_avg": np.asarray(e.E_avg, float), "phi_avg": np.asarray(e.phi_avg, float)}
    return EfficiencyResult(
        success=bool(o.success and rep.passed), status=status, message=o.message,
        stats=stats, ecd=ecd, gamma=gamma, phi_min=st.phi_min,
        model=cfg.efficiency.model, z=z, c=ev.averages.bmap.coefficients(z, ev.qA, ev.qB),
        T=T, eta=e.eta, E_in=e.E_in, W_out=e.W_out, eta_nodes=rep.eta_nodes,
        E1_avg=e.E1_avg, E2_avg=e.E2_avg, phi12_avg=e.phi12_avg,
        energy_ratio=e.E1_avg / e.E2_avg, second_law=rep.second_law,
        work_net=np.asarray(e.work_net, float), constraint_slacks=slacks,
        multipliers=mult, active=active, starts=records, verification=rep, config=cfg,
        local_optima=optima, screen=screen,
        spring=(ev.spring_vector() if spring is None
                else feasible_spring(spring, cfg.springs.rest_range)),
        warm_start=WarmStart(level=inst.levels.level_of(nlp), x=np.asarray(o.x, float),
                             lam_x=np.asarray(o.lam_x, float),
                             lam_g=np.asarray(o.lam_g, float)),
        **chain,
    )
