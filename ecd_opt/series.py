"""Fine-grid time series of one cycle (the arrays of ``trajectory.npz``).

Notation
--------
``M`` samples ``t_k = k T / M``, ``k = 0..M-1``, over one period ``T`` [s]
of an arm of ``n`` links (``n = 2``: the two-link arm; ``3..6``: a chain).
Per joint ``i = 1..n``: ``q_i`` [rad], ``dq_i`` [rad/s], ``ddq_i``
[rad/s^2], ``tau_i`` [N m] the link torque (rigid-body inverse dynamics),
``tau_m,i`` [N m] the motor torque (with the drive's rotor inertia,
friction and parallel spring), ``P_i = tau_i dq_i`` [W] the joint power,
``P_el_i`` [W] the electrical power of the drive (``P_i`` plus the copper
loss). The drive's input power ``P_in`` [W] (M,) and its running integral
``E_in(t)`` [J] (M + 1,: at each sample and at ``T``), the quantity the
solve's ``E_in`` bounds: springs, friction, rotor inertia, copper loss and
the shared bus included (:mod:`ecd_opt.input_power`), are ``input_power`` and
``input_energy``. Per link ``E_i`` [J] the link energy; per interface
``phi_{i,i+1}`` [W] the power from link ``i + 1`` into link ``i``
(``phi12``, ``phi23``, ...); ``x_ee``, ``y_ee`` [m] the end effector (the
tip) and ``P_ext = F . v_ee`` [W] the power of the external force. The
positions of joints ``2..n`` and of the tip, ``(x_2, y_2, ..., x_n, y_n,
x_ee, y_ee)`` [m], are the rows of ``joints`` (2 n x M).

Every arm has the chain's layout: ``E`` (n x M), ``phi`` (n - 1 x M),
``joints`` (2 n x M), ``motor_torque`` (n x M) and the per-joint arrays
(n x M). The two-link arm also has its named series ``phi12``, ``E1``,
``E2`` (M,) in ``trajectory.npz`` (:data:`SERIES_NAMES`); a chain's
``trajectory.npz`` holds the layout only (:func:`series_names`). The
attributes ``phi12``, ``E1``, ``E2`` of a chain's series are the first
rows of ``phi`` and ``E``.

:func:`trajectory_series` evaluates them from the cycle-average graph
(:attr:`ecd_opt.averages.CycleAverages.nodes`) for an efficiency result,
which carries its config. :class:`TrajectorySeries` holds them, converts
them to a tidy ``pandas.DataFrame`` (one row per sample, one column per
quantity; pandas is the optional extra ``ecd_opt[pandas]``), writes CSV,
and draws the figures of ``ecd-opt solve`` (:data:`CYCLE_FIGURES`: the arm
and the force in ``path``, the config's limits in ``torques`` and
``torque_speed``, its drive in ``input_energy``).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import NDArray

from . import _validate as v
from ._io import write_text
from .errors import InputError

if TYPE_CHECKING:
    from .averages import CycleAverages
    from .config.core import Config
    from .model import Model

__all__ = ["TrajectorySeries", "trajectory_series", "SERIES_NAMES", "CYCLE_FIGURES", "Motion",
           "series_names"]

#: the chain's layout, added after the named series (every arm)
_LAYOUT: tuple[str, ...] = ("phi", "E", "joints", "motor_torque")
#: the arrays of a two-link series (and of its ``trajectory.npz``), in order
SERIES_NAMES: tuple[str, ...] = (
    "t", "q", "dq", "ddq", "tau", "joint_power", "electrical_power", "phi12", "E1", "E2",
    "ee", "P_ext", *_LAYOUT, "input_power", "input_energy",
)
#: the series of one number per sample (the others have one row per joint, link...)
_SCALAR_SERIES: tuple[str, ...] = ("t", "phi12", "E1", "E2", "P_ext")
_CHAIN_SERIES: tuple[str, ...] = tuple(k for k in SERIES_NAMES if k not in ("phi12", "E1", "E2"))
#: the figures of :meth:`TrajectorySeries.plot`, by name (the ``<name>.png`` of ``ecd-opt solve``)
CYCLE_FIGURES: tuple[str, ...] = ("joints", "torques", "powers", "energies", "path",
                                  "torque_speed", "input_energy")
#: per-joint arrays and the column prefix of each joint row in :meth:`TrajectorySeries.columns`
_JOINT_COLUMNS: dict[str, str] = {
    "q": "q", "dq": "dq", "ddq": "ddq", "tau": "tau", "joint_power": "P",
    "electrical_power": "P_el",
}


def series_names(n_links: int = 2) -> tuple[str, ...]:
    """The arrays of a series of ``n_links`` links, as in ``trajectory.npz``, in order.

    Two links: :data:`SERIES_NAMES` (with ``phi12``, ``E1``, ``E2``); a chain: the same
    without those three (its ``phi`` and ``E`` hold every interface and link).
    """
    v.integer("n_links", n_links, 2, v.JOINTS_MAX)
    return SERIES_NAMES if n_links == 2 else _CHAIN_SERIES


class Motion(Protocol):
    """What a series is drawn from: a cycle's coefficients, period, spring and config
    (an efficiency optimum is one)."""

    @property
    def c(self) -> NDArray[np.float64]: ...  # full Fourier coefficients [rad]

    @property
    def T(self) -> float: ...  # period [s]

    @property
    def spring(self) -> NDArray[np.float64]: ...  # (k1..kn, k1 q01..kn q0n)

    @property
    def config(self) -> Config | None: ...


@dataclass(frozen=True)
class TrajectorySeries:
    """Time series of one cycle on ``M`` samples (units in the module docstring).

    Attributes
    ----------
    t : ndarray (M,)
    q, dq, ddq, tau, joint_power, electrical_power, motor_torque : ndarray (n, M)
        One row per joint.
    ee : ndarray (2, M)
        The end effector (tip) ``x_ee``, ``y_ee`` [m].
    phi12, E1, E2, P_ext : ndarray (M,)
        ``phi12``, ``E1``, ``E2``: the first rows of ``phi`` and ``E``.
    phi : ndarray (n - 1, M)
        Interface powers ``phi_{i,i+1}`` [W], one row per interface.
    E : ndarray (n, M)
        Link energies [J], one row per link.
    joints : ndarray (2 n, M)
        Positions of joints ``2..n`` and of the tip [m]: rows ``x_2, y_2, ..., x_ee, y_ee``.
    T : float
        Period [s].
    config : Config
        The configuration (task end points, arm lengths, limits for the figures).
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    dq: NDArray[np.float64]
    ddq: NDArray[np.float64]
    tau: NDArray[np.float64]
    joint_power: NDArray[np.float64]
    electrical_power: NDArray[np.float64]
    phi12: NDArray[np.float64]
    E1: NDArray[np.float64]
    E2: NDArray[np.float64]
    ee: NDArray[np.float64]
    P_ext: NDArray[np.float64]
    phi: NDArray[np.float64]
    E: NDArray[np.float64]
    joints: NDArray[np.float64]
    motor_torque: NDArray[np.float64]
    T: float
    config: Config = dataclasses.field(repr=False, compare=False)
    input_power: NDArray[np.float64] | None = None
    input_energy: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        n, M = self.q.shape[0], self.t.size
        shapes = {"q": (n, M), "dq": (n, M), "ddq": (n, M), "tau": (n, M),
                  "joint_power": (n, M), "electrical_power": (n, M), "motor_torque": (n, M),
                  "ee": (2, M), "phi": (n - 1, M), "E": (n, M), "joints": (2 * n, M),
                  "phi12": (M,), "E1": (M,), "E2": (M,), "P_ext": (M,)}
        if self.input_power is not None:
            shapes["input_power"] = (M,)
        if self.input_energy is not None:
            shapes["input_energy"] = (M + 1,)
        for name, shape in shapes.items():
            got = np.shape(getattr(self, name))
            if got != shape:
                raise InputError(f"{name}: a series of {n} joints on {M} samples has shape "
                                 f"{shape}, got {got}")

    def __repr__(self) -> str:
        return f"TrajectorySeries(T={self.T:.6g} s, samples={self.t.size}, links={self.n_links})"

    @property
    def n_links(self) -> int:
        """Number of links ``n`` (rows of ``q``)."""
        return int(self.q.shape[0])

    def as_dict(self) -> dict[str, NDArray[np.float64]]:
        """The arrays by name (:func:`series_names`; ``input_power`` and ``input_energy``
        only when present), as written to ``trajectory.npz``."""
        return {k: getattr(self, k) for k in series_names(self.n_links)
                if getattr(self, k) is not None}

    def columns(self) -> dict[str, NDArray[np.float64]]:
        """Tidy columns: ``t``, ``q1..qn``, ``dq1..dqn``, ``ddq1..``, ``tau1..``, ``P1..``,
        ``P_el1..``, the interfaces ``phi12, phi23, ...``, the links ``E1..En``, ``x_ee``,
        ``y_ee``, ``P_ext`` (two links: ``..., phi12, E1, E2, x_ee, y_ee, P_ext``)."""
        cols: dict[str, NDArray[np.float64]] = {"t": self.t}
        for name, prefix in _JOINT_COLUMNS.items():
            rows = getattr(self, name)
            for i in range(rows.shape[0]):
                cols[f"{prefix}{i + 1}"] = rows[i]
        if self.n_links == 2:
            for name in ("phi12", "E1", "E2"):
                cols[name] = getattr(self, name)
        else:
            for i in range(self.n_links - 1):
                cols[f"phi{i + 1}{i + 2}"] = self.phi[i]
            for i in range(self.n_links):
                cols[f"E{i + 1}"] = self.E[i]
        cols["x_ee"], cols["y_ee"] = self.ee[0], self.ee[1]
        cols["P_ext"] = self.P_ext
        return cols

    def to_pandas(self) -> Any:
        """A tidy ``pandas.DataFrame``: one row per sample, one column per quantity.

        Raises
        ------
        ImportError
            When pandas is not installed (``pip install "ecd_opt[pandas]"``).
        """
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("TrajectorySeries.to_pandas needs pandas: "
                              "pip install 'ecd_opt[pandas]' (or pandas)") from None
        return pd.DataFrame(self.columns())

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write the tidy columns as CSV (header row, 17 significant digits), atomically.

        Needs no pandas.
        """
        cols = self.columns()
        data = np.column_stack(list(cols.values()))
        lines = [",".join(cols)]
        lines += [",".join(f"{x:.17g}" for x in row) for row in data]
        return write_text(path, "\n".join(lines) + "\n")

    def figure_options(self) -> dict[str, Any]:
        """What the figures take from the config: the task points ``A``, ``B``, the torque
        and speed limits (one per joint), the link lengths ``arm = (l_1, ..., l_n)``, the
        force, the drive's input power and ``t_b / T`` (keywords of
        :func:`ecd_opt.plotting.cycle_figures`).

        Raises
        ------
        InputError
            When the config's arm has another number of links than the series, or a
            limit has neither one value for all joints nor one per joint.
        """
        cfg = self.config
        n = self.n_links
        if cfg.n_links != n:
            raise InputError(f"config: its arm has {cfg.n_links} links, the series {n}")
        electrical = cfg.drive.model == "electrical"
        lengths = tuple(float(x) for x in cfg.arm.to_vector()[2 * n:3 * n])
        return {"A": cfg.task.A, "B": cfg.task.B,
                "tau_max": _per_joint("solve.tau_max", cfg.solve.tau_max, n),
                "arm": lengths, "force": cfg.task.force,
                "speed_max": _per_joint("solve.speed_max", cfg.solve.speed_max, n),
                "power_key": "electrical_power" if electrical else "joint_power",
                "regen": cfg.drive.regen if electrical else 0.0,
                "tb_fraction": cfg.task.tb_fraction}

    def plot(self, *, free: TrajectorySeries | None = None, W_out: float | None = None,
             label: str = "motion", names: Collection[str] | None = None,
             ax: None = None) -> dict[str, Any]:
        """The cycle figures of ``ecd-opt solve``, as a dict of matplotlib figures by name.

        Parameters
        ----------
        free : TrajectorySeries, optional
            A second motion overlaid dashed (``ecd-opt solve``: the optimum without ECD).
        W_out : float, optional
            Useful work per cycle [J], a level on ``input_energy``.
        label : str
            Name of this motion in the legends.
        names : collection of str, optional
            Draw only these (default: all of :data:`CYCLE_FIGURES`).
        ax : None
            Not taken (a ``TypeError`` says what to use instead): :meth:`plot_path`
            draws one figure into given axes.

        Returns
        -------
        dict of str to matplotlib.figure.Figure
            ``joints`` (angles and speeds), ``torques`` (link torque, and the motor
            torque where the drive makes it differ), ``powers``, ``energies`` (one curve
            per link, ``E1 .. En``, and one per interface, ``phi12``, ``phi23``, ...),
            ``path`` (the whole arm at A, at B and between, the direction of travel, the
            force), ``torque_speed`` (one panel per joint), ``input_energy``
            (:func:`ecd_opt.plotting.cycle_figures`); every joint, link and interface of
            an arm of ``n`` links. One figure into given axes: :meth:`plot_path`, or the
            functions of :mod:`ecd_opt.plotting`.
        """
        from .plotting import cycle_figures

        no_axes(ax)
        return cycle_figures(self.as_dict(), free=None if free is None else free.as_dict(),
                             W_out=W_out, label=label, names=names, **self.figure_options())

    def plot_path(self, ax: Any = None, *, label: str = "motion") -> Any:
        """The ``path`` figure (arm, path, force) drawn into ``ax`` (default: a new figure).

        Returns
        -------
        matplotlib.axes.Axes
            The axes (:func:`ecd_opt.plotting.plot_arm_path`).
        """
        from .plotting import plot_arm_path

        o = self.figure_options()
        return plot_arm_path(self.as_dict(), o["A"], o["B"], lengths=o["arm"],
                             force=o["force"], ax=ax, label=label,
                             tb_fraction=o["tb_fraction"])


def _per_joint(name: str, limits: tuple[float, ...] | None, n: int
               ) -> tuple[float, ...] | None:
    """A per-joint limit of the config for ``n`` joints (one value for all, or one each)."""
    if limits is None:
        return None
    return tuple(v.fit_joints(name, limits, n))


def no_axes(ax: Any) -> None:
    """Raise ``TypeError`` for an ``ax`` given to a ``plot()`` that draws several figures."""
    if ax is not None:
        raise TypeError("plot() draws several figures and returns them as a dict by name; it "
                        "takes no ax. One figure into given axes: series().plot_path(ax=ax), "
                        "or the functions of ecd_opt.plotting")


def trajectory_series(
    result: Motion,
    *,
    points: int | None = None,
    config: Config | None = None,
    model: Model | None = None,
    averages: CycleAverages | None = None,
) -> TrajectorySeries:
    """Fine-grid time series of an efficiency optimum, or of any motion of ``n`` links.

    Parameters
    ----------
    result : Motion
        The motion (its ``c``, ``T`` and ``spring``; its ``config`` unless
        one is given), e.g. an :class:`~ecd_opt.efficiency.problem.EfficiencyResult`
        or a :class:`~ecd_opt.evaluate.CycleEvaluation`.
    points : int, optional
        Samples per cycle (>= 8); default the verification grid
        ``solve.fine_factor * quadrature.points``.
    config : Config, optional
        Needed only for a result built without one.
    model : ArmModel or ChainModel, optional
        Reuse a built model of the config's links (:func:`ecd_opt.model.build_model`).
    averages : CycleAverages, optional
        Reuse built node Functions with ``points`` nodes and the config's
        links, harmonics and ``tb_fraction`` (e.g. the fine grid of an
        :class:`~ecd_opt.evaluate.Evaluator`); built when absent or different.

    Raises
    ------
    InputError
        Without a config, or when ``model`` has another number of links than the config.
    """
    from .averages import build_cycle_averages
    from .fourier import FourierTrajectory
    from .input_power import input_energy_curve
    from .model import build_model

    cfg = config if config is not None else result.config
    if cfg is None:
        raise InputError("config: this result carries no config; pass config=")
    n = cfg.n_links
    if model is not None and model.n_links != n:
        raise InputError(f"model: {model.n_links} links, but the config's arm has {n}")
    M = (cfg.solve.fine_factor * cfg.quadrature.points if points is None
         else v.integer("points", points, 8, 1 << 20))
    M = max(M, 4 * cfg.fourier.harmonics + 1)
    avg = averages
    if (avg is None or avg.points != M or avg.basis.harmonics != cfg.fourier.harmonics
            or avg.basis.joints != n or avg.bmap.tb_fraction != cfg.task.tb_fraction):
        model = build_model(n) if model is None else model
        avg = build_cycle_averages(model, harmonics=cfg.fourier.harmonics, points=M,
                                   tb_fraction=cfg.task.tb_fraction, symbolic="MX",
                                   booking=cfg.ecd)
    out = avg.nodes.call({"c": result.c, "T": result.T, "F": np.asarray(cfg.task.force),
                          "p": cfg.arm.to_vector(),
                          "drive": cfg.drive.to_vector(result.spring)})
    arrays = {k: np.asarray(x, dtype=float) for k, x in out.items() if k in SERIES_NAMES}
    for k in _SCALAR_SERIES:
        if k in arrays:
            arrays[k] = arrays[k].ravel()
    arrays["joints"] = _joint_rows(arrays["joints"], n)
    if n != 2:
        arrays.update(phi12=arrays["phi"][0], E1=arrays["E"][0], E2=arrays["E"][1])
    curve = input_energy_curve(
        avg.state_node, FourierTrajectory.from_coefficients(result.c, result.T, n),
        cfg.task.force, cfg.arm.to_vector(), cfg.drive.to_vector(result.spring), samples=M,
        electrical=cfg.drive.model == "electrical", shared_bus=cfg.drive.bus == "shared",
        regen=cfg.drive.regen)
    return TrajectorySeries(**arrays, T=float(result.T), config=cfg, input_power=curve.power,
                            input_energy=curve.energy)


def _joint_rows(joints: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """The node series ``joints`` (2 x n M: per sample the 2 x n positions of joints 2..n and
    of the tip, samples one after the other) as rows ``x_2, y_2, ..., x_ee, y_ee`` (2 n x M)."""
    J = np.asarray(joints, dtype=float)
    M = J.shape[1] // n
    return np.ascontiguousarray(J.reshape(2, M, n).transpose(2, 0, 1).reshape(2 * n, M))
