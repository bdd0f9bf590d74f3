"""The sup-ratio ``gamma_21 = sup avg(E1) / avg(E2)`` as a multi-start NLP.

Notation
--------
``q_i(t) = a_i0 + sum_j a_ij cos(j w t) + b_ij sin(j w t)``, ``w = 2 pi / T``
[rad/s]; ``c`` the full coefficients (layout of :mod:`ecd_opt.fourier`),
``z`` the free ones of a task (``c = S qAB + N_s z``); ``avg(V) = (1/T) oint
V dt`` by the periodic trapezoid rule on ``N`` nodes; ``E1, E2`` the link
energies [J] of :attr:`ecd_opt.model.ArmModel.energies`;
``gamma_21 = sup_{T, q} avg(E1) / avg(E2)`` [-] (``docs/conventions.md`` section 6).

Two problems, built once each by :class:`GammaProblem`:

- ``free``: decision ``x = (c, T)``, all coefficients free (box
  ``|c_k| <= coefficient_bound``), ``T`` in ``[T_min, T_max]`` [s];
- ``task``: decision ``x = (z, T)``, the trajectory passes through ``A`` and
  ``B`` of the configured task with zero velocity there.

Ipopt maximises the ratio (minimises ``-avg(E1)/avg(E2)``) with exact
Hessians from the energy graph; the arm vector (and ``qAB``) enter as NLP
parameters. Starts are drawn from a seeded :class:`numpy.random.Generator`;
every start's outcome is kept. The optimum is *static* when every harmonic
amplitude ``|a_ij|, |b_ij|`` (``j >= 1``) is below ``static_tol`` [rad]: the
arm then rests at ``q = (a_10, a_20)`` and ``T`` is immaterial.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass, field
from typing import Any, ClassVar

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from . import _validate as v
from ._cache import cached
from ._links import as_chain
from ._nlp import NlpSolver
from ._nodes import node_states
from .config.core import Config, require_two_links, resolve_config
from .config.gamma import GammaSettings, t_bounds
from .errors import InputError
from .fourier import BoundaryMap, FourierBasis
from .model import ArmModel, build_arm_model, shared_arm_model
from .params import ArmParams, ChainParams, two_link_arm
from .result import ResultContract, StartRecord, raise_or_warn
from .status import SolveStatus

__all__ = ["GammaSettings", "GammaStart", "GammaResult", "GammaProblem", "solve_gamma",
           "energy_average_function", "shared_gamma_problem", "kinetic_bound_21"]

_LOG = logging.getLogger(__name__)

#: harmonic amplitude [rad] below which an optimum counts as static
STATIC_TOL = 1e-4


#: the start record of the gamma multi-start (one type for every multi-start)
GammaStart = StartRecord


@dataclass(frozen=True, repr=False)
class GammaResult(ResultContract):
    """Best of a multi-start gamma solve.

    Attributes
    ----------
    success : bool
        True when the best start converged (Ipopt success).
    status : SolveStatus
        Status of the best start.
    message : str
        Ipopt's ``return_status`` of the best start.
    iterations : int
        Ipopt iterations summed over all starts.
    seconds : float
        Wall time of all solves [s].
    gamma_21 : float
        ``sup avg(E1) / avg(E2)`` [-]: the larger of the multi-start's best
        ratio over its box and, for the free problem, the kinetic bound
        ``kappa`` (:func:`kinetic_bound_21`), which fast small oscillations
        approach without attaining (no box of finitely many harmonics and a
        least period holds them).
    E1_avg, E2_avg : float
        The averages at the optimiser [J].
    T : float
        Period at the optimiser [s]; immaterial when ``static``.
    static : bool
        All harmonic amplitudes below ``STATIC_TOL`` [rad].
    harmonic_amplitude : float
        ``max_{i, j >= 1} (|a_ij|, |b_ij|)`` at the optimiser [rad].
    q_static : ndarray (2,)
        Mean angles ``(a_10, a_20)`` wrapped into ``[-pi, pi)`` [rad] (the
        rest configuration when ``static``).
    coefficients : ndarray
        Full Fourier coefficients ``c`` of the optimiser [rad].
    task_constrained : bool
        Whether the trajectory was forced through the task's A and B.
    best_index : int
        Index of the best start in ``starts``.
    starts : tuple of StartRecord
        Every start's outcome, failures included.
    seed : int
        Seed of the start generator.
    active_bounds : tuple of str
        Variables of the optimiser at a bound (``"T_min"``, ``"T_max"``,
        ``"c[k]"`` / ``"z[k]"`` on the coefficient box); empty when static.
        A coefficient at the box means the sup over that box is not an
        interior optimum: it grows with the box (fast motions).
    box_sup : float
        The multi-start's best ``avg(E1) / avg(E2)`` over its box [-]
        (``E1_avg / E2_avg``).
    kinetic_bound : float
        ``kappa`` of the free problem (NaN when task-constrained) [-].
    """

    success: bool
    status: SolveStatus
    message: str
    iterations: int
    seconds: float
    gamma_21: float
    E1_avg: float
    E2_avg: float
    T: float
    static: bool
    harmonic_amplitude: float
    q_static: NDArray[np.float64]
    coefficients: NDArray[np.float64] = field(repr=False)
    task_constrained: bool = False
    best_index: int = 0
    starts: tuple[StartRecord, ...] = ()
    seed: int = 0
    active_bounds: tuple[str, ...] = ()
    box_sup: float = float("nan")
    kinetic_bound: float = float("nan")

    @property
    def attained(self) -> str:
        """Where the sup is reached: ``"static"`` (at rest), ``"moving"`` (a motion in the
        box) or ``"fast motions"`` (the kinetic bound, approached, not attained)."""
        if np.isfinite(self.kinetic_bound) and self.kinetic_bound > self.box_sup:
            return "fast motions"
        return "static" if self.static else "moving"

    @property
    def n_failed(self) -> int:
        """Number of starts Ipopt did not solve."""
        return sum(not s.success for s in self.starts)

    _headline: ClassVar[tuple[str, ...]] = (
        "gamma_21", "E1_avg", "E2_avg", "static", "q_static", "T", "task_constrained",
        "n_failed")
    _json_properties: ClassVar[tuple[str, ...]] = ("n_failed", "attained")

    @property
    def stats(self) -> dict[str, Any]:
        """``iterations`` (summed over the starts) and ``seconds``."""
        return {"iterations": self.iterations, "seconds": self.seconds,
                "starts": len(self.starts), "n_failed": self.n_failed}

    def plot(self, ax: Any = None) -> Any:
        """Ratio reached by each start; see :func:`ecd_opt.plotting.plot_gamma_starts`."""
        from .plotting import plot_gamma_starts

        return plot_gamma_starts(
            [s.index for s in self.starts],
            [float("nan") if s.ratio is None else s.ratio for s in self.starts],
            [s.success for s in self.starts], self.gamma_21, ax=ax)

    def summary(self) -> str:
        """A short human-readable report."""
        kind = "task-constrained" if self.task_constrained else "free"
        lines = [
            f"gamma_21 ({kind})  {self.gamma_21:.9g}   [{self.status.value}: {self.message}]",
            f"E1_avg / E2_avg     {self.E1_avg:.9g} J / {self.E2_avg:.9g} J",
        ]
        if self.attained == "fast motions":
            lines.append(
                f"attained            by fast small oscillations only: the kinetic bound "
                f"kappa = {self.kinetic_bound:.9g} exceeds the best motion in the box "
                f"({self.box_sup:.9g}); gamma_21 is the sup, not a maximum")
        if self.static:
            lines.append(
                f"optimiser           static at q = ({self.q_static[0]:.6f}, "
                f"{self.q_static[1]:.6f}) rad (harmonics {self.harmonic_amplitude:.1e} rad); "
                f"T = {self.T:.4g} s is immaterial")
        else:
            lines.append(f"optimiser           moving, T = {self.T:.6g} s, max harmonic "
                         f"amplitude {self.harmonic_amplitude:.4g} rad")
            if self.active_bounds:
                lines.append(f"active bounds       {', '.join(self.active_bounds)}")
        lines.append(f"starts              {len(self.starts)} (seed {self.seed}), "
                     f"{self.n_failed} failed, best #{self.best_index}")
        for s in self.starts:
            lines.append(f"  #{s.index:<3d} {s.status.value:14s} ratio {s.ratio:.9g}  "
                         f"T {s.T:.4g} s  {s.iterations} it  {s.message}")
        return "\n".join(lines)


def _ratio(s: StartRecord) -> float:
    """The start's ratio, ``-inf`` when missing or not finite (never the best)."""
    r = s.ratio
    return float(r) if r is not None and np.isfinite(r) else -np.inf


def energy_average_function(model: ArmModel, basis: FourierBasis, points: int) -> ca.Function:
    """``(c, T, p) -> (E1_avg, E2_avg)`` [J] on ``points`` trapezoid nodes.

    A slim Function built from ``model.energies`` and the Fourier basis at
    the nodes (precomputed constants, derivatives scaled by ``w = 2 pi / T``).
    """
    c = ca.SX.sym("c", basis.n_coeffs)
    T = ca.SX.sym("T")
    p = ca.SX.sym("p", 10)
    q, dq, _ = node_states(basis, points, c, T)
    out = model.energies.map(points).call({"q": q, "dq": dq, "p": p})
    E1, E2 = out["E1"], out["E2"]
    return ca.Function("energy_averages", [c, T, p],
                       [ca.sum2(E1) / points, ca.sum2(E2) / points],
                       ["c", "T", "p"], ["E1_avg", "E2_avg"])


@dataclass(frozen=True)
class GammaProblem:
    """The gamma NLP, built once; :meth:`solve` runs a seeded multi-start.

    Use :meth:`build`. ``p`` of the NLP is the arm vector (free case) or the
    arm vector followed by ``qAB`` (task case).
    """

    solver: NlpSolver
    averages: ca.Function
    basis: FourierBasis
    bmap: BoundaryMap
    task_constrained: bool
    points: int

    @classmethod
    def build(
        cls,
        *,
        harmonics: int = 4,
        points: int = 64,
        task_constrained: bool = False,
        tb_fraction: float = 0.5,
        model: ArmModel | None = None,
        ipopt_options: dict[str, Any] | None = None,
    ) -> GammaProblem:
        """Build the NLP.

        Parameters
        ----------
        harmonics : int
            Fourier harmonics ``m`` (>= 2).
        points : int
            Quadrature nodes ``N`` (>= 4 m + 1).
        task_constrained : bool
            Decision ``(z, T)`` through the task's end points instead of ``(c, T)``.
        tb_fraction : float
            ``t_b / T`` of the task in ``(0, 1)``.
        model : ArmModel, optional
            Reuse a built model.
        ipopt_options : dict, optional
            Extra Ipopt options (keys without the ``ipopt.`` prefix).
        """
        basis = FourierBasis(harmonics)
        points = v.integer("quadrature.points", points, 4 * basis.harmonics + 1, 1 << 16)
        bmap = BoundaryMap(basis, tb_fraction)
        model = build_arm_model() if model is None else model
        avg = energy_average_function(model, basis, points)
        T = ca.SX.sym("T")
        p_arm = ca.SX.sym("p", 10)
        if task_constrained:
            z = ca.SX.sym("z", bmap.n_free)
            qAB = ca.SX.sym("qAB", 4)
            c = ca.mtimes(ca.DM(bmap.S), qAB) + ca.mtimes(ca.DM(bmap.Ns), z)
            x, p = ca.vertcat(z, T), ca.vertcat(p_arm, qAB)
        else:
            c = ca.SX.sym("c", basis.n_coeffs)
            x, p = ca.vertcat(c, T), p_arm
        E1, E2 = avg(c, T, p_arm)
        opts = {"max_iter": 300, "tol": 1e-10}
        opts.update(ipopt_options or {})
        solver = NlpSolver.build(x, p, -E1 / E2, ca.SX(0, 1), ipopt_options=opts, name="gamma")
        return cls(solver=solver, averages=avg, basis=basis, bmap=bmap,
                   task_constrained=bool(task_constrained), points=points)

    def _coefficients(self, x: NDArray[np.float64],
                      qAB: NDArray[np.float64] | None) -> NDArray[np.float64]:
        if self.task_constrained:
            qab = np.zeros(4) if qAB is None else qAB
            return self.bmap.coefficients(x[:-1], qab[:2], qab[2:])
        return np.asarray(x[:-1], dtype=float)

    def start_points(self, settings: GammaSettings) -> NDArray[np.float64]:
        """The ``starts x nx`` starting points drawn from ``default_rng(seed)``."""
        rng = np.random.default_rng(settings.seed)
        n = self.solver.nx - 1
        X = rng.uniform(-settings.amplitude, settings.amplitude, (settings.starts, n))
        if not self.task_constrained:
            nj = self.basis.n_joint
            X[:, [0, nj]] = rng.uniform(-np.pi, np.pi, (settings.starts, 2))
        T0 = rng.uniform(settings.T_min, settings.T_max, (settings.starts, 1))
        return np.hstack([X, T0])

    def solve(
        self,
        arm: ArmParams | ChainParams | None = None,
        *,
        settings: GammaSettings | None = None,
        qAB: NDArray[np.float64] | None = None,
        strict: bool = False,
    ) -> GammaResult:
        """Run the multi-start and return the best start with all outcomes.

        Parameters
        ----------
        arm : ArmParams, optional
            Arm parameters (default: the paper's).
        settings : GammaSettings, optional
            Starts, seed, ``T`` bounds, start amplitude and coefficient box.
        qAB : ndarray (4,), optional
            ``(qA1, qA2, qB1, qB2)`` [rad]; required in the task case.
        strict : bool
            Raise :class:`SolverError` instead of warning when no start converges.
        """
        arm = two_link_arm(arm, "GammaProblem.solve")
        settings = GammaSettings() if settings is None else settings
        p = arm.to_vector()
        if self.task_constrained:
            if qAB is None:
                raise InputError("qAB = (qA1, qA2, qB1, qB2) is required for the "
                                 "task-constrained gamma problem")
            qAB = np.asarray(v.vector("qAB", qAB, 4), dtype=float)
            p = np.concatenate([p, qAB])
        nx = self.solver.nx
        lbx = np.full(nx, -settings.coefficient_bound)
        ubx = np.full(nx, settings.coefficient_bound)
        lbx[-1], ubx[-1] = settings.T_min, settings.T_max
        starts: list[StartRecord] = []
        for k, x0 in enumerate(self.start_points(settings)):
            out = self.solver.solve(x0, p=p, lbx=lbx, ubx=ubx)
            x = np.clip(out.x, lbx, ubx)  # Ipopt may sit a relaxed 1e-8 outside a bound
            E1, E2 = (float(e) for e in self.averages(self._coefficients(x, qAB), x[-1], p[:10]))
            ratio = E1 / E2 if np.isfinite(E1 / E2) else float("nan")
            starts.append(StartRecord(index=k, success=bool(out.success), status=out.status,
                                      message=out.message, ratio=float(ratio), T=float(x[-1]),
                                      iterations=out.iterations, seconds=out.seconds, x=x))
            _LOG.debug("gamma start %d: %s ratio %.9g", k, out.message, ratio)
        return self._best(starts, qAB, p[:10], settings, strict)

    def _active_bounds(self, x: NDArray[np.float64], settings: GammaSettings) -> tuple[str, ...]:
        name = "z" if self.task_constrained else "c"
        tol = 1e-6
        out = [f"{name}[{k}]" for k, xk in enumerate(x[:-1])
               if abs(abs(xk) - settings.coefficient_bound) <= tol * settings.coefficient_bound]
        if x[-1] <= settings.T_min * (1 + tol):
            out.append("T_min")
        if x[-1] >= settings.T_max * (1 - tol):
            out.append("T_max")
        return tuple(out)

    def _best(self, starts: list[StartRecord], qAB: NDArray[np.float64] | None,
              p_arm: NDArray[np.float64], settings: GammaSettings,
              strict: bool) -> GammaResult:
        ok = [s for s in starts if s.success and np.isfinite(_ratio(s))]
        pool = ok or [s for s in starts if np.isfinite(_ratio(s))] or starts
        best = max(pool, key=_ratio)
        bx = np.asarray(best.x, dtype=float)
        c = self._coefficients(bx, qAB)
        E1, E2 = (float(e) for e in self.averages(c, bx[-1], p_arm))
        nj = self.basis.n_joint
        harm = np.concatenate([c[1:nj], c[nj + 1:]])
        amp = float(np.max(np.abs(harm)))
        q0 = (np.array([c[0], c[nj]]) + np.pi) % (2 * np.pi) - np.pi
        static = amp < STATIC_TOL and not self.task_constrained
        success = bool(ok)
        kappa = (float("nan") if self.task_constrained
                 else kinetic_bound_21(ArmParams.from_vector(p_arm)))
        if not success:
            raise_or_warn(f"gamma NLP: none of {len(starts)} starts converged "
                          f"(best: {best.message})", strict, stacklevel=4)
        return GammaResult(
            success=success, status=best.status, message=best.message,
            iterations=sum(s.iterations for s in starts),
            seconds=sum(s.seconds for s in starts),
            gamma_21=E1 / E2 if not kappa > E1 / E2 else kappa, E1_avg=E1, E2_avg=E2,
            T=best.T, static=static,
            harmonic_amplitude=amp, q_static=q0, coefficients=c,
            task_constrained=self.task_constrained, best_index=best.index,
            starts=tuple(starts), seed=settings.seed,
            active_bounds=() if static else self._active_bounds(bx, settings),
            box_sup=E1 / E2, kinetic_bound=kappa,
        )


def solve_gamma(
    config: Config | str | os.PathLike[str] | None = None,
    *,
    task_constrained: bool = False,
    starts: int | None = None,
    seed: int | None = None,
    model: ArmModel | None = None,
    T_bounds: tuple[float, float] | None = None,
    strict: bool = False,
    problem: GammaProblem | None = None,
) -> GammaResult:
    """``gamma_21`` for a config: build the NLP and run a seeded multi-start.

    Parameters
    ----------
    config : Config, path-like or None
        Arm, Fourier, quadrature and task settings (a config, a TOML file, or
        ``None`` for the embedded default). Its ``[gamma]`` table supplies the
        defaults of ``starts``, ``seed`` and ``T_bounds``, and ``amplitude``
        and ``coefficient_bound``.
    task_constrained : bool
        Force the trajectories through the task's A and B.
    starts : int, optional
        Number of starts (>= 1); default ``config.gamma.starts`` (8).
    seed : int, optional
        Seed of the start generator (>= 0); default ``config.gamma.seed`` (0).
    model : ArmModel, optional
        Reuse a built model.
    T_bounds : (float, float), optional
        ``(T_min, T_max)`` [s], ``0 < T_min < T_max``.
    strict : bool
        Raise :class:`SolverError` when no start converges.
    problem : GammaProblem, optional
        Reuse a built NLP of the same harmonics, nodes, ``tb_fraction`` and
        ``task_constrained`` (e.g. in a sweep).

    Returns
    -------
    GammaResult
    """
    config = resolve_config(config)
    require_two_links(config, "solve_gamma")
    base = config.gamma
    lo, hi = (base.T_min, base.T_max) if T_bounds is None else t_bounds("T_bounds", T_bounds)
    settings = GammaSettings(starts=base.starts if starts is None else starts,
                             seed=base.seed if seed is None else seed, T_min=lo, T_max=hi,
                             amplitude=base.amplitude, coefficient_bound=base.coefficient_bound)
    if problem is None:
        problem = GammaProblem.build(harmonics=config.fourier.harmonics,
                                     points=config.quadrature.points,
                                     task_constrained=task_constrained,
                                     tb_fraction=config.task.tb_fraction, model=model)
    elif (problem.basis.harmonics, problem.points, problem.bmap.tb_fraction,
          problem.task_constrained) != (config.fourier.harmonics, config.quadrature.points,
                                        config.task.tb_fraction, bool(task_constrained)):
        raise InputError("problem: a GammaProblem built for other harmonics, nodes, "
                         "tb_fraction or task_constrained than the config's")
    qAB = None
    if task_constrained:
        qA, qB = config.task.joint_endpoints(config.arm)
        qAB = np.concatenate([qA, qB])
    return problem.solve(config.arm, settings=settings, qAB=qAB, strict=strict)


def shared_gamma_problem(config: Config) -> GammaProblem:
    """The (free) gamma NLP for ``config``'s harmonics, nodes and ``tb_fraction``, built once
    per process (:mod:`ecd_opt._cache`; for worker tasks)."""
    key = ("gamma", config.fourier.harmonics, config.quadrature.points, config.task.tb_fraction)
    return cached(key, lambda: GammaProblem.build(
        harmonics=config.fourier.harmonics, points=config.quadrature.points,
        tb_fraction=config.task.tb_fraction, model=shared_arm_model()))


def kinetic_bound_21(arm: ArmParams | ChainParams) -> float:
    """``kappa = sup K_1 / K_2 = (m_1 lc_1^2 + I_1) (m_2 lc_2^2 + I_2) / (m_2 l_1^2 I_2)``.

    ``K_1 = 1/2 k_1 q_1'^2`` and ``K_2 = 1/2 dq^T D_2 dq`` with ``det D_2 = m_2 l_1^2
    (m_2 lc_2^2 sin^2 q_2 + I_2)``, so ``K_1 / K_2 <= k_1 (D_2)_22 / det D_2``, largest
    at ``sin q_2 = 0`` with ``q_2' / q_1' = -(D_2)_12 / (D_2)_22``. Fast small
    oscillations there make ``avg(E_1) / avg(E_2)`` tend to it (the potential energies
    stay bounded, the kinetic ones grow), so ``gamma_21 >= kappa``, and by the mediant
    inequality ``gamma_21 = max(max_q V_1 / V_2, kappa)``.

    Parameters
    ----------
    arm : ArmParams or ChainParams
        The arm (links 1 and 2 are used).

    Returns
    -------
    float
        ``kappa`` [-].
    """
    one, two = as_chain(arm).links[:2]
    return (one.m * one.lc**2 + one.I) * (two.m * two.lc**2 + two.I) / (two.m * one.l**2 * two.I)
