"""Figures of a parallel spring: motor torque with and without it, stored energy.

Notation
--------
``series`` is :attr:`ecd_opt.efficiency.springs.SpringReport.series`: ``t``
[s] (M,), ``motor_torque`` and ``motor_torque_rigid`` [N m] (motor torque
with and without the spring), ``spring_torque`` [N m] and ``spring_energy``
``1/2 k (q - q0)^2`` [J] (each 2 x M).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes

from .._io import save_figure

__all__ = ["plot_spring_torques", "plot_spring_energy", "write_spring_figures",
           "SPRING_FIGURE_NAMES"]

#: files written by :func:`write_spring_figures`
SPRING_FIGURE_NAMES: tuple[str, ...] = ("spring_torques.png", "spring_energy.png")


def _ax(ax: Axes | None) -> Axes:
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.6))
    return ax


def plot_spring_torques(series: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Motor torque of each joint with the spring (solid) and without it (dashed) [N m].

    Parameters
    ----------
    series : mapping
        ``t``, ``motor_torque``, ``motor_torque_rigid`` (module docstring).
    ax : matplotlib Axes, optional
        Target axes (a new figure when absent).

    Returns
    -------
    matplotlib Axes
    """
    ax = _ax(ax)
    t = np.asarray(series["t"])
    tm = np.atleast_2d(series["motor_torque"])
    t0 = np.atleast_2d(series["motor_torque_rigid"])
    for i in range(tm.shape[0]):
        line, = ax.plot(t, tm[i], label=f"motor {i + 1}, with spring")
        ax.plot(t, t0[i], "--", color=line.get_color(), label=f"motor {i + 1}, rigid")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("motor torque [N m]")
    ax.set_title("motor torque with and without the parallel spring")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_spring_energy(series: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Energy stored in each spring ``1/2 k_i (q_i - q0_i)^2`` [J] over the cycle.

    Parameters
    ----------
    series : mapping
        ``t``, ``spring_energy`` (module docstring).
    ax : matplotlib Axes, optional
        Target axes (a new figure when absent).

    Returns
    -------
    matplotlib Axes
    """
    ax = _ax(ax)
    t = np.asarray(series["t"])
    e = np.atleast_2d(series["spring_energy"])
    for i in range(e.shape[0]):
        ax.plot(t, e[i], label=f"spring {i + 1}")
    ax.plot(t, e.sum(axis=0), "k:", label="total")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("stored energy [J]")
    ax.set_title("energy stored in the parallel springs")
    ax.legend(loc="best")
    return ax


def write_spring_figures(out_dir: str | os.PathLike[str], series: Mapping[str, Any], *,
                         dpi: int = 90) -> list[Path]:
    """Save both spring figures as :data:`SPRING_FIGURE_NAMES` (atomically) and close them.

    Parameters
    ----------
    out_dir : path-like
        Target folder.
    series : mapping
        :attr:`~ecd_opt.efficiency.springs.SpringReport.series`.
    dpi : int
        Resolution of the PNG files.

    Returns
    -------
    list of Path
        The written files.
    """
    paths = []
    for name, draw in zip(SPRING_FIGURE_NAMES, (plot_spring_torques, plot_spring_energy)):
        fig, ax = plt.subplots(figsize=(6, 3.6))
        try:
            draw(series, ax)
            fig.tight_layout()
            paths.append(save_figure(fig, Path(out_dir) / name, dpi=dpi))
        finally:
            plt.close(fig)
    return paths
