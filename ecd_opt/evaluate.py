"""Evaluate one periodic trajectory: cycle averages, efficiency, checks.

Notation
--------
As in :mod:`ecd_opt.averages`: ``avg(V) = (1/T) oint V dt``; ``N`` the
quadrature nodes; ``E_in`` the input energy per cycle [J] under the
configured drive model; ``eta = W_out / E_in``.

The smooth averages (``E1_avg``, ``E2_avg``, ``phi12_avg``, ``work_net``)
come from the CasADi Function at ``N`` nodes, and their change from ``N`` to
``2N`` is reported. ``[x]^+`` makes ``E_in`` non-smooth (the trapezoid rule then converges only
like ``N^-2``), so ``E_in``, ``work_pos`` and ``eta`` are computed from the
trajectory itself: every zero of each joint power is located on a grid of
``fine_factor * N`` intervals and each signed piece is integrated by
Gauss-Legendre quadrature (:func:`ecd_opt.quadrature.cycle_positive_integral_exact`),
accurate to near machine precision. The difference to the plain ``N``-node
value is reported too.

A :class:`CycleEvaluation` keeps the motion's full coefficients ``c``, its
spring and its config, so any motion, not only an optimum, has the time
series (:meth:`CycleEvaluation.series`) and the figures
(:meth:`CycleEvaluation.plot`) of ``ecd-opt solve``.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _validate as v
from .averages import CycleAverages, build_cycle_averages
from .config.core import Config
from .config.springs import rest_angles
from .errors import InputError
from .fourier import FourierTrajectory
from .model import Model, build_model
from .quadrature import cycle_integral, cycle_positive_integral_exact
from .result import ResultContract
from .status import SolveStatus

if TYPE_CHECKING:
    from .series import TrajectorySeries

__all__ = ["Evaluator", "CycleEvaluation", "DEFAULT_TRAJECTORY_T"]

#: period [s] of the built-in default trajectory (``z = 0``)
DEFAULT_TRAJECTORY_T = 2.0
_SMOOTH = ("E1_avg", "E2_avg", "phi12_avg", "work_net", "W_ext")
_SMOOTH_CHAIN = ("E_avg", "phi_avg", "work_net", "W_ext")


@dataclass(frozen=True, repr=False)
class CycleEvaluation(ResultContract):
    """Cycle averages and efficiency of one trajectory (units in brackets).

    Attributes
    ----------
    T : float
        Period [s].
    E1_avg, E2_avg : float
        Average energies of links 1 and 2 [J].
    phi12_avg : float
        Average power from link 2 into link 1 [W] (``= -avg(tau1 dq1)``).
    work_net : ndarray (n,)
        Net work of each joint motor per cycle [J].
    work_pos : ndarray (n,)
        Positive work of each joint motor per cycle [J] (fine grid).
    W_ext : float
        ``oint F . v_ee dt`` [J], zero for any periodic motion.
    W_out : float
        Useful work per cycle ``-F . (p_ee(t_b) - p_ee(0))`` [J].
    E_in, eta : float
        Input energy per cycle [J] and efficiency ``W_out / E_in`` [-] of
        ``model``; ``E_in_mechanical``, ``E_in_electrical`` and the matching
        ``eta_*`` give both models.
    boundary_residual : float
        Max abs residual of ``q(0) = qA``, ``dq(0) = 0``, ``q(t_b) = qB``,
        ``dq(t_b) = 0`` for the configured task [rad, rad/s].
    quadrature : dict
        ``points`` N, ``fine_points``, ``N_vs_2N`` (max relative change of
        the smooth averages from N to 2N, relative to the energy scale),
        ``E_in_nodes`` (the plain N-node value [J]) and
        ``E_in_nodes_vs_fine`` (its relative difference to ``E_in``).
    spring : ndarray (2 n,)
        The parallel spring ``(k1..kn, k1 q01..kn q0n)`` [N m/rad, N m]
        evaluated with (zeros: the rigid arm).
    c : ndarray
        Full Fourier coefficients of the motion [rad]
        (:class:`~ecd_opt.fourier.FourierTrajectory` layout).
    config : Config or None
        The configuration evaluated with (not written by :meth:`to_dict`);
        :meth:`series` and :meth:`plot` need it.
    E_avg : ndarray (n,)
        Average energy of every link [J] (a chain of ``n`` links; ``E1_avg``,
        ``E2_avg`` are its first two).
    phi_avg : ndarray (n - 1,)
        Average interface powers ``phi_{i,i+1}`` [W], from link ``i + 1``
        into link ``i`` (``phi12_avg`` is the first):
        ``avg phi_{i,i+1} = -avg sum_{k<=i} tau_k dq_k``.
    """

    T: float
    model: str
    E1_avg: float
    E2_avg: float
    phi12_avg: float
    work_net: NDArray[np.float64]
    work_pos: NDArray[np.float64]
    W_ext: float
    W_out: float
    E_in: float
    eta: float
    E_in_mechanical: float
    E_in_electrical: float
    eta_mechanical: float
    eta_electrical: float
    boundary_residual: float
    quadrature: dict[str, Any] = field(default_factory=dict)
    spring: NDArray[np.float64] = field(default_factory=lambda: np.zeros(4))
    c: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    config: Config | None = field(default=None, compare=False)
    E_avg: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    phi_avg: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))

    _headline: ClassVar[tuple[str, ...]] = ("T", "E1_avg", "E2_avg", "phi12_avg", "E_in",
                                            "eta", "boundary_residual")
    _json_exclude: ClassVar[tuple[str, ...]] = ("config",)

    @property
    def n_links(self) -> int:
        """Number of links of the arm evaluated."""
        return int(self.E_avg.size) if self.E_avg.size else 2

    @property
    def trajectory(self) -> FourierTrajectory:
        """The evaluated motion."""
        return FourierTrajectory.from_coefficients(self.c, self.T, self.n_links)

    def series(self, points: int | None = None) -> TrajectorySeries:
        """Fine-grid time series of the motion (the arrays of ``trajectory.npz``).

        The same columns as an optimum's
        (:meth:`ecd_opt.efficiency.result.EfficiencyResult.series`), with
        ``to_pandas()`` and ``to_csv()``, for every joint, link and interface of
        the arm (a chain: ``E`` n x M, ``phi`` n - 1 x M, ``joints`` 2 n x M);
        ``points`` samples per cycle (default: the verification grid
        ``solve.fine_factor * quadrature.points``).
        """
        from .series import trajectory_series

        return trajectory_series(self, points=points)

    def plot(self, names: Collection[str] | None = None, *, ax: None = None) -> dict[str, Any]:
        """The cycle figures of ``ecd-opt solve`` for this motion, as a dict by name.

        ``joints``, ``torques``, ``powers``, ``energies`` (one curve per link
        and per interface), ``path`` (the whole arm at A and B, the direction
        of travel, the force), ``torque_speed`` and ``input_energy``
        (:meth:`ecd_opt.series.TrajectorySeries.plot`), for any number of links;
        ``names`` draws only some. ``ax`` is not taken (one figure into given
        axes: ``self.series().plot_path(ax=ax)``).
        """
        if ax is not None:
            from .series import no_axes

            no_axes(ax)
        return self.series().plot(W_out=self.W_out, names=names)

    @property
    def success(self) -> bool:
        """Every reported figure is finite (an evaluation, not a solve)."""
        vals = [self.E1_avg, self.E2_avg, self.phi12_avg, self.E_in, self.eta]
        return bool(np.all(np.isfinite(vals)))

    @property
    def status(self) -> SolveStatus:
        """``SOLVED`` when :attr:`success`, else ``FAILED``."""
        return SolveStatus.SOLVED if self.success else SolveStatus.FAILED

    @property
    def message(self) -> str:
        """In words."""
        q = self.quadrature
        return (f"evaluated on N = {q.get('points')} nodes (fine grid "
                f"{q.get('fine_points')})" if self.success else "non-finite figures")

    @property
    def stats(self) -> dict[str, Any]:
        """The quadrature figures (:attr:`quadrature`)."""
        return dict(self.quadrature)

    def summary(self) -> str:
        """A short human-readable table: every link's average energy, every interface's
        average power, the joints' work, the efficiency and the checks."""
        q = self.quadrature
        n = self.n_links
        if n == 2:
            energies = [("E1_avg", self.E1_avg), ("E2_avg", self.E2_avg)]
            interfaces = [("phi12_avg", self.phi12_avg)]
        else:
            energies = [(f"E{i + 1}_avg", float(x)) for i, x in enumerate(self.E_avg)]
            interfaces = [(f"phi{i + 1}{i + 2}_avg", float(x))
                          for i, x in enumerate(self.phi_avg)]
        lines = [
            f"T                 {self.T:.6g} s",
            *(f"{name:<18}{x:.9g} J" for name, x in energies),
            *(f"{name:<18}{x:.9g} W" for name, x in interfaces),
            f"work_net          {_joined(self.work_net)} J",
            f"work_pos          {_joined(self.work_pos)} J",
            f"W_out             {self.W_out:.6g} J",
            f"E_in ({self.model:10s}) {self.E_in:.6g} J",
            f"eta               {self.eta:.6g}",
            f"boundary residual {self.boundary_residual:.3g}",
            *self._spring_lines(),
            f"N = {q['points']}: N vs 2N {q['N_vs_2N']:.2e}; "
            f"E_in at N nodes vs fine grid {q['E_in_nodes_vs_fine']:.2e}",
        ]
        return "\n".join(lines)

    def _spring_lines(self) -> list[str]:
        sp = np.asarray(self.spring, float)
        if not np.any(sp):
            return []
        n = sp.size // 2
        return [f"spring k          {_joined(sp[:n])} N m/rad; "
                f"q0 {_joined(rest_angles(sp))} rad"]


def _joined(values: ArrayLike) -> str:
    """``x1, x2, ...`` to 6 significant digits."""
    return ", ".join(f"{float(x):.6g}" for x in np.ravel(values))


@dataclass(frozen=True)
class Evaluator:
    """Everything needed to evaluate trajectories for one config, built once.

    Use :meth:`from_config`; then :meth:`evaluate` or :meth:`evaluate_free`
    as often as needed.

    Attributes
    ----------
    config : Config
        The configuration evaluated.
    model : ArmModel or ChainModel
        The arm's CasADi Functions (:func:`ecd_opt.model.build_model`).
    averages, averages_2n, fine : CycleAverages
        Cycle averages at ``N``, ``2N`` and ``fine_factor * N`` nodes; the
        ``N`` ones as scalar (SX) graphs, which the efficiency NLP and the
        screen's kernel are built from, the others mapped (MX) graphs,
        evaluated only.
    qA, qB : ndarray (n,)
        Joint angles [rad] at the task points.
    fine_factor : int
        Ratio of the fine grid to ``N``.
    """

    config: Config
    model: Model
    averages: CycleAverages
    averages_2n: CycleAverages
    fine: CycleAverages
    qA: NDArray[np.float64]
    qB: NDArray[np.float64]
    fine_factor: int = 16

    @classmethod
    def from_config(
        cls, config: Config | None = None, *, model: Model | None = None, fine_factor: int = 16,
        postures: tuple[ArrayLike, ArrayLike] | None = None,
    ) -> Evaluator:
        """Build the model (unless given), the averages at N and 2N, and the fine grid.

        A chain's postures at A and B come from its task (:mod:`ecd_opt.task`), unless
        ``postures = (qA, qB)`` [rad] gives them (the start of free postures of the
        efficiency NLP, :mod:`ecd_opt.efficiency.postures`).
        """
        config = Config() if config is None else config
        model = build_model(config.n_links) if model is None else model
        if model.n_links != config.n_links:
            raise InputError(f"model: {model.n_links} links, but the config's arm has "
                             f"{config.n_links}")
        fine_factor = v.integer("fine_factor", fine_factor, 1, 256)
        m, N, f = config.fourier.harmonics, config.quadrature.points, config.task.tb_fraction

        def build(n: int, symbolic: Literal["SX", "MX"] = "MX") -> CycleAverages:
            return build_cycle_averages(model, harmonics=m, points=n, tb_fraction=f,
                                        symbolic=symbolic, booking=config.ecd)

        if postures is None:
            qA, qB = config.task.joint_endpoints(config.arm)
        else:
            qA, qB = (v.array(f"postures[{i}]", q, (config.n_links,))
                      for i, q in enumerate(postures))
        # the N nodes are the NLPs' (differentiated, code-generated); 2N and the fine grid
        # are only evaluated
        return cls(config=config, model=model, averages=build(N, "SX"),
                   averages_2n=build(2 * N), fine=build(fine_factor * N), qA=qA, qB=qB,
                   fine_factor=fine_factor)

    @property
    def n_links(self) -> int:
        """Number of links ``n``."""
        return self.model.n_links

    @property
    def qAB(self) -> NDArray[np.float64]:
        """``(qA1 .. qAn, qB1 .. qBn)`` [rad]."""
        return np.concatenate([self.qA, self.qB])

    def spring_vector(self, spring: ArrayLike | None = None) -> NDArray[np.float64]:
        """``(ks1..ksn, kq1..kqn)`` of ``spring``, else of the config's fixed spring."""
        n = self.n_links
        if spring is not None:
            return v.array("spring", spring, (2 * n,))
        return self.config.springs.fixed_vector(n)

    def drive_vector(self, spring: ArrayLike | None = None) -> NDArray[np.float64]:
        """The drive vector (:data:`ecd_opt.config.drive.DRIVE_VECTOR`) with ``spring``."""
        return self.config.drive.to_vector(self.spring_vector(spring))

    def _args(self, c: NDArray[np.float64], T: float,
              spring: ArrayLike | None = None) -> list[Any]:
        cfg = self.config
        return [c, T, np.asarray(cfg.task.force), cfg.arm.to_vector(), self.drive_vector(spring)]

    def trajectory(self, z: ArrayLike, T: float) -> FourierTrajectory:
        """The trajectory of free coefficients ``z`` for the configured task."""
        bmap = self.averages.bmap
        z = v.array("z", z, (bmap.n_free,), v.COEFFICIENT_MAX)
        return FourierTrajectory.from_free(bmap, z, v.period("T", T), self.qA, self.qB)

    def default_trajectory(self) -> FourierTrajectory:
        """The built-in trajectory ``z = 0``, ``T = 2 s``: a cosine A -> B -> A."""
        return self.trajectory(np.zeros(self.averages.bmap.n_free), DEFAULT_TRAJECTORY_T)

    def evaluate_free(self, z: ArrayLike, T: float,
                      spring: ArrayLike | None = None) -> CycleEvaluation:
        """Evaluate the trajectory of free coefficients ``z`` and period ``T`` [s]."""
        return self.evaluate(self.trajectory(z, T), spring=spring)

    def evaluate(self, traj: FourierTrajectory,
                 spring: ArrayLike | None = None) -> CycleEvaluation:
        """Evaluate a trajectory (its harmonics must match the config).

        ``spring = (ks1, ks2, kq1, kq2)`` [N m/rad, N m] overrides the config's
        fixed parallel spring (:mod:`ecd_opt.config.springs`).
        """
        m = self.averages.basis.harmonics
        if traj.harmonics != m:
            raise InputError(
                f"trajectory has {traj.harmonics} harmonics but fourier.harmonics = {m}"
            )
        c, T = traj.c, traj.T
        args = self._args(c, T, spring)
        out = {k: np.asarray(x).ravel() for k, x in self.averages.of_coefficients.call(
            dict(zip(("c", "T", "F", "p", "drive"), args))).items()}
        out2 = {k: np.asarray(x).ravel() for k, x in self.averages_2n.of_coefficients.call(
            dict(zip(("c", "T", "F", "p", "drive"), args))).items()}
        n = self.n_links
        if n == 2:
            e_scale = abs(out["E1_avg"][0]) + abs(out["E2_avg"][0])
        else:
            e_scale = float(np.abs(out["E_avg"]).sum())
        scale = {"E1_avg": e_scale, "E2_avg": e_scale, "phi12_avg": e_scale / T,
                 "work_net": e_scale, "W_ext": e_scale, "E_avg": e_scale,
                 "phi_avg": e_scale / T}
        smooth = _SMOOTH if n == 2 else _SMOOTH_CHAIN
        n_vs_2n = max(float(np.max(np.abs(out[k] - out2[k]))) / scale[k] for k in smooth)

        nodes = self.fine.nodes(*args)
        nd = dict(zip(self.fine.nodes.name_out(), (np.asarray(x) for x in nodes)))
        drive = self.config.drive
        rho = drive.regen
        samples = self.fine.points
        dvec = args[4]

        def powers(t: NDArray[np.float64]) -> NDArray[np.float64]:
            Pm, Pel = self.powers(traj, t, drive_vector=dvec)  # motor, electrical powers
            return np.vstack([Pm, Pel, Pm.sum(axis=0), Pel.sum(axis=0)])

        pos = cycle_positive_integral_exact(powers, T, samples)
        work_pos = pos[:n]
        shared = drive.bus == "shared"
        E_mech = float(pos[2 * n] if shared else work_pos.sum())
        E_el_pos = float(pos[2 * n + 1] if shared else pos[n:2 * n].sum())
        E_el = float((1 - rho) * E_el_pos
                     + rho * cycle_integral(nd["electrical_power"], T).sum())
        W_out = float(out["W_out"][0])
        model = self.config.drive.model
        E_in = E_mech if model == "mechanical" else E_el
        E_nodes = float(out[f"E_in_{model}"][0])
        with np.errstate(divide="ignore", invalid="ignore"):
            eta_m, eta_e = W_out / E_mech if E_mech else np.inf, W_out / E_el if E_el else np.inf
        E_avg, phi_avg = out["E_avg"], out["phi_avg"]
        return CycleEvaluation(
            T=T, model=model,
            E1_avg=float(out["E1_avg"][0]) if n == 2 else float(E_avg[0]),
            E2_avg=float(out["E2_avg"][0]) if n == 2 else float(E_avg[1]),
            phi12_avg=float(out["phi12_avg"][0]) if n == 2 else float(phi_avg[0]),
            work_net=out["work_net"],
            work_pos=work_pos, W_ext=float(cycle_integral(nd["P_ext"], T)[0]), W_out=W_out,
            E_in=E_in, eta=eta_m if model == "mechanical" else eta_e,
            E_in_mechanical=E_mech, E_in_electrical=E_el,
            eta_mechanical=float(eta_m), eta_electrical=float(eta_e),
            boundary_residual=self.boundary_residual(traj),
            quadrature={"points": self.averages.points, "fine_points": self.fine.points,
                        "N_vs_2N": n_vs_2n, "E_in_nodes": E_nodes,
                        "E_in_nodes_vs_fine": abs(E_nodes - E_in) / max(abs(E_in), 1e-300)},
            spring=self.spring_vector(spring), c=np.array(c, dtype=float), config=self.config,
            E_avg=np.asarray(E_avg, float), phi_avg=np.asarray(phi_avg, float),
        )

    def powers(
        self, traj: FourierTrajectory, t: ArrayLike, *,
        drive_vector: ArrayLike | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Motor powers ``tau_m,i dq_i`` and electrical powers ``P_i`` [W] at times ``t``.

        Each is ``(2, len(t))``; evaluated from the trajectory directly (no
        nodes). ``tau_m`` is the motor torque of :mod:`ecd_opt.actuator`
        (the rigid-body torque when every drive term and spring is zero);
        ``drive_vector`` defaults to :meth:`drive_vector`.
        """
        series = self.motor_series(traj, t, drive_vector=drive_vector)
        return series["motor_power"], series["electrical_power"]

    def motor_series(
        self, traj: FourierTrajectory, t: ArrayLike, *,
        drive_vector: ArrayLike | None = None,
    ) -> dict[str, NDArray[np.float64]]:
        """``q, dq, ddq``, rigid ``tau`` and the :data:`~ecd_opt.actuator.ACTUATOR_NAMES`
        series at times ``t`` (each ``(2, len(t))``)."""
        cfg = self.config
        d = self.drive_vector() if drive_vector is None else np.asarray(drive_vector, float)
        q, dq, ddq = traj.evaluate(t)
        tau = np.asarray(self.model.inverse_dynamics(q, dq, ddq, np.asarray(cfg.task.force),
                                                     cfg.arm.to_vector()))
        outs = self.averages.actuator(q, dq, ddq, tau, d)
        series = {"q": q, "dq": dq, "ddq": ddq, "tau": tau}
        series.update({k: np.asarray(x) for k, x in zip(self.averages.actuator.name_out(), outs)})
        return series

    def boundary_residual(self, traj: FourierTrajectory) -> float:
        """Max abs residual of the ``4 n`` boundary conditions in time units."""
        tb = self.config.task.tb_fraction * traj.T
        q, dq, _ = traj.evaluate([0.0, tb])
        res = np.concatenate([q[:, 0] - self.qA, q[:, 1] - self.qB, dq[:, 0], dq[:, 1]])
        return float(np.max(np.abs(res)))
