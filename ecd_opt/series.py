"""Fine-grid time series of one cycle (the arrays of ``trajectory.npz``).

Notation
--------
``M`` samples ``t_k = k T / M``, ``k = 0..M-1``, over one period ``T`` [s].
Per joint ``i = 1, 2``: ``q_i`` [rad], ``dq_i`` [rad/s], ``ddq_i``
[rad/s^2], ``tau_i`` [N m], ``P_i = tau_i dq_i`` [W] the joint (motor)
power, ``P_el_i`` [W] the electrical power of the drive (``P_i`` plus the
copper loss); per sample ``phi12`` [W] the power from link 2 into link 1,
``E1``, ``E2`` [J] the link energies, ``x_ee``, ``y_ee`` [m] the end
effector and ``P_ext = F . v_ee`` [W] the power of the external force.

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
from .params import two_link_arm

if TYPE_CHECKING:
    from .averages import CycleAverages
    from .config.core import Config
    from .model import ArmModel

__all__ = ["TrajectorySeries", "trajectory_series", "SERIES_NAMES", "CYCLE_FIGURES", "Motion"]

#: the arrays of a series (and of ``trajectory.npz``), in order
SERIES_NAMES: tuple[str, ...] = (
    "t", "q", "dq", "ddq", "tau", "joint_power", "electrical_power", "phi12", "E1", "E2",
    "ee", "P_ext",
)
#: the figures of :meth:`TrajectorySeries.plot`, by name (the ``<name>.png`` of ``ecd-opt solve``)
CYCLE_FIGURES: tuple[str, ...] = ("joints", "torques", "powers", "energies", "path",
                                  "torque_speed", "input_energy")
#: per-joint arrays and the column prefix of each joint row in :meth:`TrajectorySeries.columns`
_JOINT_COLUMNS: dict[str, str] = {
    "q": "q", "dq": "dq", "ddq": "ddq", "tau": "tau", "joint_power": "P",
    "electrical_power": "P_el",
}


class Motion(Protocol):
    """What a series is drawn from: a cycle's coefficients, period, spring and config
    (an efficiency optimum is one)."""

    @property
    def c(self) -> NDArray[np.float64]: ...  # full Fourier coefficients [rad]

    @property
    def T(self) -> float: ...  # period [s]

    @property
    def spring(self) -> NDArray[np.float64]: ...  # (k1, k2, k1 q01, k2 q02)

    @property
    def config(self) -> Config | None: ...


@dataclass(frozen=True)
class TrajectorySeries:
    """Time series of one cycle on ``M`` samples (units in the module docstring).

    Attributes
    ----------
    t : ndarray (M,)
    q, dq, ddq, tau, joint_power, electrical_power, ee : ndarray (2, M)
    phi12, E1, E2, P_ext : ndarray (M,)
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
    T: float
    config: Config = dataclasses.field(repr=False, compare=False)

    def __repr__(self) -> str:
        return f"TrajectorySeries(T={self.T:.6g} s, samples={self.t.size})"

    def as_dict(self) -> dict[str, NDArray[np.float64]]:
        """The arrays by name (:data:`SERIES_NAMES`), as written to ``trajectory.npz``."""
        return {k: getattr(self, k) for k in SERIES_NAMES}

    def columns(self) -> dict[str, NDArray[np.float64]]:
        """Tidy columns: ``t``, ``q1``, ``q2``, ``dq1``, ..., ``tau1``, ``P1``, ``P_el1``, ...,
        ``phi12``, ``E1``, ``E2``, ``x_ee``, ``y_ee``, ``P_ext``."""
        cols: dict[str, NDArray[np.float64]] = {"t": self.t}
        for name, prefix in _JOINT_COLUMNS.items():
            rows = getattr(self, name)
            for i in range(rows.shape[0]):
                cols[f"{prefix}{i + 1}"] = rows[i]
        for name in ("phi12", "E1", "E2"):
            cols[name] = getattr(self, name)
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
        and speed limits, the link lengths, the force, the drive's input power and ``t_b / T``
        (keywords of :func:`ecd_opt.plotting.cycle_figures`)."""
        cfg = self.config
        electrical = cfg.drive.model == "electrical"
        arm = two_link_arm(cfg.arm, "the cycle figures")
        return {"A": cfg.task.A, "B": cfg.task.B, "tau_max": cfg.solve.tau_max,
                "arm": (arm.l1, arm.l2), "force": cfg.task.force,
                "speed_max": cfg.solve.speed_max,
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
            ``joints`` (angles and speeds), ``torques``, ``powers``, ``energies`` (``E1``,
            ``E2`` and ``phi12``), ``path`` (the arm at A, at B and between, the direction
            of travel, the force), ``torque_speed``, ``input_energy``
            (:func:`ecd_opt.plotting.cycle_figures`). One figure into given axes:
            :meth:`plot_path`, or the functions of :mod:`ecd_opt.plotting`.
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
        return plot_arm_path(self.as_dict(), o["A"], o["B"], l1=o["arm"][0], l2=o["arm"][1],
                             force=o["force"], ax=ax, label=label,
                             tb_fraction=o["tb_fraction"])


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
    model: ArmModel | None = None,
    averages: CycleAverages | None = None,
) -> TrajectorySeries:
    """Fine-grid time series of an efficiency optimum.

    Parameters
    ----------
    result : Motion
        The optimum (its ``c``, ``T`` and ``spring``; its ``config`` unless
        one is given), e.g. an :class:`~ecd_opt.efficiency.problem.EfficiencyResult`.
    points : int, optional
        Samples per cycle (>= 8); default the verification grid
        ``solve.fine_factor * quadrature.points``.
    config : Config, optional
        Needed only for a result built without one.
    model : ArmModel, optional
        Reuse a built arm model.
    averages : CycleAverages, optional
        Reuse built node Functions with ``points`` nodes and the config's
        harmonics and ``tb_fraction`` (e.g. the fine grid of an
        :class:`~ecd_opt.evaluate.Evaluator`); built when absent or different.
    """
    from .averages import build_cycle_averages
    from .model import build_arm_model

    cfg = config if config is not None else result.config
    if cfg is None:
        raise InputError("config: this result carries no config; pass config=")
    M = (cfg.solve.fine_factor * cfg.quadrature.points if points is None
         else v.integer("points", points, 8, 1 << 20))
    M = max(M, 4 * cfg.fourier.harmonics + 1)
    avg = averages
    if (avg is None or avg.points != M or avg.basis.harmonics != cfg.fourier.harmonics
            or avg.bmap.tb_fraction != cfg.task.tb_fraction):
        model = build_arm_model() if model is None else model
        avg = build_cycle_averages(model, harmonics=cfg.fourier.harmonics, points=M,
                                   tb_fraction=cfg.task.tb_fraction, symbolic="MX")
    out = avg.nodes.call({"c": result.c, "T": result.T, "F": np.asarray(cfg.task.force),
                          "p": cfg.arm.to_vector(),
                          "drive": cfg.drive.to_vector(result.spring)})
    arrays: dict[str, Any] = {}
    for k in SERIES_NAMES:
        x = np.asarray(out[k], dtype=float)
        arrays[k] = x.ravel() if x.shape[0] == 1 else x
    return TrajectorySeries(**arrays, T=float(result.T), config=cfg)
