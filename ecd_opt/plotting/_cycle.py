"""Figures of one optimal cycle: joint motion, torques, powers, energies, path.

Notation
--------
``series`` is a mapping of fine-grid time series over one period, as in
``trajectory.npz`` of ``ecd-opt solve``, of an arm of ``n`` links: ``t``
[s] (M,), ``q`` [rad], ``dq`` [rad/s], ``tau`` [N m] (the link torque),
``joint_power`` [W] (each n x M, one row per joint), optionally
``motor_torque`` [N m] (n x M, the drive's torque), ``ee`` [m] (2 x M);
the link energies [J] and interface powers [W] as ``E`` (n x M) and
``phi`` (n - 1 x M, row ``i`` the power ``phi_{i,i+1}`` from link ``i + 1``
into link ``i``) or, for two links, ``E1``, ``E2`` and ``phi12`` (M,).
``[P]^+`` is the positive part of a joint power (what the motors pay for
without regeneration).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Collection, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .._io import save_figure
from ..errors import InputError
from ._arm import (
    legend_outside,
    motor_torque,
    plot_arm_path,
    plot_cumulative_energy,
    plot_torque_speed,
)

__all__ = ["plot_joint_angles", "plot_joint_speeds", "plot_torques", "plot_joint_powers",
           "plot_energies", "plot_ee_path", "cycle_figures", "write_cycle_figures",
           "energy_rows"]

#: colours of the link energies (the first two: matplotlib's first two) and of the
#: interface powers (the first: that of the two-link ``phi12``)
_ENERGY_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:cyan", "tab:olive", "tab:gray")
_PHI_COLORS = ("tab:red", "tab:purple", "tab:brown", "tab:pink", "darkred")


def _ax(ax: Axes | None) -> Axes:
    if ax is None:
        _, ax = plt.subplots(figsize=(7.5, 3.2), layout="constrained")
    return ax


def _rows(series: Mapping[str, Any], key: str) -> np.ndarray:
    return np.atleast_2d(np.asarray(series[key], dtype=float))


def plot_joint_angles(series: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Joint angles ``q_i(t)`` [rad] over one cycle.

    Parameters
    ----------
    series : mapping
        Fine-grid series over one period (see the module docstring).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The axes (labelled with units).
    """
    ax = _ax(ax)
    t, q = np.asarray(series["t"]), _rows(series, "q")
    for i in range(q.shape[0]):
        ax.plot(t, q[i], label=f"q{i + 1}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("angle [rad]")
    legend_outside(ax)
    ax.set_title("joint angles")
    return ax


def plot_joint_speeds(series: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Joint speeds ``dq_i(t)`` [rad/s] over one cycle.

    Parameters
    ----------
    series : mapping
        Fine-grid series over one period (see the module docstring).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The axes (labelled with units).
    """
    ax = _ax(ax)
    t, dq = np.asarray(series["t"]), _rows(series, "dq")
    for i in range(dq.shape[0]):
        ax.plot(t, dq[i], label=f"dq{i + 1}")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("speed [rad/s]")
    legend_outside(ax)
    ax.set_title("joint speeds")
    return ax


def plot_torques(series: Mapping[str, Any], ax: Axes | None = None,
                 tau_max: Sequence[float] | None = None) -> Axes:
    """Motor torques ``tau_m,i(t)`` [N m], the ones ``tau_max`` bounds, and the link torques.

    The motor torque ``tau_m,i`` (``motor_torque``: the link torque plus the
    drive's rotor inertia, friction and spring) is drawn solid, with the limits
    ``+-tau_max`` dashed in the same colour; the link (rigid-body) torque
    ``tau_i`` thin and dotted where the series has a motor torque that differs
    from it. Without one (no drive terms, or a series without ``motor_torque``)
    the two are the same curve, ``tau_i``, and the title says so.

    Parameters
    ----------
    series : mapping
        Fine-grid series over one period (see the module docstring).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).
    tau_max : sequence of float, optional
        Motor-torque limits [N m], one per joint, drawn dashed.

    Returns
    -------
    matplotlib.axes.Axes
        The axes (labelled with units); its lines are, per joint, the motor
        torque, then (when it differs) the link torque.
    """
    ax = _ax(ax)
    t, tau = np.asarray(series["t"]), _rows(series, "tau")
    motor = motor_torque(series)
    if tau_max is not None and len(tau_max) != tau.shape[0]:
        raise InputError(f"tau_max: {len(tau_max)} limits for {tau.shape[0]} joints")
    for i in range(tau.shape[0]):
        if motor is None:
            (line,) = ax.plot(t, tau[i], label=f"tau{i + 1}")
        else:
            (line,) = ax.plot(t, motor[i], label=f"tau_m{i + 1} (motor)")
            ax.plot(t, tau[i], color=line.get_color(), ls=":", lw=1.0,
                    label=f"tau{i + 1} (link, rigid)")
        if tau_max is not None:
            for sgn in (1, -1):
                ax.axhline(sgn * tau_max[i], color=line.get_color(), ls="--", lw=0.8,
                           label=f"+-tau_max{i + 1} (motor)" if sgn > 0 else None)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("torque [N m]")
    legend_outside(ax)
    ax.set_title("motor torques (bounded by tau_max) and link torques" if motor is not None
                 else "joint torques (motor = link torque, bounded by tau_max)")
    return ax


def plot_joint_powers(series: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Joint powers ``tau_i dq_i`` [W] with their positive parts ``[P]^+`` shaded.

    Parameters
    ----------
    series : mapping
        Fine-grid series over one period (see the module docstring).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The axes (labelled with units).
    """
    ax = _ax(ax)
    t, P = np.asarray(series["t"]), _rows(series, "joint_power")
    for i in range(P.shape[0]):
        (line,) = ax.plot(t, P[i], label=f"P{i + 1} = tau{i + 1} dq{i + 1}")
        ax.fill_between(t, 0.0, P[i], where=P[i] > 0, color=line.get_color(), alpha=0.25,
                        interpolate=True, label=f"[P{i + 1}]+")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("power [W]")
    legend_outside(ax)
    ax.set_title("joint powers (shaded: positive part, paid by the motors)")
    return ax


def energy_rows(series: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The link energies (n x M) [J] and interface powers (n - 1 x M) [W] of a series.

    ``E1``, ``E2`` and ``phi12`` of two links when the series has them, else ``E``
    and ``phi`` (see the module docstring).
    """
    if "E1" in series and "E2" in series and "phi12" in series:
        E = np.vstack([np.ravel(series["E1"]), np.ravel(series["E2"])]).astype(float)
        return E, np.atleast_2d(np.ravel(series["phi12"])).astype(float)
    if "E" not in series or "phi" not in series:
        raise InputError("series: the energies need E and phi (or E1, E2 and phi12)")
    E, phi = _rows(series, "E"), _rows(series, "phi")
    if phi.shape[0] != E.shape[0] - 1:
        raise InputError(f"series: phi has {phi.shape[0]} rows for the {E.shape[0]} links "
                         f"of E (one per interface: {E.shape[0] - 1})")
    return E, phi


def plot_energies(series: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Link energies ``E_i`` [J] and, on a twin axis, the interface powers [W].

    One curve per link (``E1 .. En``) and one per interface (``phi12``,
    ``phi23``, ...), each interface with its cycle average dotted.

    Parameters
    ----------
    series : mapping
        Fine-grid series over one period (see the module docstring).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The axes of the energies (labelled with units); the powers are on its
        twin axis (the figure's next axes).
    """
    ax = _ax(ax)
    t = np.asarray(series["t"])
    E, phi = energy_rows(series)
    n = E.shape[0]
    two = n == 2
    for i in range(n):
        if two:  # matplotlib's own colour cycle, as ever
            ax.plot(t, E[i], label=f"E{i + 1}")
        else:
            ax.plot(t, E[i], color=_ENERGY_COLORS[i % len(_ENERGY_COLORS)], label=f"E{i + 1}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("energy [J]")
    ax2 = ax.twinx()
    for i in range(n - 1):
        name, color = f"phi{i + 1}{i + 2}", _PHI_COLORS[i % len(_PHI_COLORS)]
        ax2.plot(t, phi[i], color=color, lw=1.0, label=name)
        ax2.axhline(float(np.mean(phi[i])), color=color, ls=":", lw=1.0, label=f"avg({name})")
    if two:
        ax2.set_ylabel("phi12 [W]", color="tab:red")
    else:
        ax2.set_ylabel("interface power [W]")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    legend_outside(ax, handles=h1 + h2, labels=l1 + l2,
                   bbox_to_anchor=(1.12 if two else 1.14, 1.0))
    ax.set_title("link energies and inter-link power" if two
                 else "link energies and interface powers")
    return ax


def plot_ee_path(series: Mapping[str, Any], A: Sequence[float], B: Sequence[float],
                 ax: Axes | None = None) -> Axes:
    """End-effector path [m] over one cycle, with the task points A and B.

    Parameters
    ----------
    series : mapping
        Fine-grid series over one period (see the module docstring).
    A, B : pair of float
        Task points [m].
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The axes, ``x [m]`` and ``y [m]``.
    """
    ax = _ax(ax)
    ee = _rows(series, "ee")
    ax.plot(ee[0], ee[1], label="end effector")
    ax.plot([A[0]], [A[1]], "o", color="tab:green", label="A")
    ax.plot([B[0]], [B[1]], "s", color="tab:red", label="B")
    ax.plot([0.0], [0.0], "k+", label="shoulder")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    legend_outside(ax)
    ax.set_title("end-effector path")
    return ax


def cycle_figures(series: Mapping[str, Any], A: Sequence[float], B: Sequence[float],
                  tau_max: Sequence[float] | None = None, *,
                  arm: tuple[float, ...] | None = None,
                  force: Sequence[float] | None = None,
                  free: Mapping[str, Any] | None = None,
                  speed_max: Sequence[float] | None = None,
                  W_out: float | None = None,
                  power_key: str = "joint_power", regen: float = 0.0,
                  label: str = "with ECD", tb_fraction: float = 0.5,
                  names: Collection[str] | None = None) -> dict[str, Figure]:
    """All cycle figures by file stem.

    Parameters
    ----------
    series : mapping
        Fine-grid series of the optimum (see the module docstring).
    A, B : pair of float
        Task points [m].
    tau_max : sequence of float, optional
        Torque limits [N m], one per joint, drawn when given.
    arm : tuple of float, optional
        Link lengths ``(l_1, ..., l_n)`` [m], one per joint (two links: ``(l1, l2)``):
        ``path`` then draws the arm (:func:`plot_arm_path`) and ``torque_speed`` and
        ``input_energy`` are added.
    force : pair of float, optional
        External force [N] (arrow on ``path``).
    free : mapping, optional
        Series of the optimum without ECD, overlaid.
    speed_max : sequence of float, optional
        Speed limits [rad/s] of the torque-speed plots, one per joint.
    W_out : float, optional
        Useful work per cycle [J] on ``input_energy``.
    power_key, regen
        Input power series and regeneration share of ``input_energy``.
    label : str
        Name of the drawn motion in the legends (``free`` is "without ECD").
    tb_fraction : float
        ``t_b / T``: where ``path`` draws the arm at B.
    names : collection of str, optional
        Draw only these figures (default: all).

    Returns
    -------
    dict of str to Figure
        ``joints``, ``torques``, ``powers``, ``energies``, ``path`` and, with
        ``arm``, ``torque_speed`` (one panel per joint) and ``input_energy``.
    """
    drawers = _cycle_drawers(series, A, B, tau_max, arm=arm, force=force, free=free,
                             speed_max=speed_max, W_out=W_out, power_key=power_key,
                             regen=regen, label=label, tb_fraction=tb_fraction)
    _check_names(names, drawers)
    return {name: draw() for name, draw in drawers.items() if names is None or name in names}


def _check_names(names: Collection[str] | None, drawers: Mapping[str, Any]) -> None:
    unknown = sorted(set(names or ()) - set(drawers))
    if unknown:
        raise InputError(f"names: unknown cycle figures {unknown}; allowed: "
                         f"{', '.join(drawers)}")


_DRAW_DEFAULTS: dict[str, Any] = {"arm": None, "force": None, "free": None, "speed_max": None,
                                  "W_out": None, "power_key": "joint_power", "regen": 0.0,
                                  "label": "with ECD", "tb_fraction": 0.5}


def _cycle_drawers(series: Mapping[str, Any], A: Sequence[float], B: Sequence[float],
                   tau_max: Sequence[float] | None, *, arm: tuple[float, ...] | None,
                   force: Sequence[float] | None, free: Mapping[str, Any] | None,
                   speed_max: Sequence[float] | None, W_out: float | None,
                   power_key: str, regen: float, label: str = "with ECD",
                   tb_fraction: float = 0.5) -> dict[str, Callable[[], Figure]]:
    """One callable per figure of :func:`cycle_figures` (by file stem), drawing it when called."""

    def joints() -> Figure:
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True, layout="constrained")
        plot_joint_angles(series, a1)
        plot_joint_speeds(series, a2)
        a1.set_xlabel("")
        return fig

    def one(draw: Callable[[Axes], Any], size: tuple[float, float] = (7.5, 3.6)
            ) -> Callable[[], Figure]:
        def make() -> Figure:
            fig, ax = plt.subplots(figsize=size, layout="constrained")
            draw(ax)
            return fig
        return make

    def torque_speed() -> Figure:
        n = _rows(series, "tau").shape[0]
        cols = n if n <= 3 else (n + 1) // 2
        rows = -(-n // cols)
        fig, axs = plt.subplots(rows, cols, figsize=(5.5 * cols, 4 * rows), layout="constrained",
                                squeeze=False)
        for j, ax in enumerate(axs.flat):
            if j < n:
                plot_torque_speed(series, j, tau_max=tau_max, speed_max=speed_max, free=free,
                                  ax=ax, label=label)
            else:
                ax.remove()
        return fig

    drawers: dict[str, Callable[[], Figure]] = {
        "joints": joints,
        "torques": one(lambda ax: plot_torques(series, ax, tau_max)),
        "powers": one(lambda ax: plot_joint_powers(series, ax)),
        "energies": one(lambda ax: plot_energies(series, ax)),
    }
    if arm is None:
        drawers["path"] = one(lambda ax: plot_ee_path(series, A, B, ax), (6, 5))
        return drawers
    drawers["path"] = one(lambda ax: plot_arm_path(series, A, B, lengths=arm, force=force,
                                                   free=free, ax=ax, label=label,
                                                   tb_fraction=tb_fraction), (8, 5.5))
    drawers["torque_speed"] = torque_speed
    drawers["input_energy"] = one(lambda ax: plot_cumulative_energy(
        series, power_key=power_key, regen=regen, W_out=W_out, free=free, ax=ax,
        label=label))
    return drawers


def write_cycle_figures(out_dir: str | os.PathLike[str], series: Mapping[str, Any],
                        A: Sequence[float], B: Sequence[float],
                        tau_max: Sequence[float] | None = None, *, dpi: int = 90,
                        **options: Any) -> list[Path]:
    """Save :func:`cycle_figures` as ``<stem>.png`` in ``out_dir`` (atomically) and close them.

    Parameters
    ----------
    out_dir : path-like
        Output folder.
    series, A, B, tau_max
        As in :func:`cycle_figures`.
    dpi : int
        Resolution [dots per inch].
    **options
        Keywords of :func:`cycle_figures` (``arm``, ``force``, ``free``...).

    Returns
    -------
    list of Path
        The written files.
    """
    names = options.pop("names", None)
    drawers = _cycle_drawers(series, A, B, tau_max, **{**_DRAW_DEFAULTS, **options})
    _check_names(names, drawers)
    paths = []
    for name, draw in drawers.items():
        if names is not None and name not in names:
            continue
        fig = draw()  # one figure at a time
        try:
            paths.append(save_figure(fig, Path(out_dir) / f"{name}.png", dpi=dpi))
        finally:
            plt.close(fig)
    return paths
